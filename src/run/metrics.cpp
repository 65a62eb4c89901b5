// What a run's recording is compared against: the plan at the recorded times (velocities and
// inverse-dynamics torques), and the CSV of planned and simulated joint values.
#include <cmath>
#include <sstream>

#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "run/internal.hpp"

namespace klimt::run {

void planned_at_samples(RunData& data) {
  const Model& m = data.assembly->model;
  const ScenePlan& plan = *data.plan;
  Data d(m);
  Eigen::VectorXd q(m.nq), v(m.nv), a(m.nv), tau(m.nv);
  data.qd_plan.clear();
  data.tau_plan.clear();
  for (double t : data.recording.t) {
    plan.sample(t, q, v, a);
    expand_dependent(m, d, q);
    coupling_jacobian(m, d);
    const Eigen::VectorXd v_all = d.dqall_dq * v;
    Eigen::VectorXd qd(m.joints.size());
    for (size_t j = 0; j < m.joints.size(); ++j) qd[j] = v_all[m.joints[j].iv_all];
    data.qd_plan.push_back(qd);
    try {
      rnea(m, d, q, v, a, tau, data.scene->simulation.world.gravity);
    } catch (const Error&) {
      tau.setConstant(std::nan(""));  // a model rnea does not cover (floating joints)
    }
    data.tau_plan.push_back(tau);
  }
}

std::string trajectory_csv(const RunData& data) {
  const Model& m = data.assembly->model;
  const sim::Recording& r = data.recording;
  std::ostringstream out;
  out.precision(9);
  out << "t";
  for (const char* kind : {"q_plan", "q", "qd_plan", "qd"})
    for (const std::string& n : r.joints) out << ',' << kind << ':' << n;
  for (size_t j = 0; j < m.joints.size(); ++j)
    if (m.joints[j].iv >= 0) out << ",tau_plan:" << r.joints[j];
  for (const std::string& n : r.joints) out << ",tau:" << n;
  out << '\n';
  for (size_t k = 0; k < r.t.size(); ++k) {
    out << r.t[k];
    for (const auto* v : {&r.qref[k], &r.q[k], &data.qd_plan[k], &r.qd[k]})
      for (Eigen::Index j = 0; j < v->size(); ++j) out << ',' << (*v)[j];
    for (size_t j = 0; j < m.joints.size(); ++j)
      if (m.joints[j].iv >= 0) out << ',' << data.tau_plan[k][m.joints[j].iv];
    for (Eigen::Index j = 0; j < r.tau[k].size(); ++j) out << ',' << r.tau[k][j];
    out << '\n';
  }
  return out.str();
}

}  // namespace klimt::run
