// klimt-compare's simulation rows: a klimt step against the same multibody stepped by bare
// Bullet, and (where MuJoCo is installed) a computed-torque PTP step against MuJoCo's mj_step
// of the same robot.
#pragma once

#include <string>
#include <vector>

namespace klimt::bench {

struct SimRow {
  std::string metric, robot, peer;
  double klimt_ns = 0, peer_ns = 0;
  std::string note;
};

/// Rows "step" (peer: bare Bullet) and "sim_ptp" (peer: MuJoCo, when built with it) for the
/// robot file `urdf`, named `robot`.
std::vector<SimRow> compare_simulation(const std::string& robot, const std::string& urdf);

}  // namespace klimt::bench
