// The loop linearised at its operating point: mass, damping and stiffness in the coordinates
// x = [q; theta], the input and output vectors, the gravity stiffness (analytic), the modes
// (generalized eigenproblem), the antiresonances of a collocated pair, and the frequency
// response of the continuous and of the discrete (semi-implicit Euler) system.
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "response/internal.hpp"

namespace klimt::response {
namespace detail {

std::string context(const Model& model, const Options& options) {
  return (options.source.empty() ? (model.source.empty() ? model.name : model.source) : options.source) + ": ";
}

Eigen::VectorXd operating_point(const Model& model, const Options& options) {
  for (const JointInfo& j : model.joints)
    if (j.type == JointType::Floating)
      throw Error(context(model, options) + "joint '" + j.name + "' is floating: response tests need a fixed base");
  const Eigen::VectorXd q0 = options.q0.size() == 0 ? model.q_initial : options.q0;
  if (q0.size() != model.nq)
    throw Error(context(model, options) + "--q0 has " + std::to_string(options.q0.size()) + " values, the model " +
                std::to_string(model.nq) + " independent joints");
  if (!q0.allFinite()) throw Error(context(model, options) + "--q0 must be finite");
  // Bullet's limit rows act from the limit on: the loop is linear only inside the limits.
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    const double q = q0[j.iq];
    if (q < j.lower - 1e-12 || q > j.upper + 1e-12)
      throw Error(context(model, options) + "the operating point puts joint '" + j.name + "' at " + format_number(q) +
                  ", outside its limits [" + format_number(j.lower) + ", " + format_number(j.upper) +
                  "]: give --q0 inside them");
    if (q <= j.lower + 1e-9 || q >= j.upper - 1e-9)
      warn(context(model, options) + "the operating point puts joint '" + j.name + "' on its limit " + format_number(q) +
           ": the limit acts there and the loop is not linear");
  }
  return q0;
}

Target resolve_target(const Model& model, const Options& options) {
  Target t;
  if (!options.joint.empty() && !options.tcp.empty())
    throw Error("--joint '" + options.joint + "' and --tcp '" + options.tcp + "': give one of them");
  if (options.joint.empty() && options.tcp.empty())
    throw Error("response: say where to excite the loop: --joint NAME or --tcp FRAME --direction x|y|z|rx|ry|rz");
  if (!options.joint.empty()) {
    t.iv = require_coordinate(model, options.joint, "--joint");
    t.joint = model.independent[t.iv];
  } else {
    t.tcp = true;
    t.frame = require_frame(model, options.tcp, "--tcp");
    t.frame_name = options.tcp;
    t.row = static_cast<int>(options.direction);
    if (t.frame.body < 0 && model.frames[t.frame.frame].body < 0)
      throw Error("--tcp '" + options.tcp + "': the frame is fixed in the world; nothing moves it");
  }
  if (!t.tcp) {
    // The residual vibration is measured at the robot's end: its first RTCP, else its first frame,
    // else the body with the most moving joints between it and the base (the last of those; a
    // URDF's last link may be a frame fixed to its root, as the ABB IRB 120's 'base').
    int frame = -1;
    for (size_t f = 0; f < model.frames.size() && frame < 0; ++f)
      if (model.frames[f].kind == EndEffectorKind::RTCP && model.frames[f].body >= 0) frame = static_cast<int>(f);
    for (size_t f = 0; f < model.frames.size() && frame < 0; ++f)
      if (model.frames[f].body >= 0) frame = static_cast<int>(f);
    if (frame >= 0) {
      t.frame.frame = frame;
      t.frame_name = model.frames[frame].name;
    } else {
      std::vector<int> depth(model.bodies.size(), 0);
      int end = 0;
      for (size_t b = 0; b < model.bodies.size(); ++b) {
        const Body& body = model.bodies[b];
        depth[b] = (body.parent >= 0 ? depth[body.parent] : 0) + (body.joint >= 0 ? 1 : 0);
        if (depth[b] >= depth[end]) end = static_cast<int>(b);
      }
      t.frame.body = end;
      t.frame_name = model.bodies[end].name;
    }
  }
  if (options.measure_motor && (t.tcp || !model.joints[t.joint].elastic))
    throw Error("--measure motor: " + (t.tcp ? std::string("a TCP has no motor") : "joint '" + options.joint + "' is not elastic"));
  return t;
}

sim::ControllerOptions controller_options(const Model& model, const Options& options, const Eigen::VectorXd& q0) {
  sim::ControllerOptions c;
  c.kind = options.controller;
  c.omega = options.omega;
  c.zeta = options.zeta;
  c.q_gains = q0;
  if (!(options.omega > 0) || !std::isfinite(options.omega))
    throw Error("--omega: must be positive, got " + format_number(options.omega));
  if (!(options.zeta >= 0) || !std::isfinite(options.zeta))
    throw Error("--zeta: must not be negative, got " + format_number(options.zeta));
  auto add = [&](const std::vector<std::pair<std::string, double>>& gains, bool kp) {
    for (const auto& [name, value] : gains) {
      if (!std::isfinite(value) || value < 0)
        throw Error(std::string(kp ? "--kp" : "--kd") + (name.empty() ? "" : " " + name) + ": " + format_number(value) +
                    " (a gain must be finite and not negative)");
      std::vector<int> ivs;
      if (name.empty())
        for (int k = 0; k < model.nv; ++k) ivs.push_back(k);
      else
        ivs.push_back(require_coordinate(model, name, kp ? "--kp" : "--kd"));
      for (int iv : ivs) {
        sim::ControllerOptions::GainOverride o;
        o.iv = iv;
        (kp ? o.kp : o.kd) = value;
        c.overrides.push_back(o);
      }
    }
  };
  add(options.kp, true);
  add(options.kd, false);
  return c;
}

}  // namespace detail

using detail::Target;

Eigen::MatrixXd gravity_stiffness(const Model& model, const Eigen::VectorXd& q, const Eigen::Vector3d& gravity) {
  // g_i = -sum over the subtree of joint i of m_b gravity . (dc_b/dq_i). With v_i = S_i - m_i p_i
  // (S_i the subtree's first moment, m_i its mass, p_i a point of the axis a_i) a revolute joint
  // has g_i = -(a_i x v_i) . gravity, a prismatic one g_i = -m_i a_i . gravity. A revolute joint j
  // at or above i turns a_i and v_i about a_j, so d(a_i x v_i)/dq_j = a_j x (a_i x v_i); a
  // joint j below i moves only S_i, by a_j x v_j (revolute) or m_j a_j (prismatic).
  Data d(model);
  fk(model, d, q);
  coupling_jacobian(model, d);
  const int nb = static_cast<int>(model.bodies.size());
  std::vector<double> mass(nb, 0.0);
  std::vector<Eigen::Vector3d> moment(nb, Eigen::Vector3d::Zero());
  for (int b = nb - 1; b >= 0; --b) {
    const Body& body = model.bodies[b];
    mass[b] += body.mass;
    moment[b] += body.mass * (d.X_WB[b] * body.com);
    if (body.parent >= 0) {
      mass[body.parent] += mass[b];
      moment[body.parent] += moment[b];
    }
  }
  const int n = model.nv_all;
  std::vector<Eigen::Vector3d> axis(model.joints.size()), v(model.joints.size());
  std::vector<bool> prismatic(model.joints.size());
  for (size_t i = 0; i < model.joints.size(); ++i) {
    const JointInfo& j = model.joints[i];
    const Eigen::Isometry3d& X = d.X_WB[j.body];
    axis[i] = X.linear() * j.axis;
    v[i] = moment[j.body] - mass[j.body] * X.translation();
    prismatic[i] = j.type == JointType::Prismatic;
  }
  // Is body a at or below body b?
  auto below = [&](int a, int b) {
    for (int k = a; k >= 0; k = model.bodies[k].parent)
      if (k == b) return true;
    return false;
  };
  Eigen::MatrixXd K_all = Eigen::MatrixXd::Zero(n, n);
  for (size_t i = 0; i < model.joints.size(); ++i)
    for (size_t k = 0; k < model.joints.size(); ++k) {
      const int bi = model.joints[i].body, bk = model.joints[k].body;
      double value = 0;
      if (below(bi, bk)) {  // k at or above i
        if (!prismatic[k])
          value = prismatic[i] ? -mass[bi] * axis[k].cross(axis[i]).dot(gravity)
                               : -axis[k].cross(axis[i].cross(v[i])).dot(gravity);
      } else if (below(bk, bi) && !prismatic[i]) {  // k below i
        const Eigen::Vector3d dS = prismatic[k] ? Eigen::Vector3d(mass[bk] * axis[k]) : Eigen::Vector3d(axis[k].cross(v[k]));
        value = -axis[i].cross(dS).dot(gravity);
      }
      K_all(model.joints[i].iv_all, model.joints[k].iv_all) = value;
    }
  return d.dqall_dq.transpose() * K_all * d.dqall_dq;
}

namespace {

// The loop at rest at q0, as the steps of linearise() share it.
struct Rest {
  Eigen::VectorXd q0;
  Eigen::Vector3d gravity;
  Eigen::MatrixXd M;        // of the links
  Eigen::VectorXd g;        // gravity torques at q0
  Eigen::VectorXd x_meas;   // what each joint's controller measures at rest (a motor for an elastic joint)
  std::vector<int> own;     // the coordinate each joint's controller measures and drives
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;  // of the TCP, for TCP targets
};

// The robot: mass, gravity stiffness, springs and joint damping in x = [q; theta]; at rest the
// springs hold the links against gravity, the motors sit ahead of them by g / k.
Rest plant(const Model& model, const Options& options, const Target& target, const std::string& ctx, LinearModel& L) {
  const int nv = model.nv, nm = static_cast<int>(model.motors.size()), n = nv + nm;
  Rest r;
  r.q0 = L.q0;
  r.gravity = options.gravity ? kGravity : Eigen::Vector3d::Zero();
  Data data(model);
  r.M.resize(nv, nv);
  crba(model, data, r.q0, r.M);
  if (Eigen::LLT<Eigen::MatrixXd>(r.M).info() != Eigen::Success || r.M.diagonal().minCoeff() <= 0)
    throw Error(ctx + "the mass matrix at the operating point is not positive definite: a moving body has no mass or inertia");
  r.g.resize(nv);
  rnea(model, data, r.q0, Eigen::VectorXd::Zero(nv), Eigen::VectorXd::Zero(nv), r.g, r.gravity);
  r.own.resize(nv);
  for (int iv = 0; iv < nv; ++iv) {
    const JointInfo& j = model.joints[model.independent[iv]];
    r.own[iv] = j.motor >= 0 ? nv + j.motor : iv;
  }
  L.x0 = Eigen::VectorXd::Zero(n);
  L.x0.head(nv) = r.q0;
  r.x_meas = r.q0;
  for (int m = 0; m < nm; ++m) {
    const JointInfo& j = model.joints[model.motors[m]];
    L.x0[nv + m] = r.q0[j.iq] + r.g[j.iv] / j.elastic->stiffness;
    r.x_meas[j.iq] = L.x0[nv + m];
  }
  L.M = L.D = L.K = Eigen::MatrixXd::Zero(n, n);
  L.M.topLeftCorner(nv, nv) = r.M;
  L.K.topLeftCorner(nv, nv) = gravity_stiffness(model, r.q0, r.gravity);
  {
    // The viscous damping of every joint, dependent ones too: G' diag(c) G in independent
    // coordinates (Coulomb friction has no linearisation: it is left out here).
    Eigen::VectorXd c = Eigen::VectorXd::Zero(model.nv_all);
    for (const JointInfo& j : model.joints)
      if (j.nv == 1) c[j.iv_all] = options.joint_damping ? *options.joint_damping : j.damping;
    if (c.any()) {
      expand_dependent(model, data, r.q0);
      coupling_jacobian(model, data);
      L.D.topLeftCorner(nv, nv) += data.dqall_dq.transpose() * c.asDiagonal() * data.dqall_dq;
    }
  }
  for (int m = 0; m < nm; ++m) {
    const JointInfo& j = model.joints[model.motors[m]];
    const Elastic& e = *j.elastic;
    const int a = j.iv, b = nv + m;
    L.M(b, b) = e.motor_inertia;
    for (auto [A, value] : {std::pair{&L.K, e.stiffness}, std::pair{&L.D, e.damping}}) {
      (*A)(a, a) += value;
      (*A)(b, b) += value;
      (*A)(a, b) -= value;
      (*A)(b, a) -= value;
    }
  }
  r.J.resize(6, nv);
  if (target.tcp) {
    fk(model, data, r.q0);
    jacobian(model, data, target.frame, Expressed::World, r.J);
  }
  return r;
}

// The controller closes the loop: its stiffness and damping, the reference input vectors along
// dr (b0 + s b1 + s^2 b2), and the reference at rest.
void close_loop(const Model& model, const Options& options, const Rest& r, const Eigen::VectorXd& dr, const std::string& ctx,
                LinearModel& L) {
  const int nv = model.nv, n = static_cast<int>(L.M.rows());
  const sim::Gains gains = sim::default_gains(model, detail::controller_options(model, options, r.q0), r.q0);
  L.kp = gains.kp;
  L.kd = gains.kd;
  L.b0 = L.b1 = L.b2 = Eigen::VectorXd::Zero(n);
  const std::vector<int>& own = r.own;
  Eigen::VectorXd r0 = r.x_meas;
  if (options.controller == sim::ControllerKind::Pd) {
    for (int iv = 0; iv < nv; ++iv) {
      L.K(own[iv], own[iv]) += L.kp[iv];
      L.D(own[iv], own[iv]) += L.kd[iv];
      L.b0[own[iv]] += L.kp[iv] * dr[iv];
      L.b1[own[iv]] += L.kd[iv] * dr[iv];
      // Held against gravity by kp (r0 - x) = g.
      if (std::abs(r.g[iv]) > 1e-12) {
        if (!(L.kp[iv] > 0))
          throw Error(ctx + "joint '" + L.coordinates[iv] + "' has kp = 0 and cannot hold the operating point against gravity (" +
                      format_number(r.g[iv]) + " N m): give it a gain or --gravity off");
        r0[iv] += r.g[iv] / L.kp[iv];
      }
    }
  } else if (options.controller == sim::ControllerKind::ComputedTorque) {
    // tau = Mc (r'' + Kp (r - x) + Kd (r' - x')) + g(x), Mc the links' and the motors' inertia:
    // its stiffness Mc Kp - dg/dx at the measured coordinates (the feed-forward's own derivative).
    Eigen::MatrixXd Mc = r.M;
    for (int k : model.motors) Mc(model.joints[k].iv, model.joints[k].iv) += model.joints[k].elastic->motor_inertia;
    const Eigen::MatrixXd Gc = gravity_stiffness(model, r.x_meas, r.gravity);
    Data data(model);
    Eigen::VectorXd g_meas(nv);
    rnea(model, data, r.x_meas, Eigen::VectorXd::Zero(nv), Eigen::VectorXd::Zero(nv), g_meas, r.gravity);
    for (int k = 0; k < nv; ++k)
      for (int l = 0; l < nv; ++l) {
        L.K(own[k], own[l]) += Mc(k, l) * L.kp[l] - Gc(k, l);
        L.D(own[k], own[l]) += Mc(k, l) * L.kd[l];
      }
    const Eigen::VectorXd b0 = Mc * L.kp.cwiseProduct(dr), b1 = Mc * L.kd.cwiseProduct(dr), b2 = Mc * dr;
    for (int k = 0; k < nv; ++k) {
      L.b0[own[k]] = b0[k];
      L.b1[own[k]] = b1[k];
      L.b2[own[k]] = b2[k];
    }
    // The feed-forward holds the links where the controller believes them; what is left over
    // (the springs' windup) is held by Kp.
    const Eigen::VectorXd rest = r.g - g_meas;
    if (rest.cwiseAbs().maxCoeff() > 1e-12) {
      if ((L.kp.array() <= 0).any())
        throw Error(ctx + "computed torque with kp = 0 cannot hold the elastic joints against gravity: give gains or --gravity off");
      r0 += (Mc * L.kp.asDiagonal()).lu().solve(rest);
    }
  } else {
    throw Error(ctx + "the loop needs a controller: pd or computed-torque");
  }
  L.r0 = r0;
}

}  // namespace

LinearModel linearise(const Model& model, const Options& options) {
  const std::string ctx = detail::context(model, options);
  const Target target = detail::resolve_target(model, options);
  if (!(options.dt > 0) || !std::isfinite(options.dt)) throw Error("--dt: must be positive, got " + format_number(options.dt));
  const int nv = model.nv, n = nv + static_cast<int>(model.motors.size());
  LinearModel L;
  L.dt = options.dt;
  L.q0 = detail::operating_point(model, options);
  for (int iv = 0; iv < nv; ++iv) L.coordinates.push_back(model.joints[model.independent[iv]].name);
  for (int k : model.motors) L.coordinates.push_back(model.joints[k].name + ":motor");
  const Rest rest = plant(model, options, target, ctx, L);

  // The reference's direction in the independent coordinates: the joint, or J+ d for a TCP.
  Eigen::VectorXd dr = Eigen::VectorXd::Zero(nv);
  if (target.iv >= 0) {
    dr[target.iv] = 1;
  } else {
    dr = rest.J.completeOrthogonalDecomposition().pseudoInverse() * Eigen::VectorXd::Unit(6, target.row);
    L.commanded = rest.J.row(target.row).dot(dr);
  }
  L.dr = dr;
  close_loop(model, options, rest, dr, ctx, L);

  // A force instead of the reference: on the joint's actuator, or J' d at the TCP. Only the
  // smooth excitations feed the reference's derivatives.
  const bool force = options.input != Input::Reference;
  const Excitation::Kind kind = options.excitation.kind;
  L.derivatives = !force && (kind == Excitation::Kind::Sine || kind == Excitation::Kind::Chirp || kind == Excitation::Kind::Multisine);
  if (force) {
    L.b0.setZero();
    if (target.iv >= 0) {
      L.b0[rest.own[target.iv]] = 1;
      L.input_coordinate = rest.own[target.iv];
    } else {
      L.b0.head(nv) = rest.J.row(target.row).transpose();
    }
  }
  if (!L.derivatives) L.b1.setZero(), L.b2.setZero();
  // The output: the joint (its link or its motor) or the TCP along d.
  L.c = Eigen::RowVectorXd::Zero(n);
  if (target.iv >= 0) {
    L.output_coordinate = options.measure_motor ? rest.own[target.iv] : target.iv;
    L.c[L.output_coordinate] = 1;
  } else {
    L.c.head(nv) = rest.J.row(target.row);
  }
  return L;
}

std::vector<Mode> modes(const LinearModel& L) {
  const int n = static_cast<int>(L.M.rows());
  std::vector<Mode> out;
  if (n == 0) return out;
  Eigen::VectorXd lambda(n);
  Eigen::MatrixXd right(n, n), left(n, n);
  const double scale = std::max(1.0, L.K.cwiseAbs().maxCoeff());
  if ((L.K - L.K.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * scale) {
    // Symmetric: K phi = w^2 M phi with M-orthonormal shapes; the left shapes are the right ones.
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(L.K, L.M);
    if (es.info() != Eigen::Success) throw Error("modes: the eigenproblem did not converge");
    lambda = es.eigenvalues();
    right = es.eigenvectors();
    left = right;
  } else {
    // Computed torque's Mc Kp with unequal gains: M^-1 K is not symmetric; its left
    // eigenvectors (those of M^-1 K') pair with the right ones for the damping projection.
    const Eigen::MatrixXd A = L.M.lu().solve(L.K), At = L.M.lu().solve(Eigen::MatrixXd(L.K.transpose()));
    const Eigen::EigenSolver<Eigen::MatrixXd> er(A), el(At);
    std::vector<bool> used(n, false);
    for (int i = 0; i < n; ++i) {
      lambda[i] = er.eigenvalues()[i].real();
      right.col(i) = er.eigenvectors().col(i).real();
      int best = -1;
      for (int j = 0; j < n; ++j)
        if (!used[j] && (best < 0 || std::abs(el.eigenvalues()[j] - er.eigenvalues()[i]) <
                                          std::abs(el.eigenvalues()[best] - er.eigenvalues()[i])))
          best = j;
      used[best] = true;
      left.col(i) = el.eigenvectors().col(best).real();
    }
  }
  const double big = lambda.cwiseAbs().maxCoeff();
  for (int i = 0; i < n; ++i) {
    Mode m;
    const double l = lambda[i];
    const double w = std::sqrt(std::abs(l));
    const bool zero = std::abs(l) <= 1e-12 * std::max(big, 1e-300);
    m.unstable = l < 0 && !zero;
    m.f_hz = zero ? 0.0 : w / (2 * M_PI);
    const Eigen::VectorXd phi = right.col(i), psi = left.col(i);
    if (!zero && !m.unstable) {
      const double mass = psi.dot(L.M * phi);
      if (std::abs(mass) > 0) {
        m.damping_ratio = psi.dot(L.D * phi) / (2 * w * mass);
        if (L.c.size() == n && L.b0.size() == n) m.participation = L.c.dot(phi) * psi.dot(L.b0) / (mass * l);
      }
      // Semi-implicit Euler rings an undamped mode at (2/dt) asin(w dt / 2).
      const double x = w * L.dt / 2;
      m.f_discrete_hz = x < 1 ? 2 / L.dt * std::asin(x) / (2 * M_PI) : std::nan("");
    }
    Eigen::Index at = 0;
    phi.cwiseAbs().maxCoeff(&at);
    const double norm = phi[at] != 0 ? phi[at] : 1.0;
    for (int k = 0; k < n; ++k) m.shape.emplace_back(L.coordinates[k], phi[k] / norm);
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(), [](const Mode& a, const Mode& b) { return a.f_hz < b.f_hz; });
  return out;
}

std::vector<double> antiresonances(const LinearModel& L) {
  const int c = L.input_coordinate;
  if (c < 0 || c != L.output_coordinate) return {};
  const int n = static_cast<int>(L.M.rows());
  if (n < 2) return {};
  // The coordinate held: the rest's natural frequencies are where the driven point stands still.
  std::vector<int> keep;
  for (int i = 0; i < n; ++i)
    if (i != c) keep.push_back(i);
  const int m = n - 1;
  Eigen::MatrixXd M(m, m), K(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      M(i, j) = L.M(keep[i], keep[j]);
      K(i, j) = L.K(keep[i], keep[j]);
    }
  const Eigen::EigenSolver<Eigen::MatrixXd> es(Eigen::MatrixXd(M.lu().solve(K)));
  std::vector<double> out;
  for (int i = 0; i < m; ++i) {
    const double l = es.eigenvalues()[i].real();
    if (l > 0) out.push_back(std::sqrt(l) / (2 * M_PI));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::complex<double> frequency_response(const LinearModel& L, double f_hz, bool discrete) {
  using cd = std::complex<double>;
  const double w = 2 * M_PI * f_hz;
  const cd s(0, w);
  cd s1 = s, s2 = s * s;
  if (discrete) {
    const cd z = std::exp(s * L.dt);
    s1 = (z - 1.0) / (L.dt * z);
    s2 = (z - 1.0) * (z - 1.0) / (L.dt * L.dt * z);
  }
  const Eigen::MatrixXcd Z = L.M.cast<cd>() * s2 + L.D.cast<cd>() * s1 + L.K.cast<cd>();
  // The reference's derivatives are the excitation's own (analytic), in both cases.
  const Eigen::VectorXcd B = L.b0.cast<cd>() + s * L.b1.cast<cd>() + s * s * L.b2.cast<cd>();
  const Eigen::VectorXcd x = Z.partialPivLu().solve(B);
  return (L.c.cast<cd>() * x)(0, 0);
}

}  // namespace klimt::response
