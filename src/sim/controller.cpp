// Controllers in independent coordinates: computed torque (klimt's RNEA feed-forward with PD on
// the tracking error), PD only, and passive.
#include <cmath>
#include <vector>

#include "klimt/configuration.hpp"
#include "klimt/sim.hpp"
#include "model/checks.hpp"

namespace klimt::sim {

const char* to_string(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::ComputedTorque: return "computed-torque";
    case ControllerKind::Pd: return "pd";
    case ControllerKind::Passive: return "passive";
  }
  return "?";
}

ControllerKind parse_controller(const std::string& text) {
  for (ControllerKind k : {ControllerKind::ComputedTorque, ControllerKind::Pd, ControllerKind::Passive})
    if (text == to_string(k)) return k;
  throw Error("controller: unknown controller '" + text + "' (expected computed-torque, pd or passive)");
}

namespace {

// The joint whose velocities include independent velocity iv (a floating joint spans six).
int joint_of_velocity(const Model& m, int iv) {
  for (int ji : m.independent)
    if (iv >= m.joints[ji].iv && iv < m.joints[ji].iv + m.joints[ji].nv) return ji;
  return -1;
}

}  // namespace

Gains default_gains(const Model& m, const ControllerOptions& options, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (q.size() != m.nq)
    throw Error("controller: the configuration of the gains has " + std::to_string(q.size()) + " values, the model " +
                std::to_string(m.nq));
  const double w = options.omega, z = options.zeta;
  Gains g;
  if (options.kind != ControllerKind::Pd) {
    // Gains of the error dynamics e'' + Kd e' + Kp e = 0 (unit: 1/s^2 and 1/s).
    g.kp = Eigen::VectorXd::Constant(m.nv, w * w);
    g.kd = Eigen::VectorXd::Constant(m.nv, 2 * z * w);
  } else {
    // Joint-space gains scaled by each joint's own inertia at q.
    Data d(m);
    Eigen::MatrixXd M(m.nv, m.nv);
    crba(m, d, q, M);
    // An elastic joint's controller drives its motor, which carries the link through the spring.
    Eigen::VectorXd inertia = M.diagonal();
    for (int k : m.motors) inertia[m.joints[k].iv] += m.joints[k].elastic->motor_inertia;
    g.kp = inertia * w * w;
    g.kd = inertia * 2 * z * w;
  }
  auto valid = [](double v) { return std::isfinite(v) && v >= 0; };
  auto take = [&](const Eigen::VectorXd& given, Eigen::VectorXd& gain, const char* name) {
    if (given.size() == 0) return;
    if (given.size() != m.nv)
      throw Error(std::string("controller: ") + name + " needs " + std::to_string(m.nv) + " values, got " +
                  std::to_string(given.size()));
    if (!given.allFinite() || (given.array() < 0).any())
      throw Error(std::string("controller: ") + name + " must be finite and not negative");
    gain = given;
  };
  take(options.kp, g.kp, "kp");
  take(options.kd, g.kd, "kd");
  for (const ControllerOptions::GainOverride& o : options.overrides) {
    if (o.iv < 0 || o.iv >= m.nv)
      throw Error("controller: a gain override names velocity " + std::to_string(o.iv) + ", the model has " +
                  std::to_string(m.nv));
    if ((o.kp && !valid(*o.kp)) || (o.kd && !valid(*o.kd)))
      throw Error("controller: the gains of joint '" + m.joints[joint_of_velocity(m, o.iv)].name + "' must be finite and not negative");
    if (o.kp) g.kp[o.iv] = *o.kp;
    if (o.kd) g.kd[o.iv] = *o.kd;
  }
  return g;
}

struct Controller::Impl {
  Impl(const Model& plant, const ControllerOptions& o)
      : options(o), model(o.model ? *o.model : plant), data(model), a_cmd(model.nv), effort(model.nv),
        error(model.nv), motor_inertia(Eigen::VectorXd::Zero(model.nv)) {}
  ControllerOptions options;
  const Model& model;  // the dynamics the controller believes in
  Data data;
  Eigen::VectorXd kp, kd, a_cmd, effort;
  Eigen::VectorXd error;  // q_ref - q on the configuration space (configuration.hpp)
  // Floating roots are not actuated: the six velocities each spans get no torque.
  std::vector<int> floating_iv;
  Eigen::VectorXd motor_inertia;  // per independent joint; 0 for a rigid one
  bool elastic = false;
  // Joints with an effort override (grippers): computed torque feeds only their reference
  // forward (feedback 0 in a_cmd, so that the other joints do not answer a squeeze that never
  // happens) and adds their own PD, kp and kd scaled by their inertia at q_gains (N m/rad).
  Eigen::VectorXd feedback, drive_kp, drive_kd;
  bool drives = false;
};

Controller::Controller(const Model& model, const ControllerOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {
  Impl& s = *impl_;
  const Model& m = s.model;
  if (m.nv != model.nv)
    throw Error("controller: its model has " + std::to_string(m.nv) + " independent joints, the simulated one " +
                std::to_string(model.nv));
  if (!(options.omega > 0) || !(options.zeta >= 0))
    throw Error("controller: omega must be positive and zeta not negative, got " + format_number(options.omega) +
                " and " + format_number(options.zeta));
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.type == JointType::Floating) s.floating_iv.push_back(j.iv);
    for (int c = 0; c < j.nv; ++c) s.effort[j.iv + c] = j.effort;
    if (j.elastic) s.motor_inertia[j.iv] = j.elastic->motor_inertia;
  }
  s.elastic = !m.motors.empty();
  s.feedback = Eigen::VectorXd::Ones(m.nv);
  s.drive_kp = Eigen::VectorXd::Zero(m.nv);
  s.drive_kd = Eigen::VectorXd::Zero(m.nv);
  for (const ControllerOptions::GainOverride& o : options.overrides) {
    if (!o.effort) continue;
    if (o.iv < 0 || o.iv >= m.nv)
      throw Error("controller: an effort override names velocity " + std::to_string(o.iv) + ", the model has " +
                  std::to_string(m.nv));
    if (!(*o.effort > 0) || !std::isfinite(*o.effort))
      throw Error("controller: the effort of joint '" + m.joints[joint_of_velocity(m, o.iv)].name +
                  "' must be positive, got " + format_number(*o.effort));
    s.effort[o.iv] = *o.effort;
    s.drives = true;
  }
  const Eigen::VectorXd& q_gains = options.q_gains.size() ? options.q_gains : m.q_initial;
  Gains g = default_gains(m, options, q_gains);
  s.kp = std::move(g.kp);
  s.kd = std::move(g.kd);
  if (s.drives && options.kind == ControllerKind::ComputedTorque) {
    Data d(m);
    Eigen::MatrixXd M(m.nv, m.nv);
    crba(m, d, q_gains, M);
    for (const ControllerOptions::GainOverride& o : options.overrides) {
      if (!o.effort) continue;
      s.feedback[o.iv] = 0;
      s.drive_kp[o.iv] = s.kp[o.iv] * M(o.iv, o.iv);
      s.drive_kd[o.iv] = s.kd[o.iv] * M(o.iv, o.iv);
    }
  }
}

Controller::~Controller() = default;
Controller::Controller(Controller&&) noexcept = default;

void Controller::compute(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                         const Eigen::Ref<const Eigen::VectorXd>& q_ref, const Eigen::Ref<const Eigen::VectorXd>& v_ref,
                         const Eigen::Ref<const Eigen::VectorXd>& a_ref, Eigen::Ref<Eigen::VectorXd> tau,
                         Eigen::Ref<Eigen::VectorXi> saturated) {
  Impl& s = *impl_;
  using detail::Dim;
  const char* fn = "Controller::compute";
  detail::check_size(fn, "q", q.size(), s.model, Dim::nq);
  detail::check_size(fn, "v", v.size(), s.model, Dim::nv);
  detail::check_size(fn, "q_ref", q_ref.size(), s.model, Dim::nq);
  detail::check_size(fn, "v_ref", v_ref.size(), s.model, Dim::nv);
  detail::check_size(fn, "a_ref", a_ref.size(), s.model, Dim::nv);
  detail::check_size(fn, "tau", tau.size(), s.model, Dim::nv);
  detail::check_size(fn, "saturated", saturated.size(), s.model, Dim::nv);
  switch (s.options.kind) {
    case ControllerKind::Passive:
      tau.setZero();
      break;
    case ControllerKind::Pd:
      difference(s.model, q, q_ref, s.error);
      tau = s.kp.cwiseProduct(s.error) + s.kd.cwiseProduct(v_ref - v);
      break;
    case ControllerKind::ComputedTorque:
      difference(s.model, q, q_ref, s.error);
      s.a_cmd = a_ref + s.feedback.cwiseProduct(s.kp.cwiseProduct(s.error) + s.kd.cwiseProduct(v_ref - v));
      rnea(s.model, s.data, q, v, s.a_cmd, tau, s.options.gravity);
      // The motors of elastic joints are accelerated too (the links, through their springs).
      if (s.elastic) tau += s.motor_inertia.cwiseProduct(s.a_cmd);
      if (s.drives) tau += s.drive_kp.cwiseProduct(s.error) + s.drive_kd.cwiseProduct(v_ref - v);
      break;
  }
  for (int k = 0; k < tau.size(); ++k) {
    const double limit = s.effort[k];
    saturated[k] = std::abs(tau[k]) > limit;
    if (saturated[k]) tau[k] = std::copysign(limit, tau[k]);
  }
  // Computed torque on a floating robot asks the root for a wrench no motor gives: dropped (the
  // joints' share of it is what the motors can do), on every free robot of the model.
  for (int iv : s.floating_iv) {
    tau.segment<6>(iv).setZero();
    saturated.segment<6>(iv).setZero();
  }
}

const ControllerOptions& Controller::options() const { return impl_->options; }
const Eigen::VectorXd& Controller::kp() const { return impl_->kp; }
const Eigen::VectorXd& Controller::kd() const { return impl_->kd; }
const Eigen::VectorXd& Controller::effort() const { return impl_->effort; }

}  // namespace klimt::sim
