// klimt-compare's simulation rows: a klimt step against the same multibody stepped by bare
// Bullet, and (where MuJoCo is installed) the Panda tracking a PTP with computed torque in klimt's
// Simulation against MuJoCo doing the same with its own dynamics (mj_rne).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace klimt::bench {

struct SimRow {
  std::string metric, robot, peer;
  double klimt_ns = 0, peer_ns = 0;
  std::string note;  ///< the work both sides do
  /// What the check of both sides found (tracking errors, end-state difference, energies, ...):
  /// printed in the notes and as fields of the row's JSON.
  std::vector<std::pair<std::string, double>> figures;
};

/// Rows "step" (peer: bare Bullet) and "sim_ptp" (peer: MuJoCo, when built with it) for the
/// robot file `urdf`, named `robot`. Both sides are checked before they are timed and after:
/// throws klimt::Error when they do not do the same work (different models, end states apart,
/// a MuJoCo warning, a diverging peer).
std::vector<SimRow> compare_simulation(const std::string& robot, const std::string& urdf);

}  // namespace klimt::bench
