// What the parts of src/sweep share (not part of the public API): building a variant's files,
// metrics and the results table, running one variant in a process of its own.
#pragma once

#include <yaml-cpp/yaml.h>

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "klimt/sweep.hpp"
#include "sweep/path.hpp"

namespace klimt::sweep::detail {

/// A variant's inputs: its scene file and the robot files it edits, with paths relative to the
/// folder they are written to (DIR/variants), so that `klimt run variants/007.yaml` runs it again.
struct VariantFiles {
  std::string scene_file, scene_text;                        ///< "007.yaml"
  std::vector<std::pair<std::string, std::string>> models;   ///< "007.arm.yaml" and its text
  std::string digest;                                        ///< of all of them: --resume compares it
};

/// Builds variants from the base scene and the robot files (each read once).
class Builder {
 public:
  Builder(const Sweep& sweep, const LoadOptions& load);
  /// The files of the variant with these values (nullopt: the axis keeps the base scene's value)
  /// for the folder `variants_dir`. Throws klimt::Error with the reason alone (no location).
  VariantFiles build(const std::vector<std::optional<std::string>>& values, const std::string& id,
                     const std::string& variants_dir) const;
  /// Reads the files back with the scene reader and the robot reader (and compiles the robots)
  /// as a run will. Throws klimt::Error with the reason alone.
  void check(const VariantFiles& files, const std::string& variants_dir) const;
  /// The model file a robot of the base scene uses, resolved.
  std::string base_model(const std::string& robot) const;
  const std::string& scene_text() const { return scene_text_; }

 private:
  const YAML::Node& robot_yaml(const std::string& path) const;
  const Sweep& sweep_;
  LoadOptions load_;
  std::string scene_dir_, sweep_dir_, scene_text_, base_name_;
  YAML::Node scene_;
  std::vector<std::vector<Segment>> paths_;  ///< per axis (empty for model swaps)
  mutable std::map<std::string, YAML::Node> robots_;
};

/// `SOURCE:LINE: reason` -> `reason`, for messages of readers given `source`.
std::string strip_location(const std::string& message, const std::string& source);

/// FNV-1a 64, as 16 hex digits.
std::string digest(const std::string& text);

/// A value (YAML text) for the results: a number when it is one, else its text.
nlohmann::json value_json(const std::string& yaml_text);

/// The metrics klimt knows by name (besides paths into report.json), with what they mean.
const std::vector<std::pair<std::string, std::string>>& builtin_metrics();
/// Whether `name` is a builtin or a path into report.json; throws klimt::Error for neither.
void check_metric(const std::string& name);
/// A metric of a run from its report.json (null where the run has none).
nlohmann::json metric(const std::string& name, const nlohmann::json& report, double wall_time);

/// Checks a rank condition against the metrics; throws klimt::Error with the reason.
void check_condition(const std::string& condition, const std::vector<std::string>& metrics);
/// Whether a variant's metrics satisfy the condition ("" always does).
bool satisfies(const std::string& condition, const nlohmann::json& metrics);

/// The record of one finished variant, as results.json holds it.
nlohmann::json record(const Sweep& sweep, const Variant& v, const std::string& status, const std::string& error,
                      double wall_time, const nlohmann::json& report, const std::string& digest);
/// Ranks the records in place (`rank` 1, 2, ... for those that satisfy the condition, null for
/// the others) and returns results.json and results.csv.
std::pair<std::string, std::string> results_files(const Sweep& sweep, nlohmann::json& records, double wall_time,
                                                  bool finished);

/// The 3D replays the sweep's page shows: the best and the worst ranked variant that wrote a
/// replay.glb ("best", "worst" and their ids; one entry when they are the same, none without a
/// ranking).
std::vector<std::pair<std::string, std::string>> replay_variants(const nlohmann::json& results, const std::string& output_dir);

/// Beside the sweep's report.html: model-viewer.min.js copied from `viewer_js` (when that file
/// exists) and replays/KIND.js for each replay, the variant's replay.glb as base64 handed to
/// klimtReplay() (a page opened from a folder may load scripts, but cannot fetch files).
void write_replay_assets(const nlohmann::json& results, const std::string& output_dir, const std::string& viewer_js);

/// report.html of a sweep from its results.json.
std::string sweep_report_html(const Sweep& sweep, const nlohmann::json& results, const std::string& scene_text,
                              const std::string& output_dir);

}  // namespace klimt::sweep::detail
