// Attributes (origins and DH rows) and their transforms.
#include <cmath>

#include "klimt/chain.hpp"

namespace klimt {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d DhRow::transform() const {
  Isometry3d X = Isometry3d::Identity();
  if (convention == DhConvention::Standard) {
    // Rz(theta) Tz(d) Tx(a) Rx(alpha)
    X.rotate(AngleAxisd(theta, Vector3d::UnitZ()));
    X.translate(Vector3d(a, 0, d));  // Tz(d) Tx(a): the two translations commute
    X.rotate(AngleAxisd(alpha, Vector3d::UnitX()));
  } else {
    // Craig: Rx(alpha) Tx(a) Rz(theta) Tz(d)
    X.rotate(AngleAxisd(alpha, Vector3d::UnitX()));
    X.translate(Vector3d(a, 0, 0));
    X.rotate(AngleAxisd(theta, Vector3d::UnitZ()));
    X.translate(Vector3d(0, 0, d));
  }
  return X;
}

Isometry3d Origin::transform() const {
  Isometry3d X = Isometry3d::Identity();
  X.translation() = xyz;
  // Fixed axes roll (X), pitch (Y), yaw (Z): R = Rz(yaw) Ry(pitch) Rx(roll).
  X.linear() = (AngleAxisd(rpy.z(), Vector3d::UnitZ()) * AngleAxisd(rpy.y(), Vector3d::UnitY()) *
                AngleAxisd(rpy.x(), Vector3d::UnitX()))
                   .toRotationMatrix();
  return X;
}

Origin Origin::from_transform(const Isometry3d& X) {
  Origin o;
  o.xyz = X.translation();
  const Eigen::Matrix3d& R = X.linear();
  // Inverse of R = Rz(y) Ry(p) Rx(r); at the pitch singularity roll is set to 0.
  const double sp = -R(2, 0);
  if (std::abs(sp) >= 1.0 - 1e-12) {
    const double pitch = std::copysign(M_PI / 2, sp);
    o.rpy = Vector3d(0, pitch, std::atan2(-R(0, 1), R(1, 1)));
  } else {
    o.rpy = Vector3d(std::atan2(R(2, 1), R(2, 2)), std::asin(sp), std::atan2(R(1, 0), R(0, 0)));
  }
  for (int i = 0; i < 3; ++i) {
    if (o.xyz[i] == 0) o.xyz[i] = 0;  // no -0 in files
    if (o.rpy[i] == 0) o.rpy[i] = 0;
  }
  return o;
}

Attribute Attribute::from_origin(const Origin& origin) {
  Attribute a;
  Step s;
  s.origin = origin;
  a.steps.push_back(s);
  return a;
}

Attribute Attribute::from_dh(const DhRow& row) {
  Attribute a;
  Step s;
  s.is_dh = true;
  s.dh = row;
  a.steps.push_back(s);
  return a;
}

Isometry3d Attribute::transform() const {
  Isometry3d X = Isometry3d::Identity();
  for (const Step& s : steps) X = X * (s.is_dh ? s.dh.transform() : s.origin.transform());
  return X;
}

Attribute Attribute::compose(const Attribute& first, const Attribute& second) {
  Attribute a = first;
  a.steps.insert(a.steps.end(), second.steps.begin(), second.steps.end());
  return a;
}

bool Attribute::all_origins() const {
  for (const Step& s : steps)
    if (s.is_dh) return false;
  return true;
}

const char* to_string(DhConvention convention) {
  return convention == DhConvention::Standard ? "standard" : "modified";
}

}  // namespace klimt
