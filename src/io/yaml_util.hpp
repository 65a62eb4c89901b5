// What the strict YAML readers (robot files, scenes, programs) share: loading with a located
// error, locations of nodes, the check for unknown keys, and klimt's one number grammar.
#pragma once

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>

#include "io/number.hpp"
#include "klimt/error.hpp"

namespace klimt::detail {

/// "SOURCE:LINE" of a node, or SOURCE where yaml-cpp knows no line (also for an absent node:
/// operator[] of a const map gives one whose Mark() throws YAML::InvalidNode).
inline std::string yaml_where(const std::string& source, const YAML::Node& n) {
  if (!n.IsDefined()) return source;
  return n.Mark().line >= 0 ? source + ":" + std::to_string(n.Mark().line + 1) : source;
}

/// Parses `text`; a syntax error becomes klimt::Error "SOURCE:LINE: invalid YAML: ...".
inline YAML::Node load_yaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {  // its own message says "bad file"
    throw Error(source + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: nested more than " +
                std::to_string(e.depth() - 1) + " levels deep");
  } catch (const YAML::Exception& e) {
    throw Error(source + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
  }
}

/// The first key of map `n` that is not in `allowed`, with the message "unknown key 'K'
/// (expected one of: ...)"; nullopt when every key is known.
inline std::optional<std::pair<YAML::Node, std::string>> unknown_key(const YAML::Node& n,
                                                                     std::initializer_list<const char*> allowed) {
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "<not a text>";
    bool ok = false;
    std::string list;
    for (const char* a : allowed) {
      ok = ok || k == a;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    if (!ok) return std::make_pair(kv.first, "unknown key '" + k + "' (expected one of: " + list + ")");
  }
  return std::nullopt;
}

/// Whether a number may be infinite or NaN where it is read.
enum class Finite { Required, NotRequired };

/// A number (parse_number) from a scalar node. Throws klimt::Error "SOURCE:LINE: WHAT must be a
/// number" (not a scalar), "... WHAT is 'X' (expected a number)", or with Finite::Required
/// "... (expected a finite number)" for an infinite or NaN value.
double yaml_number(const YAML::Node& n, const std::string& source, const std::string& what,
                   Finite finite = Finite::Required);

/// A list of three finite numbers.
Eigen::Vector3d yaml_vec3(const YAML::Node& n, const std::string& source, const std::string& what);

}  // namespace klimt::detail
