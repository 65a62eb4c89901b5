// The cross-product matrix [v]: [v] w = v x w. Internal to klimt (kinematics, dynamics, the
// simulator).
#pragma once

#include <Eigen/Core>

namespace klimt::detail {

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace klimt::detail
