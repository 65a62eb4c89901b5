// The floating base's columns of a Recording in CSV, one home for both tables that carry them:
// `klimt simulate --csv` (Recording::csv) and a scene run's trajectory.csv (run/metrics.cpp).
#pragma once

#include <ostream>

#include "klimt/sim.hpp"

namespace klimt::sim {

/// The header cells, each after a comma: the base pose, then the centre of mass, the linear
/// momentum and the angular momentum about the centre of mass (world frame). Nothing without a
/// floating base.
inline void base_columns_header(std::ostream& out, const Recording& r) {
  if (!r.base.empty()) out << ",base.x,base.y,base.z,base.qw,base.qx,base.qy,base.qz,com.x,com.y,com.z,p.x,p.y,p.z,L.x,L.y,L.z";
}

/// The same cells of recorded sample k.
inline void base_columns_row(std::ostream& out, const Recording& r, std::size_t k) {
  if (r.base.empty()) return;
  for (int i = 0; i < 7; ++i) out << ',' << r.base[k][i];
  for (const std::vector<Eigen::Vector3d>* c : {&r.com, &r.p, &r.L})
    for (int i = 0; i < 3; ++i) out << ',' << (*c)[k][i];
}

}  // namespace klimt::sim
