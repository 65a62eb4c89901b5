// klimt's one number grammar, for every file it reads (robots, scenes, programs, sweeps) and the
// command line's lists.
#pragma once

#include <optional>
#include <string>

namespace klimt::detail {

/// A decimal number (strtod's syntax, the whole text), YAML's `.inf`, `-.inf` and `.nan`, or an
/// expression of muparser's grammar with the constant `pi` (`pi/2`, `-2*pi`, `0.5*sqrt(2)`).
/// nullopt when the text is none of these.
std::optional<double> parse_number(const std::string& text);

}  // namespace klimt::detail
