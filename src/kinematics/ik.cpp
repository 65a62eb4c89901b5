// Inverse kinematics by Levenberg-Marquardt with the adaptive damping of Sugihara ("Solvability-
// unconcerned inverse kinematics by the Levenberg-Marquardt method", IEEE T-RO 27(5), 2011):
// lambda = E(q) + bias, so that the step is Gauss-Newton near a solution and gradient descent
// far from it or near singularities. Joint limits are kept by clamping every step, random
// restarts inside the limits run until the time budget is spent.
#include "klimt/ik.hpp"

#include <chrono>
#include <cmath>

#include "model/checks.hpp"

namespace klimt {
namespace {

// An attempt must cut its error by this factor every window of iterations, or it is abandoned.
constexpr int kProgressWindow = 6;
constexpr double kProgressFactor = 0.7;

double wrap_angle(double a) {
  a = std::remainder(a, 2 * M_PI);  // (-pi, pi]
  return a;
}

}  // namespace

const char* to_string(IkStatus status) {
  switch (status) {
    case IkStatus::Solved: return "solved";
    case IkStatus::OutOfTime: return "out-of-time";
    case IkStatus::IterationLimit: return "iteration-limit";
  }
  return "?";
}

IkSolver::IkSolver(const Model& model) : model_(model), data_(model) {
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    if (j.nq == 1) vars_.emplace_back(j.iq, j.iv);
  }
  const int n = static_cast<int>(vars_.size());
  lower_ = Eigen::VectorXd::Constant(model.nq, -kInf);
  upper_ = Eigen::VectorXd::Constant(model.nq, kInf);
  wraps_.assign(model.nq, false);
  for (int ji : model.independent) {
    const JointInfo& j = model.joints[ji];
    if (j.nq != 1) continue;
    lower_[j.iq] = j.lower;
    upper_[j.iq] = j.upper;
    wraps_[j.iq] = j.type == JointType::Continuous;
  }
  // A linear coupling q_d = m q_i + o (through any chain of linear couplings) bounds q_i too.
  std::vector<double> mult(model.joints.size(), 1.0), off(model.joints.size(), 0.0);
  std::vector<int> root(model.joints.size(), -1);
  for (int ji : model.independent) root[ji] = ji;
  for (const Coupling& c : model.couplings) {
    if (!c.linear || root[c.inputs[0]] < 0) continue;
    const int in = c.inputs[0];
    mult[c.joint] = c.multiplier * mult[in];
    off[c.joint] = c.multiplier * off[in] + c.offset;
    root[c.joint] = root[in];
    const JointInfo& d = model.joints[c.joint];
    const JointInfo& r = model.joints[root[c.joint]];
    if (r.nq != 1 || mult[c.joint] == 0) continue;
    double lo = (d.lower - off[c.joint]) / mult[c.joint], hi = (d.upper - off[c.joint]) / mult[c.joint];
    if (mult[c.joint] < 0) std::swap(lo, hi);
    lower_[r.iq] = std::max(lower_[r.iq], lo);
    upper_[r.iq] = std::min(upper_[r.iq], hi);
  }
  mid_ = model.q_initial;
  for (const auto& [iq, iv] : vars_) {
    (void)iv;
    const double lo = std::isfinite(lower_[iq]) ? lower_[iq] : -M_PI;
    const double hi = std::isfinite(upper_[iq]) ? upper_[iq] : M_PI;
    mid_[iq] = 0.5 * (lo + hi);
  }
  q_ = q_try_ = q_best_ = model.q_initial;
  dq_ = g_ = z_ = Eigen::VectorXd::Zero(n);
  A_ = Eigen::MatrixXd::Zero(n, n);
  // Size the factorisation once (compute() on a matrix of the right size; assigning an LLT(n)
  // would copy its uninitialised status).
  llt_.compute(Eigen::MatrixXd::Identity(n, n));
  Jf_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv);
}

void IkSolver::random_configuration(Eigen::VectorXd& q) {
  for (const auto& [iq, iv] : vars_) {
    (void)iv;
    // xorshift64*: fast, allocation-free and reproducible.
    rng_state_ ^= rng_state_ >> 12;
    rng_state_ ^= rng_state_ << 25;
    rng_state_ ^= rng_state_ >> 27;
    const double u = static_cast<double>((rng_state_ * 2685821657736338717ULL) >> 11) * 0x1.0p-53;
    const double lo = std::isfinite(lower_[iq]) ? lower_[iq] : -M_PI;
    const double hi = std::isfinite(upper_[iq]) ? upper_[iq] : M_PI;
    q[iq] = lo + u * (hi - lo);
  }
}

bool IkSolver::dependents_within_limits() {
  for (const Coupling& c : model_.couplings) {
    const JointInfo& j = model_.joints[c.joint];
    const double v = data_.q_all[j.iq_all];
    if (!(v >= j.lower - 1e-12 && v <= j.upper + 1e-12)) return false;
  }
  return true;
}

// Weighted error of all targets at the current fk into e_try_; E = 1/2 e'e. Also the worst
// unweighted position and orientation errors.
double IkSolver::error(const std::vector<IkTarget>& targets, double& pos, double& rot) {
  pos = rot = 0;
  int row = 0;
  for (const IkTarget& t : targets) {
    const Eigen::Isometry3d& X = frame_pose(data_, t.frame);
    const Eigen::Vector3d ep = t.X_WT.translation() - X.translation();
    pos = std::max(pos, ep.norm());
    e_try_.segment<3>(row) = std::sqrt(t.weight_position) * ep;
    row += 3;
    if (!t.position_only) {
      const Eigen::AngleAxisd aa(t.X_WT.linear() * X.linear().transpose());
      rot = std::max(rot, std::abs(aa.angle()));
      e_try_.segment<3>(row) = std::sqrt(t.weight_orientation) * aa.angle() * aa.axis();
      row += 3;
    }
  }
  return 0.5 * e_try_.head(row).squaredNorm();
}

// ---- The steps of solve() ---------------------------------------------------------------

// What one solve() works towards, the same for every attempt.
struct IkSolver::Task {
  const std::vector<IkTarget>& targets;
  const IkOptions& options;
  const Eigen::VectorXd& reference;  ///< of the null-space objective
  bool use_null;
  Clock::time_point deadline;
};

// The configuration with the lowest error so far (in q_best_) and its errors.
struct IkSolver::Best {
  double E = kInf, pos = kInf, rot = kInf;
};

// The state of one attempt: the error at q_ and the damping.
struct IkSolver::Iterate {
  double E = 0, pos = 0, rot = 0;
  double mu = 1.0;  // grows while steps are rejected
  bool need_jacobian = true;
};

IkResult IkSolver::solve(const std::vector<IkTarget>& targets, const Eigen::VectorXd& seed, const IkOptions& options) {
  detail::check_size("IkSolver::solve", "seed", seed.size(), model_, detail::Dim::nq);
  for (const IkTarget& t : targets) detail::check_frame("IkSolver::solve", model_, t.frame);
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.time_budget));
  const int m = prepare(targets, seed, options);
  const Eigen::VectorXd& reference = options.null_space == NullSpace::MidRange ? mid_ : seed;
  const Task task{targets, options, reference,
                  options.null_space != NullSpace::None && static_cast<int>(vars_.size()) > m, deadline};
  IkResult result;
  Best best;
  q_best_ = q_;
  AttemptEnd end = AttemptEnd::GaveUp;
  for (int attempt = 0; attempt <= options.max_restarts && end == AttemptEnd::GaveUp; ++attempt) {
    if (attempt > 0) {
      random_configuration(q_);
      ++result.restarts;
    }
    end = run_attempt(task, best, result.iterations);
  }
  finish(targets, end, best, result);
  result.time_us = std::chrono::duration<double, std::micro>(Clock::now() - start).count();
  return result;
}

// Sizes the workspace for the layout of `targets` (once per layout, not per call) and puts the
// seed, clamped into the limits, in q_. Returns the number of task rows.
int IkSolver::prepare(const std::vector<IkTarget>& targets, const Eigen::VectorXd& seed, const IkOptions& options) {
  const int n = static_cast<int>(vars_.size());
  int m = 0;
  for (const IkTarget& t : targets) m += t.position_only ? 3 : 6;
  if (e_.size() != m) {
    e_ = e_try_ = Eigen::VectorXd::Zero(m);
    J_ = Eigen::MatrixXd::Zero(m, n);
    B_ = Eigen::MatrixXd::Zero(m, m);
    y_ = u_ = Eigen::VectorXd::Zero(m);
    llt_null_.compute(Eigen::MatrixXd::Identity(m, m));
  }
  rng_state_ = 0x9E3779B97F4A7C15ULL ^ (options.seed + 1);
  q_ = seed;
  for (const auto& [iq, iv] : vars_) {
    (void)iv;
    if (wraps_[iq]) q_[iq] = wrap_angle(q_[iq]);
    q_[iq] = std::min(std::max(q_[iq], lower_[iq]), upper_[iq]);
  }
  return m;
}

// One attempt from q_: Levenberg-Marquardt iterations until the tolerance is reached, the
// iteration limit, too slow progress, a stuck step or the deadline. Keeps the best
// configuration that respects the dependent joints' limits in q_best_.
IkSolver::AttemptEnd IkSolver::run_attempt(const Task& task, Best& best, int& iterations) {
  const IkOptions& options = task.options;
  fk(model_, data_, q_);
  Iterate s;
  s.E = error(task.targets, s.pos, s.rot);
  e_ = e_try_;
  double E_checkpoint = s.E;
  for (int it = 0; it < options.max_iterations; ++it) {
    // Slow progress means a local minimum or a joint limit in the way: restarting elsewhere
    // is cheaper than crawling.
    if (it > 0 && it % kProgressWindow == 0) {
      if (s.E > kProgressFactor * E_checkpoint) break;
      E_checkpoint = s.E;
    }
    const bool within = s.pos <= options.tolerance_position && s.rot <= options.tolerance_orientation;
    if (s.E < best.E && dependents_within_limits()) {
      best.E = s.E;
      best.pos = s.pos;
      best.rot = s.rot;
      q_best_ = q_;
    }
    if (within && dependents_within_limits()) {
      q_best_ = q_;
      best.pos = s.pos;
      best.rot = s.rot;
      return AttemptEnd::Solved;
    }
    if ((it & 7) == 7 && Clock::now() > task.deadline) return AttemptEnd::OutOfTime;
    if (s.need_jacobian) {
      task_jacobian(task.targets);
      s.need_jacobian = false;
    }
    ++iterations;
    if (!lm_iteration(task, s)) break;
  }
  return Clock::now() > task.deadline ? AttemptEnd::OutOfTime : AttemptEnd::GaveUp;
}

// The weighted task Jacobian J_ (rows as in error()) at the current fk, and the gradient g_ = J'e.
void IkSolver::task_jacobian(const std::vector<IkTarget>& targets) {
  const int n = static_cast<int>(vars_.size());
  int row = 0;
  for (const IkTarget& t : targets) {
    jacobian(model_, data_, t.frame, Expressed::World, Jf_);
    const double wp = std::sqrt(t.weight_position), wr = std::sqrt(t.weight_orientation);
    for (int k = 0; k < n; ++k) J_.block<3, 1>(row, k) = wp * Jf_.block<3, 1>(0, vars_[k].second);
    row += 3;
    if (!t.position_only) {
      for (int k = 0; k < n; ++k) J_.block<3, 1>(row, k) = wr * Jf_.block<3, 1>(3, vars_[k].second);
      row += 3;
    }
  }
  g_.noalias() = J_.transpose() * e_;
}

// One damped step from q_, kept when it lowers the error (and the damping then shrinks), undone
// otherwise (and the damping grows). False when the attempt is stuck: a local minimum or a limit.
bool IkSolver::lm_iteration(const Task& task, Iterate& s) {
  const int n = static_cast<int>(vars_.size());
  // (J'J + lambda I) dq = J'e with lambda = mu (E + bias).
  const double lambda = s.mu * (s.E + 1e-9);
  A_.noalias() = J_.transpose() * J_;
  A_.diagonal().array() += lambda;
  llt_.compute(A_);
  dq_ = llt_.solve(g_);
  if (task.use_null) {
    // Move towards the reference in the null space of the task: z - J+ J z.
    for (int k = 0; k < n; ++k)
      z_[k] = task.options.null_space_gain * (task.reference[vars_[k].first] - q_[vars_[k].first]);
    y_.noalias() = J_ * z_;
    B_.noalias() = J_ * J_.transpose();
    B_.diagonal().array() += 1e-9 + lambda;
    llt_null_.compute(B_);
    u_ = llt_null_.solve(y_);
    z_.noalias() -= J_.transpose() * u_;
    dq_ += z_;
  }
  q_try_ = q_;
  double step = 0;
  for (int k = 0; k < n; ++k) {
    const int iq = vars_[k].first;
    double v = q_[iq] + dq_[k];
    if (wraps_[iq]) v = wrap_angle(v);
    v = std::min(std::max(v, lower_[iq]), upper_[iq]);
    step = std::max(step, std::abs(v - q_[iq]));
    q_try_[iq] = v;
  }
  fk(model_, data_, q_try_);
  double pos_try, rot_try;
  const double E_try = error(task.targets, pos_try, rot_try);
  if (E_try < s.E && dependents_within_limits()) {
    q_.swap(q_try_);
    e_ = e_try_;
    s.E = E_try;
    s.pos = pos_try;
    s.rot = rot_try;
    s.mu = std::max(s.mu * 0.5, 1e-3);
    s.need_jacobian = true;
    return true;
  }
  s.mu *= 8;
  fk(model_, data_, q_);  // back to the accepted configuration
  return !(s.mu > 1e10 || step < 1e-15);
}

// The result: the best configuration, its errors, and why not when no attempt solved it.
void IkSolver::finish(const std::vector<IkTarget>& targets, AttemptEnd end, const Best& best, IkResult& result) const {
  result.q = q_best_;
  result.pos_error = best.pos;
  result.rot_error = best.rot;
  bool has_orientation = false;
  for (const IkTarget& t : targets) has_orientation = has_orientation || !t.position_only;
  if (!has_orientation) result.rot_error = 0;
  result.success = end == AttemptEnd::Solved;
  result.status = end == AttemptEnd::Solved      ? IkStatus::Solved
                  : end == AttemptEnd::OutOfTime ? IkStatus::OutOfTime
                                                 : IkStatus::IterationLimit;
  if (!result.success) {
    result.reason = end == AttemptEnd::OutOfTime ? "time budget spent without reaching the tolerance"
                                                 : "no solution within the iteration and restart limits";
    if (best.pos > 1e-3 || best.rot > 1e-2) result.reason += " (the target may be out of reach)";
  }
}

}  // namespace klimt
