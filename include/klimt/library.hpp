// The library of real robots and grippers: klimt YAML files written from the makers' published
// data (assets/library/), each with a `datasheet:` section (chain.hpp, Datasheet).
//
//   for (const library::Entry& e : library::list()) std::cout << e.name << " " << *e.datasheet.reach << "\n";
//   Model m = compile(load_robot("library:ur10e"));   // wherever a model path is accepted
//
// The catalogue is found in this order: $KLIMT_LIBRARY (a folder), the installed one beside the
// running executable (PREFIX/bin/../share/klimt/assets/library), the source tree it was built from.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/model.hpp"

namespace klimt::library {

/// The prefix that names a catalogue entry in place of a file: "library:panda".
inline constexpr const char* kPrefix = "library:";

/// One robot or gripper of the catalogue.
struct Entry {
  std::string name;  ///< the file's stem: what `library:NAME` takes
  std::string path;  ///< the YAML file
  Datasheet datasheet;
  int dof = 0;         ///< independent joints
  int joints = 0;      ///< movable joints, dependent ones included
};

/// The catalogue's folder (see the order above). Throws klimt::Error when none exists.
std::string catalogue_dir();

/// Every entry of `dir` (default: catalogue_dir()), sorted by name. Each file is loaded and
/// compiled; a file without a datasheet, or one that does not load, throws klimt::Error naming it.
std::vector<Entry> list(const std::string& dir = "");

/// True when `model_path` is a library reference ("library:NAME").
bool is_reference(const std::string& model_path);

/// The file of catalogue entry `name` (with or without the "library:" prefix). Throws
/// klimt::Error "library: no robot named 'X' (nearest: ...)" for an unknown name.
std::string path_of(const std::string& name, const std::string& dir = "");

/// A condition on the datasheet: `payload>=5`. Quantities: payload (kg), reach (m), mass (kg),
/// dof, stroke (m), force (N, the largest grip force), repeatability (m); maker and type compare
/// text (=, != only, case-insensitive). Operators: >=, <=, >, <, =, !=.
struct Condition {
  std::string quantity, op, text;
  double value = 0;
};

/// Parses a comma-separated list of conditions ("payload>=5,reach>=0.9"; empty: none). Throws klimt::Error
/// naming the condition, the bad part and what is expected.
std::vector<Condition> parse_filter(const std::string& filter);

/// True when `entry` meets every condition; an entry without the quantity does not meet it.
bool matches(const Entry& entry, const std::vector<Condition>& conditions);

/// The reachable workspace, sampled by forward kinematics.
struct Workspace {
  std::string point, from;  ///< the frame measured and the centre ("axis1" or a link)
  /// The largest distance found: from random samples inside the joint limits, then refined by a
  /// local search from the best ones (a datasheet's reach is an extreme of the workspace, which
  /// random samples alone approach only slowly).
  double reach = 0;
  std::vector<Eigen::Vector3d> points;  ///< world positions of the measured frame
  /// Side view: per point, the distance from the first joint's axis (r) and the height along it (z).
  std::vector<double> r, z;
  double z_min = 0, z_max = 0;  ///< height range of the points along the first joint's axis
  double centre_r = 0, centre_z = 0;  ///< the reach centre in the side view (at the initial pose)
};

/// Samples `samples` random configurations (seeded, reproducible) inside the joint limits
/// (joints without limits: +-pi) and measures the datasheet's reach point from its reach centre.
/// Throws klimt::Error for a model without movable joints or an unknown frame.
Workspace sample_workspace(const Model& model, const Datasheet& datasheet, int samples = 20000,
                           unsigned seed = 1);

/// klimt::run: the side view of a workspace as a PNG (PLplot, as the run plots are drawn): the
/// sampled points in (r, z), the datasheet's reach as a circle arc, titled `title`.
void write_workspace_plot(const Workspace& workspace, const std::optional<double>& datasheet_reach,
                          const std::string& title, const std::string& png);

/// klimt::run: a picture of the model at its initial pose (OSMesa), width x height pixels.
void write_picture(const Model& model, const std::string& png, int width = 640, int height = 480);

/// klimt::run: a contact sheet of the entries: one tile per entry with its name, `columns` wide.
void write_contact_sheet(const std::vector<Entry>& entries, const std::string& png, int columns = 8,
                         int tile = 240);

}  // namespace klimt::library
