// Paths into YAML files (the scene, a robot's model file) and into report.json: dotted keys,
// `[i]` indexes and `[KEY=VALUE]` selectors, e.g. `objects[name=box].mass` or
// `links[name=link2].successors[0].origin.xyz[2]`.
#pragma once

#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace klimt::sweep {

struct Segment {
  enum class Kind { Key, Index, Select };
  Kind kind = Kind::Key;
  std::string key;    ///< Key: the map key; Select: the key compared
  std::string value;  ///< Select: the value it must have
  int index = 0;      ///< Index
  std::string text() const;  ///< as written: `mass`, `[2]`, `[name=box]`
};

/// Parses a path. Throws klimt::Error "path 'TEXT': REASON" for one that cannot be read.
std::vector<Segment> parse_path(const std::string& text);

/// Sets the node the path names to a copy of `value`. Every step must match; only the last key
/// may be new in a map that exists (its reader then judges whether the key is known). Throws
/// klimt::Error "path 'TEXT' matches nothing: ..." naming the step and what is there instead.
void set_path(YAML::Node root, const std::vector<Segment>& path, const std::string& text, const YAML::Node& value);

/// The node the path names, or nullopt when it matches nothing.
std::optional<YAML::Node> get_path(const YAML::Node& root, const std::vector<Segment>& path);

/// The JSON value the path names in `j`, or nullptr when it matches nothing.
const nlohmann::json* json_path(const nlohmann::json& j, const std::vector<Segment>& path);

}  // namespace klimt::sweep
