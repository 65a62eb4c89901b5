// RNEA, CRBA and forward dynamics with world-frame spatial vectors (Featherstone 2008: RNEA
// table 5.1, CRBA table 6.2, here in world coordinates so that no body-to-body transforms are
// needed after fk).
#include <cmath>

#include "klimt/dynamics.hpp"

#include "dynamics/all_coordinates.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "model/checks.hpp"
#include "kinematics/skew.hpp"

namespace klimt {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

using detail::skew;

// Motion cross product m1 x m2 for [w; u] vectors.
Vector6d cross_motion(const Vector6d& m1, const Vector6d& m2) {
  Vector6d r;
  r.head<3>() = m1.head<3>().cross(m2.head<3>());
  r.tail<3>() = m1.head<3>().cross(m2.tail<3>()) + m1.tail<3>().cross(m2.head<3>());
  return r;
}

// A floating joint's six world spatial axes after fk: its velocities are the body twist in body
// axes (configuration.hpp), [v; w], so column k < 3 translates along body axis k and column 3 + k
// turns about body axis k through the body origin. They are fixed in the body, so their rate is
// v_body x S as for every other joint (the cross_motion term of the RNEA).
Matrix6d floating_axes(const Eigen::Isometry3d& X_WB) {
  Matrix6d S;
  const Eigen::Matrix3d& R = X_WB.linear();
  const Eigen::Vector3d p = X_WB.translation();
  for (int k = 0; k < 3; ++k) {
    S.col(k) << Eigen::Vector3d::Zero(), R.col(k);
    S.col(3 + k) << R.col(k), p.cross(R.col(k));
  }
  return S;
}

// A joint's axes as a 6 x nv block (nv = 1 or 6), at most six columns: no allocation.
using Axes = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 6>;
Axes joint_axes(const Model& model, const Data& d, int body) {
  const JointInfo& j = model.joints[model.bodies[body].joint];
  if (j.type == JointType::Floating) return floating_axes(d.X_WB[body]);
  return d.S[body];
}

bool has_floating(const Model& model) {
  for (const JointInfo& j : model.joints)
    if (j.type == JointType::Floating) return true;
  return false;
}

// After fk: the world spatial axis of body i's joint (revolute axes pass through the body
// origin); zero for a fixed joint.
void place_axis(const Model& model, Data& d, size_t i) {
  const Body& b = model.bodies[i];
  Vector6d& S = d.S[i];
  S.setZero();
  if (b.joint < 0) return;
  const JointInfo& j = model.joints[b.joint];
  const Eigen::Isometry3d& X = d.X_WB[i];
  const Eigen::Vector3d w = X.linear() * j.axis;
  if (j.type == JointType::Prismatic) {
    S.tail<3>() = w;
  } else {
    S.head<3>() = w;
    S.tail<3>() = X.translation().cross(w);
  }
}

void place_axes(const Model& model, Data& d) {
  for (size_t i = 0; i < model.bodies.size(); ++i) place_axis(model, d, i);
}

// After fk: every body's world spatial inertia at the origin (for CRBA's composite inertias).
void place_inertias(const Model& model, Data& d) {
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Body& b = model.bodies[i];
    const Eigen::Isometry3d& X = d.X_WB[i];
    const Eigen::Vector3d c = X * b.com;
    const Eigen::Matrix3d R = X.linear();
    const Eigen::Matrix3d cx = skew(c);
    Matrix6d& I = d.I_W[i];
    I.topLeftCorner<3, 3>() = R * b.inertia * R.transpose() - b.mass * cx * cx;
    I.topRightCorner<3, 3>() = b.mass * cx;
    I.bottomLeftCorner<3, 3>() = -b.mass * cx;
    I.bottomRightCorner<3, 3>() = b.mass * Eigen::Matrix3d::Identity();
  }
}

// v_all = G v (G = d q_all / d q); G is the identity without couplings.
void to_all(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd& out) {
  if (model.couplings.empty()) {
    out = x;
  } else {
    out.noalias() = d.dqall_dq * x;
  }
}

}  // namespace

namespace {

// 3-vectors as plain doubles for the RNEA's hot loop: the compiler keeps them in registers.
// Eigen's fixed-size temporaries there went through the stack, mixing scalar stores and packet
// loads of the same values (store-forwarding stalls: a quarter of the pass).
struct V3 {
  double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 load3(const double* p) { return {p[0], p[1], p[2]}; }
inline void store3(double* p, V3 a) {
  p[0] = a.x;
  p[1] = a.y;
  p[2] = a.z;
}
// A pose's rotation columns and translation (Isometry3d: column-major 4 x 4).
struct Pose {
  V3 c0, c1, c2, p;
  explicit Pose(const Eigen::Isometry3d& X) {
    const double* m = X.matrix().data();
    c0 = load3(m);
    c1 = load3(m + 4);
    c2 = load3(m + 8);
    p = load3(m + 12);
  }
  V3 rotate(V3 a) const { return a.x * c0 + a.y * c1 + a.z * c2; }
  V3 rotate_back(V3 a) const { return {dot(c0, a), dot(c1, a), dot(c2, a)}; }
};
inline V3 mul(const Eigen::Matrix3d& M, V3 a) {
  const double* m = M.data();
  return {m[0] * a.x + m[3] * a.y + m[6] * a.z, m[1] * a.x + m[4] * a.y + m[7] * a.z,
          m[2] * a.x + m[5] * a.y + m[8] * a.z};
}

// The tree pass of the RNEA at the placed bodies (after fk), with d.v_all and d.a_all set: every
// body's spatial velocity, acceleration and force, and d.tau_all. Written out on 3-vectors for
// the common joints (one coordinate): this is the hot path of computed-torque control.
// Compiled twice (AVX2+FMA and baseline x86-64), picked once at load time by the CPU, as fk is.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void rnea_pass(const Model& model, Data& d, const Eigen::Vector3d& gravity) {
  const int n = static_cast<int>(model.bodies.size());
  for (int i = 0; i < n; ++i) {
    const Body& b = model.bodies[i];
    // The parent's velocity [vw; vu] and acceleration [aw; au]; gravity as an acceleration of the
    // base, a_0 = -g (Featherstone's trick).
    V3 vw{0, 0, 0}, vu{0, 0, 0}, aw{0, 0, 0}, au{-gravity.x(), -gravity.y(), -gravity.z()};
    if (b.parent >= 0) {
      const double* pv = d.sv[b.parent].data();
      const double* pa = d.sa[b.parent].data();
      vw = load3(pv);
      vu = load3(pv + 3);
      aw = load3(pa);
      au = load3(pa + 3);
    }
    const Pose X(d.X_WB[i]);
    if (b.joint >= 0) {
      const JointInfo& j = model.joints[b.joint];
      if (j.type == JointType::Floating) {
        const Matrix6d S = floating_axes(d.X_WB[i]);
        Vector6d v, a;
        v << vw.x, vw.y, vw.z, vu.x, vu.y, vu.z;
        a << aw.x, aw.y, aw.z, au.x, au.y, au.z;
        const Vector6d vj = S * d.v_all.segment<6>(j.iv_all);
        v += vj;
        a += S * d.a_all.segment<6>(j.iv_all) + cross_motion(v, vj);
        vw = load3(v.data());
        vu = load3(v.data() + 3);
        aw = load3(a.data());
        au = load3(a.data() + 3);
      } else {
        const V3 axis{j.axis.x(), j.axis.y(), j.axis.z()};
        const V3 w = X.rotate(axis);
        // The joint's world axis S = [Sw; Su]: a rotation about w through the body origin, or a
        // translation along w.
        V3 Sw = w, Su = cross(X.p, w);
        if (j.type == JointType::Prismatic) {
          Su = w;
          Sw = {0, 0, 0};
        }
        double* S = d.S[i].data();
        store3(S, Sw);
        store3(S + 3, Su);
        const double qd = d.v_all[j.iv_all], qdd = d.a_all[j.iv_all];
        // a = a_p + S qdd + v_p x (S qd), v = v_p + S qd (v_p x S = [vw x Sw; vw x Su + vu x Sw]).
        aw = aw + qdd * Sw + qd * cross(vw, Sw);
        au = au + qdd * Su + qd * (cross(vw, Su) + cross(vu, Sw));
        vw = vw + qd * Sw;
        vu = vu + qd * Su;
      }
    }
    double* sv = d.sv[i].data();
    double* sa = d.sa[i].data();
    double* f = d.sf[i].data();
    store3(sv, vw);
    store3(sv + 3, vu);
    store3(sa, aw);
    store3(sa + 3, au);
    // The body's net force I a + v x* (I v). Massless frames (URDF's base_link, tool0, ...)
    // carry none.
    if (b.mass == 0 && b.inertia.isZero(0)) {
      store3(f, {0, 0, 0});
      store3(f + 3, {0, 0, 0});
      continue;
    }
    const V3 c = X.rotate(load3(b.com.data())) + X.p;  // the centre of mass, world
    const double m = b.mass;
    const V3 pa = m * (au + cross(aw, c)), pv = m * (vu + cross(vw, c));
    // Rotational inertia about the com applied in body axes: R I R' w.
    const V3 Ia = X.rotate(mul(b.inertia, X.rotate_back(aw))), Iv = X.rotate(mul(b.inertia, X.rotate_back(vw)));
    const V3 hv = Iv + cross(c, pv);  // angular part of I v
    store3(f, Ia + cross(c, pa) + cross(vw, hv) + cross(vu, pv));
    store3(f + 3, pa + cross(vw, pv));
  }
  // Back to the root: each body's force is its own plus its children's (scalar, as the values
  // were stored).
  for (int i = n - 1; i >= 0; --i) {
    const Body& b = model.bodies[i];
    const double* f = d.sf[i].data();
    if (b.joint >= 0) {
      const JointInfo& j = model.joints[b.joint];
      if (j.type == JointType::Floating) {
        d.tau_all.segment<6>(j.iv_all) = floating_axes(d.X_WB[i]).transpose() * d.sf[i];
      } else {
        const double* S = d.S[i].data();
        d.tau_all[j.iv_all] = S[0] * f[0] + S[1] * f[1] + S[2] * f[2] + S[3] * f[3] + S[4] * f[4] + S[5] * f[5];
      }
    }
    if (b.parent >= 0) {
      double* fp = d.sf[b.parent].data();
      for (int k = 0; k < 6; ++k) fp[k] += f[k];
    }
  }
}

// The joints' own forces (JointInfo damping, friction, armature) added to d.tau_all: armature
// a + damping v + friction sign(v), the last zero at rest (sticking is a constraint, left to the
// simulator).
void add_joint_losses(const Model& model, Data& d) {
  for (const JointInfo& j : model.joints) {
    if (j.nv != 1) continue;
    const double v = d.v_all[j.iv_all];
    double& tau = d.tau_all[j.iv_all];
    tau += j.armature * d.a_all[j.iv_all] + j.damping * v;
    if (j.friction != 0 && v != 0) tau += v > 0 ? j.friction : -j.friction;
  }
}

}  // namespace

void rnea(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
          const Eigen::Ref<const Eigen::VectorXd>& a, Eigen::Ref<Eigen::VectorXd> tau, const Eigen::Vector3d& gravity) {
  using detail::Dim;
  detail::check_size("rnea", "q", q.size(), model, Dim::nq);
  detail::check_size("rnea", "v", v.size(), model, Dim::nv);
  detail::check_size("rnea", "a", a.size(), model, Dim::nv);
  detail::check_size("rnea", "tau", tau.size(), model, Dim::nv);
  detail::check_data("rnea", model, d);
  fk(model, d, q);
  if (!model.couplings.empty()) coupling_jacobian(model, d);
  to_all(model, d, v, d.v_all);
  to_all(model, d, a, d.a_all);
  rnea_pass(model, d, gravity);
  add_joint_losses(model, d);
  if (model.couplings.empty()) tau = d.tau_all;
  else tau.noalias() = d.dqall_dq.transpose() * d.tau_all;
}

void detail::congruence(const Eigen::MatrixXd& G, const Eigen::MatrixXd& S, Eigen::MatrixXd& work,
                        Eigen::Ref<Eigen::MatrixXd> out) {
  // work = G' S, a row of it per column of G: S's rows are its columns (S symmetric).
  work.setZero();
  for (Eigen::Index a = 0; a < G.cols(); ++a)
    for (Eigen::Index i = 0; i < G.rows(); ++i)
      if (const double g = G(i, a); g != 0.0) work.row(a) += g * S.col(i).transpose();
  out.setZero();
  for (Eigen::Index b = 0; b < G.cols(); ++b)
    for (Eigen::Index j = 0; j < G.rows(); ++j)
      if (const double g = G(j, b); g != 0.0) out.col(b) += g * work.col(j);
}

void detail::add_weighted_gram(const Eigen::MatrixXd& G, const Eigen::VectorXd& w, double c,
                               Eigen::Ref<Eigen::MatrixXd> out) {
  // out += c sum_i w_i g_i g_i' over G's rows g_i, each of a nonzero or two.
  for (Eigen::Index i = 0; i < G.rows(); ++i) {
    const double wi = c * w[i];
    if (wi == 0.0) continue;
    for (Eigen::Index a = 0; a < G.cols(); ++a) {
      const double ga = G(i, a);
      if (ga == 0.0) continue;
      for (Eigen::Index b = 0; b < G.cols(); ++b)
        if (const double gb = G(i, b); gb != 0.0) out(a, b) += wi * ga * gb;
    }
  }
}

void detail::rnea_all(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& v_all, const Eigen::Ref<const Eigen::VectorXd>& a_all,
                      const Eigen::Vector3d& gravity) {
  fk(model, d, q);
  d.v_all = v_all;
  d.a_all = a_all;
  rnea_pass(model, d, gravity);
}

void add_payload(Model& model, const std::string& frame, const Payload& p) {
  const FrameId f = require_frame(model, frame, model.name + ": payload");
  int body = f.body;
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();
  if (body < 0) {
    body = model.frames[f.frame].body;
    X_BF = model.frames[f.frame].X_BF;
    if (body < 0) throw Error(model.name + ": payload: frame '" + frame + "' is fixed in the world");
  }
  if (!std::isfinite(p.mass) || !p.com.allFinite() || !p.inertia.allFinite())
    throw Error(model.name + ": payload at '" + frame + "': values must be finite");
  Body& b = model.bodies[body];
  const double mass = b.mass + p.mass;
  if (mass < -1e-12) throw Error(model.name + ": payload at '" + frame + "': the body's mass would become negative");
  if (mass <= 1e-12) {
    b.mass = 0;
    b.com.setZero();
    b.inertia.setZero();
    return;
  }
  // Both inertias about the combined centre of mass, in body axes (parallel-axis theorem).
  const Eigen::Vector3d c_p = X_BF * p.com;
  const Eigen::Matrix3d I_p = X_BF.linear() * p.inertia * X_BF.linear().transpose();
  const Eigen::Vector3d c = (b.mass * b.com + p.mass * c_p) / mass;
  auto shift = [](double m, const Eigen::Vector3d& r) {
    return Eigen::Matrix3d(m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose()));
  };
  b.inertia = b.inertia + shift(b.mass, b.com - c) + I_p + shift(p.mass, c_p - c);
  b.com = c;
  b.mass = mass;
}

void nonlinear_effects(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                       const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> h,
                       const Eigen::Vector3d& gravity) {
  using detail::Dim;
  detail::check_size("nonlinear_effects", "q", q.size(), model, Dim::nq);
  detail::check_size("nonlinear_effects", "v", v.size(), model, Dim::nv);
  detail::check_size("nonlinear_effects", "h", h.size(), model, Dim::nv);
  detail::check_data("nonlinear_effects", model, d);
  d.rhs.setZero();
  rnea(model, d, q, v, d.rhs, h, gravity);
}

void crba(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> M) {
  detail::check_size("crba", "q", q.size(), model, detail::Dim::nq);
  detail::check_square("crba", "M", M.rows(), M.cols(), model, detail::Dim::nv);
  detail::check_data("crba", model, d);
  fk(model, d, q);
  if (!model.couplings.empty()) coupling_jacobian(model, d);
  place_axes(model, d);
  place_inertias(model, d);
  const int n = static_cast<int>(model.bodies.size());
  for (int i = 0; i < n; ++i) d.Ic[i] = d.I_W[i];
  for (int i = n - 1; i >= 0; --i)
    if (model.bodies[i].parent >= 0) d.Ic[model.bodies[i].parent] += d.Ic[i];
  d.M_all.setZero();
  if (!has_floating(model)) {
    for (int i = n - 1; i >= 0; --i) {
      const Body& b = model.bodies[i];
      if (b.joint < 0) continue;
      const int ci = model.joints[b.joint].iv_all;
      const Vector6d F = d.Ic[i] * d.S[i];
      d.M_all(ci, ci) = d.S[i].dot(F);
      // In world coordinates F is the same for every ancestor joint.
      for (int k = b.parent; k >= 0; k = model.bodies[k].parent) {
        const Body& bk = model.bodies[k];
        if (bk.joint < 0) continue;
        const int ck = model.joints[bk.joint].iv_all;
        d.M_all(ck, ci) = d.M_all(ci, ck) = d.S[k].dot(F);
      }
    }
  } else {
    // The same with blocks: a floating joint has six axes.
    for (int i = n - 1; i >= 0; --i) {
      const Body& b = model.bodies[i];
      if (b.joint < 0) continue;
      const JointInfo& ji = model.joints[b.joint];
      const Axes Si = joint_axes(model, d, i);
      const Axes F = d.Ic[i] * Si;
      d.M_all.block(ji.iv_all, ji.iv_all, ji.nv, ji.nv) = Si.transpose() * F;
      for (int k = b.parent; k >= 0; k = model.bodies[k].parent) {
        const Body& bk = model.bodies[k];
        if (bk.joint < 0) continue;
        const JointInfo& jk = model.joints[bk.joint];
        const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6> Mki = joint_axes(model, d, k).transpose() * F;
        d.M_all.block(jk.iv_all, ji.iv_all, jk.nv, ji.nv) = Mki;
        d.M_all.block(ji.iv_all, jk.iv_all, ji.nv, jk.nv) = Mki.transpose();
      }
    }
  }
  for (const JointInfo& j : model.joints)
    if (j.nv == 1) d.M_all(j.iv_all, j.iv_all) += j.armature;
  if (model.couplings.empty()) {
    M = d.M_all;
  } else {
    // Eigen's blocked GEMM (packing the operands first) cost more than the whole CRBA (the Panda
    // with its hand: 1.1 us a call), and even coefficient-wise products grow as n^3.
    detail::congruence(d.dqall_dq, d.M_all, d.GtM, M);
  }
}

void forward_dynamics(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& tau,
                      Eigen::Ref<Eigen::VectorXd> a, const Eigen::Vector3d& gravity) {
  using detail::Dim;
  detail::check_size("forward_dynamics", "q", q.size(), model, Dim::nq);
  detail::check_size("forward_dynamics", "v", v.size(), model, Dim::nv);
  detail::check_size("forward_dynamics", "tau", tau.size(), model, Dim::nv);
  detail::check_size("forward_dynamics", "a", a.size(), model, Dim::nv);
  detail::check_data("forward_dynamics", model, d);
  nonlinear_effects(model, d, q, v, d.h, gravity);
  crba(model, d, q, d.M);
  d.llt.compute(d.M);
  if (d.llt.info() != Eigen::Success) {
    // A moving body without mass: M is singular and the accelerations are undefined.
    a.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  d.rhs = tau - d.h;
  a = d.llt.solve(d.rhs);
}

namespace {

// A vector of motor coordinates (one per elastic joint).
void check_motors(const char* function, const char* argument, Eigen::Index size, const Model& model) {
  if (size != static_cast<Eigen::Index>(model.motors.size())) [[unlikely]]
    throw Error(std::string(function) + ": " + argument + " has " + std::to_string(size) + " entries, the model '" +
                model.name + "' has " + std::to_string(model.motors.size()) + " elastic joints");
}

}  // namespace

void spring_torques(const Model& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                    const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& theta,
                    const Eigen::Ref<const Eigen::VectorXd>& theta_dot, Eigen::Ref<Eigen::VectorXd> tau_spring) {
  using detail::Dim;
  detail::check_size("spring_torques", "q", q.size(), model, Dim::nq);
  detail::check_size("spring_torques", "v", v.size(), model, Dim::nv);
  check_motors("spring_torques", "theta", theta.size(), model);
  check_motors("spring_torques", "theta_dot", theta_dot.size(), model);
  check_motors("spring_torques", "tau_spring", tau_spring.size(), model);
  for (size_t k = 0; k < model.motors.size(); ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    tau_spring[k] = j.elastic->stiffness * (theta[k] - q[j.iq]) + j.elastic->damping * (theta_dot[k] - v[j.iv]);
  }
}

void elastic_forward_dynamics(const Model& model, Data& d, const Eigen::Ref<const Eigen::VectorXd>& q,
                              const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& theta,
                              const Eigen::Ref<const Eigen::VectorXd>& theta_dot,
                              const Eigen::Ref<const Eigen::VectorXd>& tau, Eigen::Ref<Eigen::VectorXd> a,
                              Eigen::Ref<Eigen::VectorXd> theta_ddot, const Eigen::Vector3d& gravity) {
  detail::check_size("elastic_forward_dynamics", "tau", tau.size(), model, detail::Dim::nv);
  check_motors("elastic_forward_dynamics", "theta_ddot", theta_ddot.size(), model);
  // theta_ddot holds the spring torques until the link dynamics are solved.
  spring_torques(model, q, v, theta, theta_dot, theta_ddot);
  d.tau_link = tau;
  for (size_t k = 0; k < model.motors.size(); ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    d.tau_link[j.iv] = theta_ddot[k];
  }
  forward_dynamics(model, d, q, v, d.tau_link, a, gravity);
  for (size_t k = 0; k < model.motors.size(); ++k) {
    const JointInfo& j = model.joints[model.motors[k]];
    theta_ddot[k] = (tau[j.iv] - theta_ddot[k]) / j.elastic->motor_inertia;
  }
}

}  // namespace klimt
