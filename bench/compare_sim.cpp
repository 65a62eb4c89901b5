#include "compare_sim.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "sim/world_access.hpp"

#ifdef KLIMT_HAVE_MUJOCO
#include <mujoco/mujoco.h>
#endif

namespace klimt::bench {
namespace {

using Clock = std::chrono::steady_clock;

// Median over interleaved batches of ~20 ms of the time per call of each side.
template <class A, class B>
std::pair<double, double> interleaved(A& a, B& b) {
  std::vector<double> ta, tb;
  long n = 200;
  for (int r = 0; r < 7; ++r) {
    for (auto [f, out] : {std::pair<std::function<void()>, std::vector<double>*>{a, &ta}, {b, &tb}}) {
      const auto start = Clock::now();
      for (long i = 0; i < n; ++i) f();
      const double s = std::chrono::duration<double>(Clock::now() - start).count();
      out->push_back(s / n * 1e9);
      if (r == 0 && s < 0.02) n = static_cast<long>(n * 0.02 / std::max(s, 1e-6)) + 1;
    }
  }
  std::sort(ta.begin(), ta.end());
  std::sort(tb.begin(), tb.end());
  return {ta[ta.size() / 2], tb[tb.size() / 2]};
}

#ifdef KLIMT_HAVE_MUJOCO
// The same robot for MuJoCo: bodies, joints, limits, inertias and mimic couplings (as joint
// equalities); no geoms, as the Bullet side collides with nothing here either.
std::string to_mjcf(const Model& m) {
  std::ostringstream x;
  x.precision(17);
  x << "<mujoco model='" << m.name << "'>\n<option timestep='0.001' gravity='0 0 -9.80665'/>\n<worldbody>\n";
  std::vector<std::vector<int>> children(m.bodies.size());
  std::vector<int> roots;
  for (size_t i = 0; i < m.bodies.size(); ++i)
    (m.bodies[i].parent < 0 ? roots : children[m.bodies[i].parent]).push_back(static_cast<int>(i));
  std::function<void(int)> body = [&](int i) {
    const Body& b = m.bodies[i];
    const Eigen::Quaterniond q(b.X_PJ.linear());
    x << "<body name='" << b.name << "' pos='" << b.X_PJ.translation().transpose() << "' quat='" << q.w() << ' '
      << q.x() << ' ' << q.y() << ' ' << q.z() << "'>\n";
    if (b.mass > 0) {
      const Eigen::Matrix3d& I = b.inertia;
      x << "<inertial pos='" << b.com.transpose() << "' mass='" << b.mass << "' fullinertia='" << I(0, 0) << ' '
        << I(1, 1) << ' ' << I(2, 2) << ' ' << I(0, 1) << ' ' << I(0, 2) << ' ' << I(1, 2) << "'/>\n";
    }
    if (b.joint >= 0) {
      const JointInfo& j = m.joints[b.joint];
      x << "<joint name='" << j.name << "' type='" << (j.type == JointType::Prismatic ? "slide" : "hinge")
        << "' axis='" << j.axis.transpose() << "'";
      if (std::isfinite(j.lower) && std::isfinite(j.upper))
        x << " limited='true' range='" << j.lower << ' ' << j.upper << "'";
      x << "/>\n";
    }
    for (int c : children[i]) body(c);
    x << "</body>\n";
  };
  for (int r : roots) body(r);
  x << "</worldbody>\n";
  if (!m.couplings.empty()) {
    x << "<equality>\n";
    for (const Coupling& c : m.couplings)
      if (c.linear)
        x << "<joint joint1='" << m.joints[c.joint].name << "' joint2='" << m.joints[c.inputs[0]].name
          << "' polycoef='" << c.offset << ' ' << c.multiplier << " 0 0 0'/>\n";
    x << "</equality>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}
#endif

}  // namespace

std::vector<SimRow> compare_simulation(const std::string& robot, const std::string& urdf) {
  std::vector<SimRow> rows;
  set_warning_handler([](const std::string&) {});
  const Model m = compile(load_robot(urdf));
  set_warning_handler({});
  sim::WorldOptions wo;
  wo.ground = false;

  // The middle of every joint's range (the Panda's zero pose lies outside joint 4's limits).
  Eigen::VectorXd q_mid = m.q_initial;
  for (int k = 0; k < m.nq; ++k) {
    const JointInfo& j = m.joints[m.independent[k]];
    if (std::isfinite(j.lower) && std::isfinite(j.upper)) q_mid[k] = 0.5 * (j.lower + j.upper);
  }

  // One step of the same multibody: klimt's World::step against Bullet's own stepSimulation with
  // the same joint torques (two worlds from the same model, evolving identically), holding the
  // arm against gravity at mid-range.
  {
    Data d(m);
    Eigen::VectorXd tau(m.nv);
    rnea(m, d, q_mid, Eigen::VectorXd::Zero(m.nv), Eigen::VectorXd::Zero(m.nv), tau);
    sim::World klimt_world(m, wo), bare_world(m, wo);
    klimt_world.set_state(q_mid, Eigen::VectorXd::Zero(m.nv));
    bare_world.set_state(q_mid, Eigen::VectorXd::Zero(m.nv));
    btMultiBodyDynamicsWorld* bw = sim::WorldAccess::bullet_world(bare_world);
    btMultiBody* mb = sim::WorldAccess::multibody(bare_world);
    klimt_world.set_torque(tau);
    std::vector<int> links;
    for (int k = 0; k < m.nv; ++k) links.push_back(m.joints[m.independent[k]].body);
    auto klimt_step = [&] { klimt_world.step(); };
    auto bare_step = [&] {
      mb->clearForcesAndTorques();
      for (int k = 0; k < m.nv; ++k) mb->addJointTorque(links[k], tau[k]);
      bw->stepSimulation(wo.dt, 0, wo.dt);
    };
    const auto [k_ns, b_ns] = interleaved(klimt_step, bare_step);
    rows.push_back({"step", robot, "bare Bullet 3.24 stepSimulation (same multibody)", k_ns, b_ns,
                    "klimt's layer: torques in, state out, divergence check"});
  }

  // A computed-torque PTP at 1 kHz: klimt's Simulation::step (controller with klimt's RNEA,
  // recording at 100 Hz) against MuJoCo holding a pose with its own bias forces and PD.
  {
    Eigen::VectorXd q1 = m.q_initial;
    for (int k = 0; k < m.nq; ++k) {
      const JointInfo& j = m.joints[m.independent[k]];
      if (std::isfinite(j.lower) && std::isfinite(j.upper)) q1[k] = j.lower + 0.7 * (j.upper - j.lower);
    }
    Motion mo;
    mo.kind = Motion::Kind::Ptp;
    for (int k = 0; k < m.nq; ++k) mo.joints.emplace_back(k, q1[k]);
    const Trajectory t = plan(m, {mo}, q_mid);
    sim::World w(m, wo);
    w.set_state(q_mid, Eigen::VectorXd::Zero(m.nv));
    sim::SimulationOptions so;
    auto sim = std::make_unique<sim::Simulation>(w, so);
    sim->follow(&t);
    long steps = 0;
    auto klimt_step = [&] {
      sim->step();
      if (++steps % 20000 == 0) {  // start the PTP again, the recording with it
        sim.reset();
        w.set_state(q_mid, Eigen::VectorXd::Zero(m.nv));
        sim = std::make_unique<sim::Simulation>(w, so);
        sim->follow(&t);
      }
    };
#ifdef KLIMT_HAVE_MUJOCO
    const std::filesystem::path xml = std::filesystem::temp_directory_path() / ("klimt_compare_" + robot + ".xml");
    std::ofstream(xml) << to_mjcf(m);
    char error[1000] = "";
    mjModel* mm = mj_loadXML(xml.c_str(), nullptr, error, sizeof error);
    if (!mm) throw Error("MuJoCo: " + std::string(error));
    mjData* md = mj_makeData(mm);
    mj_forward(mm, md);
    std::vector<double> hold(md->qpos, md->qpos + mm->nq);
    auto mujoco_step = [&] {
      for (int i = 0; i < mm->nv; ++i)
        md->qfrc_applied[i] = md->qfrc_bias[i] + 100 * (hold[i] - md->qpos[i]) - 20 * md->qvel[i];
      mj_step(mm, md);
    };
    const auto [k_ns, j_ns] = interleaved(klimt_step, mujoco_step);
    rows.push_back({"sim_ptp", robot, "MuJoCo " + std::string(mj_versionString()) + " mj_step (bias + PD)", k_ns,
                    j_ns, "klimt: Simulation::step, computed torque along a PTP, recording at 100 Hz"});
    mj_deleteData(md);
    mj_deleteModel(mm);
    std::filesystem::remove(xml);
#else
    auto nothing = [] {};
    const auto [k_ns, n_ns] = interleaved(klimt_step, nothing);
    (void)n_ns;
    rows.push_back({"sim_ptp", robot, "(MuJoCo not found at build time)", k_ns, 0,
                    "klimt: Simulation::step, computed torque along a PTP, recording at 100 Hz"});
#endif
  }
  return rows;
}

}  // namespace klimt::bench
