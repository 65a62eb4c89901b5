// The plots of a response test (PLplot's pngcairo device, as the scene runs draw theirs).
#pragma once

#include <string>
#include <vector>

#include "klimt/response.hpp"

namespace klimt::response::detail {

/// bode.png (magnitude and phase: estimate, continuous and discrete linearisation, modes
/// marked), time_response.png (excitation, output with the step marks, TCP displacement) and,
/// for a sweep, modes_sweep.png; returns the names written.
std::vector<std::string> write_plots(const Result& result, const std::vector<SweepPoint>& sweep, const std::string& dir);

}  // namespace klimt::response::detail
