// `klimt check`: everything a run would need, checked without simulating. A robot file is read
// and compiled (the readers' and compile()'s checks), then every mesh is read by the loader the
// renderer and simulator use and its triangles validated, the mass properties are checked for
// physical consistency, and every coupling is evaluated over the box of its inputs' limits. A
// scene is read, assembled and planned (with its collision check) and every robot and object mesh
// of it checked the same way; a sweep is read (which builds and checks every variant's files)
// and each variant's scene is then checked as a scene. Target klimt::run (sweeps: klimt::sweep).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "klimt/io.hpp"
#include "klimt/model.hpp"

namespace klimt {

/// The largest mesh file klimt reads: 256 MiB (about 5 million triangles of binary STL). A
/// robot link needs far fewer; larger files are refused rather than read for minutes.
inline constexpr std::uintmax_t kMaxMeshFileBytes = std::uintmax_t{256} << 20;

/// Checks a mesh file before it is imported: it exists, is a regular file (not a device or
/// pipe) of at most kMaxMeshFileBytes, and a Collada file's index lists (<p>, <vcount>, <h>) hold
/// only integers separated by spaces, tabs and line ends (assimp 5.2 loops without end on anything
/// else), and its primitives and data arrays declare no more entries than the file can hold
/// (assimp reserves them before reading). Throws klimt::Error naming the file (and the line). Every mesh reader of klimt calls it first. Target klimt::core.
void check_mesh_file(const std::string& path);

/// What a check found. `errors` make a run fail (or a mesh unusable); `warnings` are physically
/// doubtful but runnable (--strict makes them errors). Each is one line naming the file and the
/// element.
struct CheckReport {
  std::vector<std::string> errors, warnings;
  std::string summary;  ///< one line: what was checked ("'ur5': 6 independent dof, 6 meshes, ...")
  bool ok(bool strict) const { return errors.empty() && (!strict || warnings.empty()); }
};

/// The deeper checks of a compiled model (meshes, mass properties, couplings over the limits),
/// appended to `report`; `context` prefixes each line (the robot file).
void check_model(const Model& model, const std::string& context, CheckReport& report);

/// Reads, compiles and checks a robot file. A file that does not read or compile gives one
/// error (the reader's message) and no further checks.
CheckReport check_robot_file(const std::string& path, const LoadOptions& options = {});

/// Reads, assembles and plans a scene (its collision check included, no simulation), then checks
/// the assembly as check_model does and every object mesh. The first error of reading,
/// assembling or planning stops the check.
CheckReport check_scene_file(const std::string& path, const LoadOptions& options = {});

namespace sweep {
/// Reads a sweep (every variant's files built and read back), then checks each variant's scene
/// as check_scene_file does, in a temporary folder removed afterwards. Target klimt::sweep.
CheckReport check_sweep_file(const std::string& path, const LoadOptions& options = {});

/// `klimt check FILE`: a .urdf/.xml file is a robot; a YAML file is a sweep when it has `vary:`,
/// a scene when it has `robots:`, otherwise a robot. Target klimt::sweep.
CheckReport check_file(const std::string& path, const LoadOptions& options = {});
}  // namespace sweep

}  // namespace klimt
