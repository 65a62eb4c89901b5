#include "model/coupling.hpp"

#include <muParser.h>

#include <cctype>
#include <cmath>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "model/checks.hpp"

namespace klimt::detail {

struct Expression::Impl {
  mu::Parser parser;
};

namespace {
bool is_identifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  return true;
}
}  // namespace

Expression::Expression(const std::string& fn, const std::vector<std::string>& names,
                       const std::string& context)
    : impl_(std::make_unique<Impl>()), inputs_(names.size(), 0.0) {
  try {
    mu::Parser& p = impl_->parser;
    const int m = static_cast<int>(names.size());
    if (m == 1) p.DefineVar("x", &inputs_[0]);
    for (int i = 0; i < m; ++i) {
      p.DefineVar("x" + std::to_string(i + 1), &inputs_[i]);
      if (is_identifier(names[i]) && names[i] != "x" && names[i].rfind("x", 0) != 0)
        p.DefineVar(names[i], &inputs_[i]);
    }
    p.SetExpr(fn);
    p.Eval();  // forces parsing: syntax errors and unknown variables surface here
  } catch (const mu::Parser::exception_type& e) {
    throw Error(context + ": expression '" + fn + "': " + e.GetMsg());
  }
}

Expression::~Expression() = default;

double Expression::eval() {
  try {
    return impl_->parser.Eval();
  } catch (const mu::Parser::exception_type&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

std::optional<std::pair<double, double>> affine_form(Expression& e) {
  if (e.size() != 1) return std::nullopt;
  auto f = [&](double x) {
    e.inputs()[0] = x;
    return e.eval();
  };
  const double f0 = f(0), k = f(1) - f0;
  if (!std::isfinite(f0) || !std::isfinite(k)) return std::nullopt;
  for (double x : {-3.0, -1.0, 0.5, 2.0, 7.0})
    if (std::abs(f(x) - (f0 + k * x)) > 1e-12 * (1 + std::abs(f0) + std::abs(k * x))) return std::nullopt;
  return std::make_pair(k, f0);
}

std::optional<std::pair<double, double>> linear_dependency(const Dependency& d, const std::string& context) {
  if (d.on.size() != 1) return std::nullopt;
  if (d.is_linear_form()) return std::make_pair(d.multiplier, d.offset);
  Expression e(d.fn, d.on, context);
  return affine_form(e);
}

}  // namespace klimt::detail

namespace klimt {

void detail::CouplingEvaluatorsDeleter::operator()(CouplingEvaluators* p) const { delete p; }

Data::Data(const Model& model)
    : q_all(Eigen::VectorXd::Zero(model.nq_all)),
      X_WB(model.bodies.size(), Eigen::Isometry3d::Identity()),
      X_WF(model.frames.size(), Eigen::Isometry3d::Identity()),
      dqall_dq(Eigen::MatrixXd::Zero(model.nv_all, model.nv)),
      sin_q(Eigen::VectorXd::Zero(model.nq_all)),
      cos_q(Eigen::VectorXd::Zero(model.nq_all)),
      J_all(Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv_all)),
      S(model.bodies.size(), Eigen::Matrix<double, 6, 1>::Zero()),
      sv(model.bodies.size(), Eigen::Matrix<double, 6, 1>::Zero()),
      sa(model.bodies.size(), Eigen::Matrix<double, 6, 1>::Zero()),
      sf(model.bodies.size(), Eigen::Matrix<double, 6, 1>::Zero()),
      I_W(model.bodies.size(), Eigen::Matrix<double, 6, 6>::Zero()),
      Ic(model.bodies.size(), Eigen::Matrix<double, 6, 6>::Zero()),
      v_all(Eigen::VectorXd::Zero(model.nv_all)),
      a_all(Eigen::VectorXd::Zero(model.nv_all)),
      tau_all(Eigen::VectorXd::Zero(model.nv_all)),
      h(Eigen::VectorXd::Zero(model.nv)),
      rhs(Eigen::VectorXd::Zero(model.nv)),
      M_all(Eigen::MatrixXd::Zero(model.nv_all, model.nv_all)),
      GtM(Eigen::MatrixXd::Zero(model.nv, model.nv_all)),
      M(Eigen::MatrixXd::Zero(model.nv, model.nv)),
      tau_link(Eigen::VectorXd::Zero(model.nv)),
      evaluators(new detail::CouplingEvaluators) {
  llt.compute(Eigen::MatrixXd::Identity(model.nv, model.nv));  // sized once (no allocation later)
  for (const Coupling& c : model.couplings) {
    coupling_gradient.push_back(Eigen::VectorXd::Zero(static_cast<int>(c.inputs.size())));
    if (c.linear) {
      evaluators->expr.emplace_back();
      continue;
    }
    std::vector<std::string> names;
    for (int j : c.inputs) names.push_back(model.bodies[model.joints[j].body].name);
    evaluators->expr.push_back(
        std::make_unique<detail::Expression>(c.fn, names, model.joints[c.joint].name));
  }
  for (const JointInfo& j : model.joints)
    if (j.type == JointType::Floating) q_all[j.iq_all + 3] = 1;  // identity quaternion
}

namespace {

// evaluate_coupling() without the checks, for the loops below.
double evaluate(const Model& model, Data& data, int index) {
  const Coupling& c = model.couplings[index];
  if (c.linear) return c.multiplier * data.q_all[model.joints[c.inputs[0]].iq_all] + c.offset;
  detail::Expression& e = *data.evaluators->expr[index];
  double* in = e.inputs();
  for (size_t k = 0; k < c.inputs.size(); ++k) in[k] = data.q_all[model.joints[c.inputs[k]].iq_all];
  return e.eval();
}

}  // namespace

double evaluate_coupling(const Model& model, Data& data, int index) {
  detail::check_index("evaluate_coupling", "coupling", "couplings", index, static_cast<long>(model.couplings.size()),
                      &model);
  detail::check_data("evaluate_coupling", model, data);
  return evaluate(model, data, index);
}

void expand_dependent(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  detail::check_size("expand_dependent", "q", q.size(), model, detail::Dim::nq);
  detail::check_data("expand_dependent", model, data);
  if (model.couplings.empty()) {  // then every coordinate is independent, in the same order
    data.q_all = q;
    return;
  }
  for (int j : model.independent) {
    const JointInfo& ji = model.joints[j];
    for (int k = 0; k < ji.nq; ++k) data.q_all[ji.iq_all + k] = q[ji.iq + k];
  }
  for (int c = 0; c < static_cast<int>(model.couplings.size()); ++c)
    data.q_all[model.joints[model.couplings[c].joint].iq_all] = evaluate(model, data, c);
}

void coupling_jacobian(const Model& model, Data& data) {
  detail::check_data("coupling_jacobian", model, data);
  data.dqall_dq.setZero();
  for (int j : model.independent) {
    const JointInfo& ji = model.joints[j];
    data.dqall_dq.block(ji.iv_all, ji.iv, ji.nv, ji.nv).setIdentity();
  }
  for (int ci = 0; ci < static_cast<int>(model.couplings.size()); ++ci) {
    const Coupling& c = model.couplings[ci];
    Eigen::VectorXd& grad = data.coupling_gradient[ci];
    if (c.linear) {
      grad[0] = c.multiplier;
    } else {
      detail::Expression& e = *data.evaluators->expr[ci];
      double* in = e.inputs();
      for (size_t k = 0; k < c.inputs.size(); ++k) in[k] = data.q_all[model.joints[c.inputs[k]].iq_all];
      for (size_t k = 0; k < c.inputs.size(); ++k) {
        // Central differences: error O(h^2) ~ 1e-12 relative for smooth functions.
        const double x = in[k], h = 1e-6 * (1 + std::abs(x));
        in[k] = x + h;
        const double fp = e.eval();
        in[k] = x - h;
        const double fm = e.eval();
        in[k] = x;
        grad[k] = (fp - fm) / (2 * h);
      }
    }
    const int row = model.joints[c.joint].iv_all;
    data.dqall_dq.row(row).setZero();
    for (size_t k = 0; k < c.inputs.size(); ++k)
      data.dqall_dq.row(row) += grad[k] * data.dqall_dq.row(model.joints[c.inputs[k]].iv_all);
  }
}

}  // namespace klimt
