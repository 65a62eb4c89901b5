// What a run's recording is compared against: the plan at the recorded times (velocities and
// inverse-dynamics torques), and the CSV of planned and simulated joint values.
#include <cmath>
#include <sstream>

#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "run/internal.hpp"
#include "sim/recording_csv.hpp"

namespace klimt::run {

void planned_at_samples(RunData& data) {
  const Model& m = data.assembly->model;
  const ScenePlan& plan = *data.plan;
  Data d(m);
  // The plan has a rate per coordinate (nq); velocities are per independent velocity (nv): the
  // same but for a floating root, whose planned twist is zero.
  Eigen::VectorXd q(m.nq), vq(m.nq), aq(m.nq), v = Eigen::VectorXd::Zero(m.nv), a = Eigen::VectorXd::Zero(m.nv), tau(m.nv);
  data.qd_plan.clear();
  data.tau_plan.clear();
  for (double t : data.recording.t) {
    plan.sample(t, q, vq, aq);
    for (int ji : m.independent)
      if (m.joints[ji].nq == 1) {
        v[m.joints[ji].iv] = vq[m.joints[ji].iq];
        a[m.joints[ji].iv] = aq[m.joints[ji].iq];
      }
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
  // Every joint but the floating roots (whose poses are in the base columns).
  std::vector<int> joint;
  for (int j = 0; j < static_cast<int>(m.joints.size()); ++j)
    if (!r.is_base(j)) joint.push_back(j);
  std::ostringstream out;
  out.precision(9);
  out << "t";
  for (const char* kind : {"q_plan", "q", "qd_plan", "qd"})
    for (int j : joint) out << ',' << kind << ':' << r.joints[j];
  for (int j : joint)
    if (m.joints[j].iv >= 0) out << ",tau_plan:" << r.joints[j];
  for (int j : joint) out << ",tau:" << r.joints[j];
  sim::base_columns_header(out, r);
  out << '\n';
  for (size_t k = 0; k < r.t.size(); ++k) {
    out << r.t[k];
    for (const auto* v : {&r.qref[k], &r.q[k], &data.qd_plan[k], &r.qd[k]})
      for (int j : joint) out << ',' << (*v)[j];
    for (int j : joint)
      if (m.joints[j].iv >= 0) out << ',' << data.tau_plan[k][m.joints[j].iv];
    for (int j : joint) out << ',' << r.tau[k][j];
    sim::base_columns_row(out, r, k);
    out << '\n';
  }
  return out.str();
}

}  // namespace klimt::run
