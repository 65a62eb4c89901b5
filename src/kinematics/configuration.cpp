// integrate / difference / normalize: the exponential and logarithm of SE(3) for floating joints
// (Murray, Li and Sastry, "A Mathematical Introduction to Robotic Manipulation", 1994, eq. 2.36;
// its inverse for the logarithm), plain sums for every other coordinate.
#include "klimt/configuration.hpp"

#include <cmath>

#include "model/checks.hpp"
#include "kinematics/skew.hpp"

namespace klimt {
namespace {

using detail::skew;

// V(phi) = I + (1 - cos t)/t^2 [phi] + (t - sin t)/t^3 [phi]^2, t = |phi|: the body-frame
// displacement of a screw motion is V(phi) v for the unit-time twist (v, phi).
Eigen::Matrix3d left_jacobian(const Eigen::Vector3d& phi) {
  const double t = phi.norm();
  const Eigen::Matrix3d K = skew(phi);
  // Series below 1e-4 rad: the closed form loses digits to cancellation.
  const double a = t < 1e-4 ? 0.5 - t * t / 24 : (1 - std::cos(t)) / (t * t);
  const double b = t < 1e-4 ? 1.0 / 6 - t * t / 120 : (t - std::sin(t)) / (t * t * t);
  return Eigen::Matrix3d::Identity() + a * K + b * K * K;
}

Eigen::Quaterniond quaternion_at(const Eigen::Ref<const Eigen::VectorXd>& q, int i) {
  Eigen::Quaterniond r(q[i + 3], q[i + 4], q[i + 5], q[i + 6]);
  const double n = r.norm();
  if (!(n > 0) || !std::isfinite(n)) return Eigen::Quaterniond::Identity();
  r.coeffs() /= n;
  return r;
}

}  // namespace

void integrate(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
               double dt, Eigen::Ref<Eigen::VectorXd> q_out) {
  using detail::Dim;
  detail::check_size("integrate", "q", q.size(), model, Dim::nq);
  detail::check_size("integrate", "v", v.size(), model, Dim::nv);
  detail::check_size("integrate", "q_out", q_out.size(), model, Dim::nq);
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    if (j.type != JointType::Floating) {
      q_out[j.iq] = q[j.iq] + v[j.iv] * dt;
      continue;
    }
    const Eigen::Quaterniond r0 = quaternion_at(q, j.iq);
    const Eigen::Vector3d p0 = q.segment<3>(j.iq);
    const Eigen::Vector3d u = v.segment<3>(j.iv) * dt, phi = v.segment<3>(j.iv + 3) * dt;
    const double t = phi.norm();
    const Eigen::Quaterniond dr = t > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(t, phi / t)) : Eigen::Quaterniond::Identity();
    const Eigen::Vector3d p1 = p0 + r0 * (left_jacobian(phi) * u);
    Eigen::Quaterniond r1 = r0 * dr;
    r1.normalize();
    q_out.segment<3>(j.iq) = p1;
    q_out[j.iq + 3] = r1.w();
    q_out[j.iq + 4] = r1.x();
    q_out[j.iq + 5] = r1.y();
    q_out[j.iq + 6] = r1.z();
  }
}

void difference(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q0, const Eigen::Ref<const Eigen::VectorXd>& q1,
                Eigen::Ref<Eigen::VectorXd> v) {
  using detail::Dim;
  detail::check_size("difference", "q0", q0.size(), model, Dim::nq);
  detail::check_size("difference", "q1", q1.size(), model, Dim::nq);
  detail::check_size("difference", "v", v.size(), model, Dim::nv);
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    if (j.type != JointType::Floating) {
      v[j.iv] = q1[j.iq] - q0[j.iq];
      continue;
    }
    const Eigen::Quaterniond r0 = quaternion_at(q0, j.iq), r1 = quaternion_at(q1, j.iq);
    Eigen::Quaterniond dr = r0.conjugate() * r1;
    if (dr.w() < 0) dr.coeffs() = -dr.coeffs();  // the short way round
    const Eigen::AngleAxisd aa(dr);
    const Eigen::Vector3d phi = aa.angle() * aa.axis();
    const Eigen::Vector3d d = r0.conjugate() * Eigen::Vector3d(q1.segment<3>(j.iq) - q0.segment<3>(j.iq));
    v.segment<3>(j.iv) = left_jacobian(phi).inverse() * d;
    v.segment<3>(j.iv + 3) = phi;
  }
}

void normalize(const Model& model, Eigen::Ref<Eigen::VectorXd> q) {
  detail::check_size("normalize", "q", q.size(), model, detail::Dim::nq);
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    if (j.type != JointType::Floating) continue;
    const Eigen::Quaterniond r = quaternion_at(q, j.iq);
    q[j.iq + 3] = r.w();
    q[j.iq + 4] = r.x();
    q[j.iq + 5] = r.y();
    q[j.iq + 6] = r.z();
  }
}

}  // namespace klimt
