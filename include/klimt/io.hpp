// Reading and writing robot files (klimt YAML with the dh_table shorthand, URDF) and programs.
#pragma once

#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/model.hpp"
#include "klimt/trajectory.hpp"

namespace klimt {

struct LoadOptions {
  /// Folders searched for `package://PKG/...` URIs, before KLIMT_PACKAGE_PATH (colon
  /// separated) and the folders above the robot file.
  std::vector<std::string> package_path;
  /// Check that every mesh file exists and is readable.
  bool check_meshes = true;
};

/// Loads a robot by extension: .urdf (or .xml) as URDF, .yaml/.yml as klimt YAML.
Chain load_robot(const std::string& path, const LoadOptions& options = {});

/// Parses klimt YAML text; `source` names the file in messages and anchors relative paths.
Chain read_yaml_robot(const std::string& text, const std::string& source,
                      const LoadOptions& options = {});
/// Parses URDF text; `source` names the file in messages and anchors relative paths.
Chain read_urdf(const std::string& text, const std::string& source,
                const LoadOptions& options = {});

/// Reads a program (a YAML list of motions) for `model`, its joint names resolved against the
/// whole model. Throws klimt::Error naming the file, line and entry.
std::vector<Motion> read_program(const std::string& text, const std::string& source, const Model& model);

/// Writes a chain as klimt YAML. Relative mesh paths are rewritten relative to `out_dir`.
std::string write_yaml_robot(const Chain& chain, const std::string& out_dir = "");
/// Writes a chain as URDF. Throws klimt::Error for what URDF cannot express (several bases
/// carrying links, closed chains, expression dependencies, DH attributes are converted).
std::string write_urdf(const Chain& chain, const std::string& out_dir = "");

/// Writes by extension (.urdf or .yaml) to `path`, atomically (a temporary file, then rename),
/// so that a failure never leaves a half-written file.
void save_robot(const Chain& chain, const std::string& path);

/// Writes `text` to `path` through a temporary file and a rename, so that a failure never
/// leaves a half-written file. Throws klimt::Error naming the path.
void write_file_atomically(const std::string& path, const std::string& text);

/// Resolves a mesh reference (package://, file://, relative or absolute) to an existing file.
/// Throws klimt::Error naming `context`, the reference and every place searched.
std::string resolve_resource(const std::string& uri, const std::string& source_file,
                             const LoadOptions& options, const std::string& context);

}  // namespace klimt
