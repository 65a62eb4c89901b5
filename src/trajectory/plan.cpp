// Planning motions into a trajectory: joint-space moves from synchronised profiles, Cartesian
// moves (LIN, CIRC) through IK per sample with time scaling, blends by superposition.
#include <algorithm>
#include <cmath>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/trajectory.hpp"

namespace klimt {
namespace {

std::string at_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "at t = %.4f s", t);
  return buf;
}

// Limits of the independent scalar coordinates, with documented defaults where none are given.
struct Limits {
  std::vector<int> iq;  ///< independent scalar coordinates
  std::vector<std::string> name;
  std::vector<double> lower, upper, velocity, acceleration, jerk;
};

Limits independent_limits(const Model& m) {
  Limits l;
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.nq != 1) continue;
    const bool prismatic = j.type == JointType::Prismatic;
    l.iq.push_back(j.iq);
    l.name.push_back(j.name);
    l.lower.push_back(j.lower);
    l.upper.push_back(j.upper);
    const double v = std::isfinite(j.velocity) ? j.velocity
                     : prismatic               ? DefaultLimits::prismatic_velocity
                                               : DefaultLimits::revolute_velocity;
    const double a = std::isfinite(j.acceleration) ? j.acceleration
                     : prismatic                   ? DefaultLimits::prismatic_acceleration
                                                   : DefaultLimits::revolute_acceleration;
    l.velocity.push_back(v);
    l.acceleration.push_back(a);
    l.jerk.push_back(std::isfinite(j.jerk) ? j.jerk : DefaultLimits::jerk_per_acceleration * a);
  }
  return l;
}

// A joint-space move: every independent scalar coordinate on a synchronised profile.
class JointMove final : public MotionPlan {
 public:
  JointMove(SyncProfile profile, std::vector<int> iq)
      : profile_(std::move(profile)), iq_(std::move(iq)), state_(iq_.size()) {}
  double duration() const override { return profile_.duration(); }
  void sample(double t, Eigen::Ref<Eigen::VectorXd> dq, Eigen::Ref<Eigen::VectorXd> v,
              Eigen::Ref<Eigen::VectorXd> a) const override {
    profile_.sample(t, state_.data());
    for (size_t k = 0; k < iq_.size(); ++k) {
      dq[iq_[k]] = state_[k].p - profile_.axis(static_cast<int>(k)).start();
      v[iq_[k]] = state_[k].v;
      a[iq_[k]] = state_[k].a;
    }
  }

 private:
  SyncProfile profile_;
  std::vector<int> iq_;
  mutable std::vector<AxisState> state_;
};

// A move known at equally spaced samples (Cartesian motions after IK): cubic Hermite
// interpolation of the displacement with the sampled velocities, so it is C1.
class SampledMove final : public MotionPlan {
 public:
  SampledMove(double dt, Eigen::MatrixXd Q, Eigen::MatrixXd V) : dt_(dt), Q_(std::move(Q)), V_(std::move(V)) {}
  double duration() const override { return dt_ * static_cast<double>(Q_.cols() - 1); }
  void sample(double t, Eigen::Ref<Eigen::VectorXd> dq, Eigen::Ref<Eigen::VectorXd> v,
              Eigen::Ref<Eigen::VectorXd> a) const override {
    const int last = static_cast<int>(Q_.cols()) - 1;
    if (last <= 0) {
      dq = Q_.col(0);
      v.setZero();
      a.setZero();
      return;
    }
    const double x = std::clamp(t / dt_, 0.0, static_cast<double>(last));
    const int i = std::min(static_cast<int>(x), last - 1);
    const double s = x - i, s2 = s * s, s3 = s2 * s;
    // Hermite basis on [0, 1] and its derivatives (per unit s; velocities scale by dt).
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
    const double e00 = 12 * s - 6, e10 = 6 * s - 4, e01 = -12 * s + 6, e11 = 6 * s - 2;
    dq = h00 * Q_.col(i) + h10 * dt_ * V_.col(i) + h01 * Q_.col(i + 1) + h11 * dt_ * V_.col(i + 1);
    v = (d00 * Q_.col(i) + d10 * dt_ * V_.col(i) + d01 * Q_.col(i + 1) + d11 * dt_ * V_.col(i + 1)) / dt_;
    a = (e00 * Q_.col(i) + e10 * dt_ * V_.col(i) + e01 * Q_.col(i + 1) + e11 * dt_ * V_.col(i + 1)) / (dt_ * dt_);
  }

 private:
  double dt_;
  Eigen::MatrixXd Q_, V_;  ///< displacement and velocity per sample (columns)
};

// The TCP path of a LIN or CIRC motion, parametrised by path length and rotation angle.
struct CartesianPath {
  Eigen::Vector3d p0, p1;
  Eigen::Quaterniond r0, r1;
  double length = 0, angle = 0;
  bool circular = false;
  Eigen::Vector3d centre, u, w;  ///< circle: p(phi) = centre + radius (u cos phi + w sin phi)
  double radius = 0, sweep = 0;

  Eigen::Vector3d position(double s_len) const {
    if (length <= 0) return p0;
    const double f = s_len / length;
    if (!circular) return p0 + f * (p1 - p0);
    const double phi = f * sweep;
    return centre + radius * (u * std::cos(phi) + w * std::sin(phi));
  }
  Eigen::Quaterniond rotation(double s_ang) const { return angle <= 0 ? r0 : r0.slerp(s_ang / angle, r1); }
};

CartesianPath make_path(const Motion& m, const Eigen::Isometry3d& X0) {
  CartesianPath path;
  path.p0 = X0.translation();
  path.r0 = Eigen::Quaterniond(X0.linear());
  path.p1 = m.goal->xyz;
  path.r1 = m.goal->has_orientation ? m.goal->rotation : path.r0;
  if (path.r0.dot(path.r1) < 0) path.r1.coeffs() = -path.r1.coeffs();  // the short way round
  path.angle = path.r0.angularDistance(path.r1);
  if (m.kind == Motion::Kind::Lin) {
    path.length = (path.p1 - path.p0).norm();
    return path;
  }
  // CIRC: the circle through start, via and end (KRL/RAPID semantics: the via point's
  // orientation is not used).
  const Eigen::Vector3d a = path.p0, b = m.via, c = path.p1;
  const Eigen::Vector3d ab = b - a, ac = c - a, n = ab.cross(ac);
  if (n.norm() < 1e-9 * std::max(1.0, ab.norm() * ac.norm()))
    throw Error(m.label + ": start, via and end points are on one line (no circle through them)");
  const Eigen::Vector3d centre =
      a + (ac.squaredNorm() * n.cross(ab) + ab.squaredNorm() * ac.cross(n)) / (2 * n.squaredNorm());
  path.circular = true;
  path.centre = centre;
  path.radius = (a - centre).norm();
  path.u = (a - centre).normalized();
  path.w = n.normalized().cross(path.u);
  auto angle_of = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - centre;
    double phi = std::atan2(d.dot(path.w), d.dot(path.u));
    return phi < 0 ? phi + 2 * M_PI : phi;
  };
  path.sweep = angle_of(c);  // via lies between 0 and the end angle by the orientation of n
  path.length = path.radius * path.sweep;
  return path;
}

struct Planner {
  Planner(const Model& m, const PlanOptions& o) : model(m), options(o), limits(independent_limits(m)), ik(m), data(m) {}
  Planner(Model&&, const PlanOptions&) = delete;
  const Model& model;
  const PlanOptions& options;
  Limits limits;
  FrameId tcp;
  IkSolver ik;
  Data data;

  // Throws when a value lies outside a joint's limits.
  void check_inside(const Motion& m, const Eigen::VectorXd& q, double t) const {
    for (size_t k = 0; k < limits.iq.size(); ++k) {
      const double v = q[limits.iq[k]];
      if (v < limits.lower[k] - 1e-9 || v > limits.upper[k] + 1e-9)
        throw Error(m.label + ": " + at_time(t) + ": joint '" + limits.name[k] + "' would be at " + format_number(v) +
                    ", outside its limits [" + format_number(limits.lower[k]) + ", " + format_number(limits.upper[k]) + "]");
    }
  }

  std::shared_ptr<MotionPlan> joint_move(const Motion& m, const Eigen::VectorXd& q0, const Eigen::VectorXd& q1) const {
    std::vector<double> p0, p1;
    std::vector<AxisLimits> lim;
    for (size_t k = 0; k < limits.iq.size(); ++k) {
      p0.push_back(q0[limits.iq[k]]);
      p1.push_back(q1[limits.iq[k]]);
      AxisLimits a;
      a.velocity = m.speed * limits.velocity[k];
      a.acceleration = m.accel * limits.acceleration[k];
      a.jerk = m.accel * limits.jerk[k];
      lim.push_back(a);
    }
    return std::make_shared<JointMove>(SyncProfile(options.profile, p0, p1, lim), limits.iq);
  }

  std::string joint_at_limit(const Eigen::VectorXd& q) const {
    for (size_t k = 0; k < limits.iq.size(); ++k) {
      const double v = q[limits.iq[k]];
      if (std::abs(v - limits.lower[k]) < 1e-6 || std::abs(v - limits.upper[k]) < 1e-6)
        return "; joint '" + limits.name[k] + "' is at its limit";
    }
    return "";
  }

  // LIN / CIRC: IK at every sample, seeded by the previous one; slowed down as a whole until no
  // joint exceeds its velocity or acceleration limit.
  std::shared_ptr<MotionPlan> cartesian_move(const Motion& m, const Eigen::VectorXd& q0, double t_start,
                                             Eigen::VectorXd& q_end) {
    fk(model, data, q0);
    const CartesianPath path = make_path(m, frame_pose(data, tcp));
    if (m.speed <= 0 || m.accel <= 0) throw Error(m.label + ": speed and accel must be positive");
    AxisLimits lin{m.speed, m.accel, DefaultLimits::jerk_per_acceleration * m.accel};
    AxisLimits rot{options.rotation_speed, options.rotation_accel, DefaultLimits::jerk_per_acceleration * options.rotation_accel};
    SyncProfile profile(options.profile, {0.0, 0.0}, {path.length, path.angle}, {lin, rot});
    IkOptions io;
    io.tolerance_position = 1e-9;
    io.tolerance_orientation = 1e-9;
    io.max_restarts = 0;
    io.max_iterations = 50;
    io.time_budget = 0.01;
    const int nq = model.nq;
    for (int attempt = 0; attempt < 8; ++attempt) {
      const double T = profile.duration();
      const int n = std::max(1, static_cast<int>(std::ceil(T * options.rate)));
      const double dt = T > 0 ? T / n : 1.0 / options.rate;
      Eigen::MatrixXd Q(nq, n + 1), V(nq, n + 1);
      Eigen::VectorXd q = q0;
      AxisState st[2];
      IkTarget target;
      target.frame = tcp;
      for (int i = 0; i <= n; ++i) {
        profile.sample(i * dt, st);
        target.X_WT.translation() = path.position(st[0].p);
        target.X_WT.linear() = path.rotation(st[1].p).toRotationMatrix();
        const IkResult r = ik.solve({target}, q, io);
        const double t = t_start + i * dt;
        if (!r.success && (r.pos_error > 1e-7 || r.rot_error > 1e-6))
          throw Error(m.label + ": " + at_time(t) + ": the path cannot be followed (TCP off by " +
                      format_number(r.pos_error) + " m, " + format_number(r.rot_error) +
                      " rad): out of reach or a singularity" + joint_at_limit(r.q));
        for (size_t k = 0; k < limits.iq.size(); ++k) {
          const double step = std::abs(r.q[limits.iq[k]] - q[limits.iq[k]]);
          if (i > 0 && step > options.max_joint_step)
            throw Error(m.label + ": " + at_time(t) + ": configuration jump of " + format_number(step) + " in joint '" +
                        limits.name[k] + "' between two samples (a singularity on the path)");
        }
        q = r.q;
        Q.col(i) = q - q0;
      }
      // Velocities by central differences, zero at both ends (rest to rest).
      V.setZero();
      for (int i = 1; i < n; ++i) V.col(i) = (Q.col(i + 1) - Q.col(i - 1)) / (2 * dt);
      double ratio = 0;
      for (size_t k = 0; k < limits.iq.size(); ++k) {
        const int c = limits.iq[k];
        for (int i = 1; i < n; ++i) {
          ratio = std::max(ratio, std::abs(V(c, i)) / limits.velocity[k]);
          const double acc = (Q(c, i + 1) - 2 * Q(c, i) + Q(c, i - 1)) / (dt * dt);
          ratio = std::max(ratio, std::sqrt(std::abs(acc) / limits.acceleration[k]));
        }
      }
      if (ratio <= 1.0 || T == 0) {
        q_end = q;
        return std::make_shared<SampledMove>(dt, std::move(Q), std::move(V));
      }
      // Too fast for some joint: the line is slowed down (time scaling), never violated.
      // Velocity / r, acceleration / r^2, jerk / r^3 stretch the same profile r times in time.
      const double r = ratio * 1.02;
      for (AxisLimits* l : {&lin, &rot}) {
        l->velocity /= r;
        l->acceleration /= r * r;
        l->jerk /= r * r * r;
      }
      profile = SyncProfile(options.profile, {0.0, 0.0}, {path.length, path.angle}, {lin, rot});
    }
    throw Error(m.label + ": cannot be slowed down enough to keep every joint within its velocity and acceleration limits");
  }

  // How long before its end motion `k` comes within its blend radius of its end point.
  double blend_time(const Motion& m, const MotionPlan& p, const Eigen::VectorXd& q0) {
    if (m.blend <= 0 || p.duration() <= 0) return 0;
    Eigen::VectorXd dq(model.nq), v(model.nq), a(model.nq), end(model.nq);
    p.sample(p.duration(), end, v, a);
    const bool cartesian = m.kind == Motion::Kind::Lin || m.kind == Motion::Kind::Circ || m.goal.has_value();
    Eigen::Vector3d p_end = Eigen::Vector3d::Zero();
    if (cartesian) {
      fk(model, data, q0 + end);
      p_end = frame_pose(data, tcp).translation();
    }
    auto distance = [&](double t) {
      p.sample(t, dq, v, a);
      if (!cartesian) return (dq - end).cwiseAbs().maxCoeff();
      fk(model, data, q0 + dq);
      return (frame_pose(data, tcp).translation() - p_end).norm();
    };
    // The latest time at which the distance is still above the radius (bisection; the distance
    // to the end falls monotonically on these rest-to-rest moves).
    double lo = 0, hi = p.duration();
    if (distance(lo) <= m.blend) return p.duration();
    for (int i = 0; i < 50; ++i) {
      const double mid = 0.5 * (lo + hi);
      (distance(mid) > m.blend ? lo : hi) = mid;
    }
    return p.duration() - hi;
  }
};

}  // namespace

Trajectory plan(const Model& model, const std::vector<Motion>& motions, const Eigen::VectorXd& q_start,
                const PlanOptions& options) {
  if (q_start.size() != model.nq)
    throw Error("plan: start configuration has " + std::to_string(q_start.size()) + " values, the model '" +
                model.name + "' has nq = " + std::to_string(model.nq));
  if (!(options.rate > 0) || !std::isfinite(options.rate)) throw Error("plan: rate must be a positive number");
  Planner planner(model, options);
  if (!options.frame.empty()) {
    planner.tcp = require_frame(model, options.frame, "plan");
  } else {
    for (int f = 0; f < static_cast<int>(model.frames.size()) && !planner.tcp.valid(); ++f)
      if (model.frames[f].kind == EndEffectorKind::RTCP) planner.tcp.frame = f;
    if (!planner.tcp.valid()) planner.tcp.body = static_cast<int>(model.bodies.size()) - 1;
  }

  const FrameId default_tcp = planner.tcp;
  Trajectory tr;
  tr.q0_ = q_start;
  Eigen::VectorXd q = q_start;  // nominal configuration at the end of the motions so far
  double t = 0;                 // start time of the next motion
  double overlap = 0;           // blend of the previous motion into the next
  // The motion group that runs together (Motion::with_previous): where and when it started, and
  // what its motions moved so far.
  Eigen::VectorXd group_from = q_start, group_moved = Eigen::VectorXd::Zero(model.nq);
  double group_start = 0;
  for (const Motion& m : motions) {
    planner.tcp = m.frame.empty() ? default_tcp : require_frame(model, m.frame, m.label.empty() ? "plan" : m.label);
    const bool together = m.with_previous && m.kind != Motion::Kind::Wait && !tr.plans_.empty();
    if (m.with_previous && !together)
      throw Error(m.label + ": starts with the motion before it, but there is none (or it is a wait)");
    const Eigen::VectorXd q_from = together ? group_from : q;
    std::shared_ptr<MotionPlan> p;
    Eigen::VectorXd q_end = q_from;
    const double t_start = together ? group_start : std::max(0.0, t - overlap);
    switch (m.kind) {
      case Motion::Kind::Wait:
        tr.spans_.push_back({m.label, t, m.wait});
        t += m.wait;
        overlap = 0;
        continue;
      case Motion::Kind::Ptp:
      case Motion::Kind::Grip:
        if (m.goal) {
          IkTarget target;
          target.frame = planner.tcp;
          fk(model, planner.data, q_from);
          target.X_WT = frame_pose(planner.data, planner.tcp);
          target.X_WT.translation() = m.goal->xyz;
          if (m.goal->has_orientation) target.X_WT.linear() = m.goal->rotation.toRotationMatrix();
          IkOptions io;
          io.null_space = NullSpace::Seed;  // the solution near the current configuration
          io.time_budget = 0.05;
          const IkResult r = planner.ik.solve({target}, q_from, io);
          if (!r.success)
            throw Error(m.label + ": " + at_time(t_start) + ": target out of reach (best: " + format_number(r.pos_error) +
                        " m, " + format_number(r.rot_error) + " rad off)" + planner.joint_at_limit(r.q));
          q_end = r.q;
        }
        for (const auto& [iq, v] : m.joints) q_end[iq] = v;
        planner.check_inside(m, q_end, t_start);
        if (m.speed <= 0 || m.speed > 1 || m.accel <= 0 || m.accel > 1)
          throw Error(m.label + ": speed and accel of a joint move are fractions of the joint limits, in (0, 1]");
        p = planner.joint_move(m, q_from, q_end);
        break;
      case Motion::Kind::Lin:
      case Motion::Kind::Circ:
        p = planner.cartesian_move(m, q_from, t_start, q_end);
        break;
    }
    const Eigen::VectorXd moved = q_end - q_from;
    if (together) {
      // Displacements add up: the motions of a group must move different joints.
      for (int k = 0; k < model.nq; ++k)
        if (std::abs(moved[k]) > 1e-12 && std::abs(group_moved[k]) > 1e-12)
          throw Error(m.label + ": runs together with the motion before it, and both move coordinate " + std::to_string(k) +
                      " (motions that run together move different robots' joints)");
      tr.plans_.push_back(p);
      tr.t0_.push_back(group_start);
      tr.spans_.push_back({m.label, group_start, p->duration()});
      t = std::max(t, group_start + p->duration());
      group_moved += moved;
      q += moved;
      overlap = 0;
      continue;
    }
    // Blending: never more than half of either motion.
    const double start = std::max(0.0, t - std::min(overlap, 0.5 * p->duration()));
    tr.plans_.push_back(p);
    tr.t0_.push_back(start);
    tr.spans_.push_back({m.label, start, p->duration()});
    t = start + p->duration();
    overlap = std::min(planner.blend_time(m, *p, q), 0.5 * p->duration());
    group_from = q;
    group_start = start;
    group_moved = moved;
    q = q_end;
  }
  tr.duration_ = t;
  tr.dq_ = tr.dv_ = tr.da_ = Eigen::VectorXd::Zero(model.nq);
  return tr;
}

namespace {

[[noreturn, gnu::cold]] void throw_sample_size(const char* argument, Eigen::Index size, Eigen::Index expected) {
  throw Error(std::string("Trajectory::sample: ") + argument + " has " + std::to_string(size) +
              " entries, the trajectory has " + std::to_string(expected) + " coordinates");
}

}  // namespace

void Trajectory::sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                        Eigen::Ref<Eigen::VectorXd> a) const {
  const Eigen::Index n = q0_.size();
  if (q.size() != n) [[unlikely]]
    throw_sample_size("q", q.size(), n);
  if (v.size() != n) [[unlikely]]
    throw_sample_size("v", v.size(), n);
  if (a.size() != n) [[unlikely]]
    throw_sample_size("a", a.size(), n);
  q = q0_;
  v.setZero();
  a.setZero();
  for (size_t k = 0; k < plans_.size(); ++k) {
    const double tau = t - t0_[k];
    if (tau <= 0) break;  // motions are in time order
    const double T = plans_[k]->duration();
    plans_[k]->sample(std::min(tau, T), dq_, dv_, da_);
    q += dq_;
    if (tau < T) {
      v += dv_;
      a += da_;
    }
  }
}

JointTrajectory sample_joint_trajectory(const Model& model, const Trajectory& trajectory, double rate) {
  if (!(rate > 0) || !std::isfinite(rate)) throw Error("rate must be a positive number, not " + format_number(rate));
  JointTrajectory jt;
  std::vector<int> scalar;
  for (int ji = 0; ji < static_cast<int>(model.joints.size()); ++ji)
    if (model.joints[ji].nq == 1) {
      scalar.push_back(ji);
      jt.joint_names.push_back(model.joints[ji].name);
    }
  Data d(model);
  Eigen::VectorXd q(model.nq), v(model.nq), a(model.nq);
  const int n = static_cast<int>(std::ceil(trajectory.duration() * rate - 1e-9));
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(i / rate, trajectory.duration());
    trajectory.sample(t, q, v, a);
    expand_dependent(model, d, q);
    coupling_jacobian(model, d);
    // All velocities through the chain rule (exact for linear couplings; for expressions the
    // accelerations leave out the curvature term).
    const Eigen::VectorXd v_all = d.dqall_dq * v, a_all = d.dqall_dq * a;
    JointTrajectory::Point pt;
    pt.time_from_start = t;
    for (int ji : scalar) {
      const JointInfo& j = model.joints[ji];
      pt.positions.push_back(d.q_all[j.iq_all]);
      pt.velocities.push_back(v_all[j.iv_all]);
      pt.accelerations.push_back(a_all[j.iv_all]);
    }
    jt.points.push_back(std::move(pt));
  }
  return jt;
}

}  // namespace klimt
