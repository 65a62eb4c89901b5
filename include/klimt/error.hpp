// Errors and warnings shared by every klimt module.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace klimt {

/// Bad user input: files, CLI values, API arguments. The message carries the context
/// (file, line where known, element, bad value, what was expected), e.g.
/// `robot.urdf:42: joint 'elbow': mimic refers to unknown joint 'elbw'`.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// Receives every warning (degenerate limits, inertia defaults, ...). The default handler
/// prints `warning: MESSAGE` to stderr.
using WarningHandler = std::function<void(const std::string& message)>;

/// Replaces the warning handler; returns the previous one. Passing an empty function restores
/// the default.
WarningHandler set_warning_handler(WarningHandler handler);

/// Reports a warning through the current handler.
void warn(const std::string& message);

/// Up to `max` of `candidates` nearest to `name` by edit distance (case-insensitive), closest
/// first, for "did you mean" hints; names that share nothing with `name` are left out.
std::vector<std::string> nearest_names(const std::string& name, const std::vector<std::string>& candidates,
                                       std::size_t max = 3);

/// "no KIND named 'NAME' (nearest: A, B, C)" — or "(there are: ...)" / "(for example: ...)" when
/// no candidate is close, "(there are none)" when there are no candidates: the one wording of an
/// unknown name everywhere.
std::string unknown_name(const std::string& kind, const std::string& name, const std::vector<std::string>& candidates);

/// Formats a double the way klimt prints values in messages and files (shortest exact form).
std::string format_number(double value);

}  // namespace klimt
