// The floating bases' columns of a Recording in CSV, one home for both tables that carry them:
// `klimt simulate --csv` (Recording::csv) and a scene run's trajectory.csv (run/metrics.cpp).
#pragma once

#include <ostream>

#include "klimt/sim.hpp"

namespace klimt::sim {

/// The header cells, each after a comma, per floating root: its pose, then the centre of mass,
/// the linear momentum and the angular momentum about the centre of mass (world frame) of the
/// links under it, each after its label and a dot where it has one. Nothing without one.
inline void base_columns_header(std::ostream& out, const Recording& r) {
  for (const Recording::Base& b : r.bases) {
    const std::string pre = b.label.empty() ? "" : b.label + ".";
    for (const char* c : {"base.x", "base.y", "base.z", "base.qw", "base.qx", "base.qy", "base.qz", "com.x", "com.y",
                          "com.z", "p.x", "p.y", "p.z", "L.x", "L.y", "L.z"})
      out << ',' << pre << c;
  }
}

/// The same cells of recorded sample k.
inline void base_columns_row(std::ostream& out, const Recording& r, std::size_t k) {
  for (const Recording::Base& b : r.bases) {
    for (int i = 0; i < 7; ++i) out << ',' << b.pose[k][i];
    for (const std::vector<Eigen::Vector3d>* c : {&b.com, &b.p, &b.L})
      for (int i = 0; i < 3; ++i) out << ',' << (*c)[k][i];
  }
}

}  // namespace klimt::sim
