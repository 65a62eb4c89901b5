// Controllers in independent coordinates: computed torque (klimt's RNEA feed-forward with PD on
// the tracking error), PD only, and passive.
#include <cmath>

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

struct Controller::Impl {
  Impl(const Model& plant, const ControllerOptions& o)
      : options(o), model(o.model ? *o.model : plant), data(model), a_cmd(model.nv), effort(model.nv) {}
  ControllerOptions options;
  const Model& model;  // the dynamics the controller believes in
  Data data;
  Eigen::VectorXd kp, kd, a_cmd, effort;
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
  for (int k = 0; k < m.nv; ++k) s.effort[k] = m.joints[m.independent[k]].effort;
  const double w = options.omega, z = options.zeta;
  if (options.kind == ControllerKind::ComputedTorque) {
    // Gains of the error dynamics e'' + Kd e' + Kp e = 0 (unit: 1/s^2 and 1/s).
    s.kp = Eigen::VectorXd::Constant(m.nv, w * w);
    s.kd = Eigen::VectorXd::Constant(m.nv, 2 * z * w);
  } else {
    // Joint-space gains scaled by each joint's own inertia at the initial pose.
    Eigen::MatrixXd M(m.nv, m.nv);
    crba(m, s.data, m.q_initial, M);
    s.kp = M.diagonal() * w * w;
    s.kd = M.diagonal() * 2 * z * w;
  }
  auto take = [&](const Eigen::VectorXd& given, Eigen::VectorXd& gain, const char* name) {
    if (given.size() == 0) return;
    if (given.size() != m.nv)
      throw Error(std::string("controller: ") + name + " needs " + std::to_string(m.nv) + " values, got " +
                  std::to_string(given.size()));
    if (!given.allFinite() || (given.array() < 0).any())
      throw Error(std::string("controller: ") + name + " must be finite and not negative");
    gain = given;
  };
  take(options.kp, s.kp, "kp");
  take(options.kd, s.kd, "kd");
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
      tau = s.kp.cwiseProduct(q_ref - q) + s.kd.cwiseProduct(v_ref - v);
      break;
    case ControllerKind::ComputedTorque:
      s.a_cmd = a_ref + s.kp.cwiseProduct(q_ref - q) + s.kd.cwiseProduct(v_ref - v);
      rnea(s.model, s.data, q, v, s.a_cmd, tau, s.options.gravity);
      break;
  }
  for (int k = 0; k < tau.size(); ++k) {
    const double limit = s.effort[k];
    saturated[k] = std::abs(tau[k]) > limit;
    if (saturated[k]) tau[k] = std::copysign(limit, tau[k]);
  }
}

const ControllerOptions& Controller::options() const { return impl_->options; }
const Eigen::VectorXd& Controller::kp() const { return impl_->kp; }
const Eigen::VectorXd& Controller::kd() const { return impl_->kd; }

}  // namespace klimt::sim
