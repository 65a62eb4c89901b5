// Errors and warnings shared by every klimt module.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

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

/// Formats a double the way klimt prints values in messages and files (shortest exact form).
std::string format_number(double value);

}  // namespace klimt
