#include "compare_sim.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/sim.hpp"
#include "sim/world_access.hpp"

#ifdef KLIMT_HAVE_MUJOCO
#include <mujoco/mujoco.h>
#endif

namespace klimt::bench {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kBatches = 9;

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The time per step of two sides doing the same work: before every pair of batches `reset` puts
// both in the same state (untimed), each side then runs `steps` steps, the order alternating, and
// `check` compares their end states (it throws when they differ). The first pair warms up and is
// not counted. Medians in ns a step.
std::pair<double, double> paired_batches(long steps, const std::function<void()>& reset, const std::function<void()>& a,
                                         const std::function<void()>& b, const std::function<void()>& check) {
  std::vector<double> ta, tb;
  const auto run = [steps](const std::function<void()>& f) {
    const auto t0 = Clock::now();
    for (long i = 0; i < steps; ++i) f();
    return std::chrono::duration<double>(Clock::now() - t0).count() * 1e9 / static_cast<double>(steps);
  };
  for (int r = 0; r <= kBatches; ++r) {
    reset();
    double x = 0, y = 0;
    if (r % 2 == 0) {
      x = run(a);
      y = run(b);
    } else {
      y = run(b);
      x = run(a);
    }
    check();
    if (r > 0) {
      ta.push_back(x);
      tb.push_back(y);
    }
  }
  return {median_of(ta), median_of(tb)};
}

// Kinetic (armature included, as crba has it) plus potential energy of the model at (q, v): one
// formula for the end states of both sides.
double mechanical_energy(const Model& m, Data& d, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                         const Eigen::Vector3d& gravity) {
  Eigen::MatrixXd M(m.nv, m.nv);
  crba(m, d, q, M);  // runs fk
  double e = 0.5 * v.dot(M * v);
  for (size_t i = 0; i < m.bodies.size(); ++i) e -= m.bodies[i].mass * gravity.dot(d.X_WB[i] * m.bodies[i].com);
  return e;
}

#ifdef KLIMT_HAVE_MUJOCO
// The same robot for MuJoCo: bodies, joints with their limits (radians: MJCF's default unit is
// degrees), damping, friction and armature, inertias, and linear couplings as joint equalities;
// no geoms, so no contacts, as on the Bullet side (no ground, no self-collision).
std::string to_mjcf(const Model& m, double dt) {
  std::ostringstream x;
  x.precision(17);
  x << "<mujoco model='" << m.name << "'>\n<compiler angle='radian'/>\n<option timestep='" << dt
    << "' integrator='Euler' gravity='" << kGravity.transpose() << "'/>\n<worldbody>\n";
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
        << "' axis='" << j.axis.transpose() << "' damping='" << j.damping << "' frictionloss='" << j.friction
        << "' armature='" << j.armature << "'";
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
      x << "<joint joint1='" << m.joints[c.joint].name << "' joint2='" << m.joints[c.inputs[0]].name
        << "' polycoef='" << c.offset << ' ' << c.multiplier << " 0 0 0'/>\n";
    x << "</equality>\n";
  }
  x << "</mujoco>\n";
  return x.str();
}

// MuJoCo's warnings print to stdout by default (and klimt-compare --json would not parse); here
// they are collected, and any one of them fails the row.
std::string g_mujoco_warning;
void keep_mujoco_warning(const char* message) {
  if (g_mujoco_warning.empty()) g_mujoco_warning = message;
}

// klimt's joints in MuJoCo's arrays: the qpos and dof address of every joint with a coordinate.
struct MujocoMap {
  std::vector<int> qpos, dof;  // by klimt joint index
};

MujocoMap map_joints(const Model& m, const mjModel* mm) {
  MujocoMap map;
  for (const JointInfo& j : m.joints) {
    const int id = mj_name2id(mm, mjOBJ_JOINT, j.name.c_str());
    if (id < 0) throw Error("MuJoCo peer: joint '" + j.name + "' missing from the generated model");
    map.qpos.push_back(mm->jnt_qposadr[id]);
    map.dof.push_back(mm->jnt_dofadr[id]);
  }
  return map;
}

// MuJoCo's inverse dynamics at the accelerations a_all (klimt's all-coordinates order) and its
// state's velocities, into tau_all, with the joints' armature, damping and friction added as
// klimt's rnea adds them (mj_rne has none). `rne` is its workspace (mm->nv): no allocation.
void mujoco_inverse_dynamics(const Model& m, const mjModel* mm, mjData* md, const MujocoMap& map,
                             const Eigen::VectorXd& a_all, std::vector<mjtNum>& rne, Eigen::VectorXd& tau_all) {
  for (size_t k = 0; k < m.joints.size(); ++k) md->qacc[map.dof[k]] = a_all[m.joints[k].iv_all];
  mj_rne(mm, md, 1, rne.data());
  for (size_t k = 0; k < m.joints.size(); ++k) {
    const JointInfo& j = m.joints[k];
    const double vj = md->qvel[map.dof[k]];
    tau_all[j.iv_all] = rne[map.dof[k]] + j.armature * a_all[j.iv_all] + j.damping * vj +
                        (vj == 0 ? 0.0 : std::copysign(j.friction, vj));
  }
}

// The peer's model is the same robot: its joint ranges are the limits, its mass matrix (mj_fullM)
// is klimt's crba and its inverse dynamics (mj_rne with the joint losses added) klimt's rnea, at
// random states. Throws otherwise.
std::pair<double, double> verify_mujoco(const Model& m, const mjModel* mm, mjData* md, const MujocoMap& map,
                                        const Eigen::MatrixXd& G) {
  for (size_t k = 0; k < m.joints.size(); ++k) {
    const JointInfo& j = m.joints[k];
    const int id = mj_name2id(mm, mjOBJ_JOINT, j.name.c_str());
    if (std::isfinite(j.lower) && (std::abs(mm->jnt_range[2 * id] - j.lower) > 1e-12 ||
                                   std::abs(mm->jnt_range[2 * id + 1] - j.upper) > 1e-12))
      throw Error("MuJoCo peer: joint '" + j.name + "' range differs from the limits");
  }
  Data d(m);
  std::srand(3);
  auto uniform = [] { return 2.0 * std::rand() / RAND_MAX - 1.0; };
  Eigen::MatrixXd Mk(m.nv, m.nv), Mj_all(mm->nv, mm->nv);
  Eigen::VectorXd tau_k(m.nv), tau_all(mm->nv);
  std::vector<mjtNum> rne(mm->nv);
  double worst_M = 0, worst_tau = 0;
  for (int s = 0; s < 20; ++s) {
    Eigen::VectorXd q(m.nq), v(m.nv), a(m.nv);
    for (int k = 0; k < m.nq; ++k) {
      const JointInfo& j = m.joints[m.independent[k]];
      const double lo = std::isfinite(j.lower) ? j.lower : -M_PI, hi = std::isfinite(j.upper) ? j.upper : M_PI;
      q[k] = lo + (hi - lo) * 0.5 * (uniform() + 1);
      v[k] = uniform();
      a[k] = 3 * uniform();
    }
    expand_dependent(m, d, q);
    const Eigen::VectorXd v_all = G * v, a_all = G * a;
    for (size_t k = 0; k < m.joints.size(); ++k) {
      md->qpos[map.qpos[k]] = d.q_all[m.joints[k].iq_all];
      md->qvel[map.dof[k]] = v_all[m.joints[k].iv_all];
    }
    mj_forward(mm, md);
    // MuJoCo's matrices are in its dof order; klimt's all-coordinates order goes through the map.
    std::vector<mjtNum> dense(mm->nv * mm->nv);
    mj_fullM(mm, dense.data(), md->qM);
    for (size_t r = 0; r < m.joints.size(); ++r)
      for (size_t c = 0; c < m.joints.size(); ++c)
        Mj_all(m.joints[r].iv_all, m.joints[c].iv_all) = dense[map.dof[r] * mm->nv + map.dof[c]];
    crba(m, d, q, Mk);
    worst_M = std::max(worst_M, (G.transpose() * Mj_all * G - Mk).cwiseAbs().maxCoeff() / Mk.cwiseAbs().maxCoeff());
    mujoco_inverse_dynamics(m, mm, md, map, a_all, rne, tau_all);
    rnea(m, d, q, v, a, tau_k);
    worst_tau = std::max(worst_tau, (G.transpose() * tau_all - tau_k).cwiseAbs().maxCoeff() / tau_k.cwiseAbs().maxCoeff());
  }
  // MuJoCo diagonalises every body inertia when it compiles the model (principal axes, its own
  // eigensolver), which alone leaves about 3e-8 of the mass matrix; a different model is off by
  // far more than 1e-6.
  if (worst_M > 1e-6 || worst_tau > 1e-6) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "MuJoCo peer: its mass matrix differs from klimt's by %.1e, its inverse dynamics by %.1e (relative)",
                  worst_M, worst_tau);
    throw Error(buf);
  }
  return {worst_M, worst_tau};
}
#endif

}  // namespace

std::vector<SimRow> compare_simulation(const std::string& robot, const std::string& urdf) {
  std::vector<SimRow> rows;
  set_warning_handler([](const std::string&) {});
  const Model m = compile(load_robot(urdf));
  set_warning_handler({});
  if (m.nq != m.nv) throw Error("compare_simulation: the robot has a floating joint");
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.nv);

  // The middle of every joint's range (the Panda's zero pose lies outside joint 4's limits).
  Eigen::VectorXd q_mid = m.q_initial;
  for (int k = 0; k < m.nq; ++k) {
    const JointInfo& j = m.joints[m.independent[k]];
    if (std::isfinite(j.lower) && std::isfinite(j.upper)) q_mid[k] = 0.5 * (j.lower + j.upper);
  }

  // "step": one step of the same multibody, klimt's World::step against Bullet's own
  // stepSimulation with the same joint torques (the gravity torques of the start pose), from the
  // same state, 200 steps a batch (open loop: the arm drifts, both the same way). Joint damping is
  // off on both: klimt applies it as torques of its own, which bare Bullet has no part of.
  {
    sim::WorldOptions wo;
    wo.ground = false;
    wo.joint_damping = 0.0;
    for (const JointInfo& j : m.joints)
      if (j.armature != 0 || j.friction != 0)
        throw Error("compare_simulation: joint '" + j.name + "' has armature or friction, which bare Bullet lacks");
    Data d(m);
    Eigen::VectorXd tau(m.nv);
    rnea(m, d, q_mid, zero, zero, tau);
    sim::World klimt_world(m, wo), bare_world(m, wo);
    btMultiBodyDynamicsWorld* bw = sim::WorldAccess::bullet_world(bare_world);
    btMultiBody* mb = sim::WorldAccess::multibody(bare_world);
    klimt_world.set_torque(tau);
    std::vector<int> links;  // a fixed base: Bullet's link index is the body's
    for (int k = 0; k < m.nv; ++k) links.push_back(m.joints[m.independent[k]].body);
    double difference = 0, drift = 0;
    const long steps = 200;
    const auto [k_ns, b_ns] = paired_batches(
        steps,
        [&] {
          klimt_world.set_state(q_mid, zero);
          bare_world.set_state(q_mid, zero);
        },
        [&] { klimt_world.step(); },
        [&] {
          mb->clearForcesAndTorques();
          for (int k = 0; k < m.nv; ++k) mb->addJointTorque(links[k], tau[k]);
          bw->stepSimulation(wo.dt, 0, wo.dt);
        },
        [&] {
          const Eigen::VectorXd q = klimt_world.q(), v = klimt_world.v();
          for (int k = 0; k < m.nv; ++k) {
            difference = std::max({difference, std::abs(q[k] - mb->getJointPos(links[k])),
                                   std::abs(v[k] - mb->getJointVel(links[k]))});
            drift = std::max(drift, std::abs(q[k] - q_mid[k]));
          }
          if (!(difference <= 1e-12))
            throw Error("step row: klimt's world and bare Bullet end " + std::to_string(difference) + " apart");
        });
    rows.push_back({"step", robot, "bare Bullet 3.24 stepSimulation (same multibody)", k_ns, b_ns,
                    "both: 200 steps from the same state with the same torques; klimt's layer adds torques in, "
                    "state out, divergence check",
                    {{"end_state_difference", difference}, {"drift_rad", drift}, {"steps_per_batch", steps}}});
  }

  // "sim_ptp": a PTP from mid-range to 70 % of every range at 1 kHz, tracked by computed torque
  // (Kp = 3600, Kd = 120, klimt's defaults) until 0.2 s after its end. klimt: Simulation::step
  // (its controller with klimt's RNEA, Bullet, the file's damping as klimt's implicit torques,
  // recording at 100 Hz). MuJoCo: the same law with its own inverse dynamics (mj_rne) between
  // mj_step1 and mj_step2, its damping implicit in its Euler step.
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
    sim::WorldOptions wo;
    wo.ground = false;
    wo.self_collision = false;  // the MuJoCo model has no geoms: no contacts on either side
    const long steps = static_cast<long>(std::ceil((t.duration() + 0.2) / wo.dt));
    sim::SimulationOptions so;
    const double kp = so.controller.omega * so.controller.omega, kd = 2 * so.controller.zeta * so.controller.omega;
    std::unique_ptr<sim::World> w;
    std::unique_ptr<sim::Simulation> sim;
    auto reset_klimt = [&] {  // a new world: its clock starts at 0 with the trajectory's
      sim.reset();
      w = std::make_unique<sim::World>(m, wo);
      w->set_state(q_mid, zero);
      sim = std::make_unique<sim::Simulation>(*w, so);
      sim->follow(&t);
    };
    auto klimt_step = [&] { sim->step(); };
    Data ed(m);
#ifdef KLIMT_HAVE_MUJOCO
    mju_user_warning = keep_mujoco_warning;
    g_mujoco_warning.clear();
    const std::filesystem::path xml = std::filesystem::temp_directory_path() / ("klimt_compare_" + robot + ".xml");
    std::ofstream(xml) << to_mjcf(m, wo.dt);
    char error[1000] = "";
    mjModel* mm = mj_loadXML(xml.c_str(), nullptr, error, sizeof error);
    std::filesystem::remove(xml);
    if (!mm) throw Error("MuJoCo: " + std::string(error));
    mjData* md = mj_makeData(mm);
    const MujocoMap map = map_joints(m, mm);
    expand_dependent(m, ed, q_mid);
    coupling_jacobian(m, ed);  // G = d q_all / d q (constant: linear couplings)
    const Eigen::MatrixXd G = ed.dqall_dq;
    const auto [model_M, model_tau] = verify_mujoco(m, mm, md, map, G);
    // The control law's state, preallocated: the step allocates nothing.
    Eigen::VectorXd q(m.nq), v(m.nv), q_ref(m.nq), v_ref(m.nv), a_ref(m.nv), a_cmd(m.nv), a_all(m.nv_all),
        tau_all(m.nv_all), tau(m.nv), effort(m.nv);
    for (int k = 0; k < m.nv; ++k) effort[k] = m.joints[m.independent[k]].effort;
    std::vector<mjtNum> rne(mm->nv);
    double mj_error = 0;
    auto reference = [&](double time) {
      if (time < t.duration()) {
        t.sample(time, q_ref, v_ref, a_ref);
      } else {
        t.sample(t.duration(), q_ref, v_ref, a_ref);
        v_ref.setZero();
        a_ref.setZero();
      }
    };
    auto reset_mujoco = [&] {
      mj_resetData(mm, md);
      expand_dependent(m, ed, q_mid);
      for (size_t k = 0; k < m.joints.size(); ++k) md->qpos[map.qpos[k]] = ed.q_all[m.joints[k].iq_all];
      mj_forward(mm, md);
      reference(0);
    };
    auto mujoco_step = [&] {
      mj_step1(mm, md);
      for (int k = 0; k < m.nv; ++k) {
        const int ji = m.independent[k];
        q[k] = md->qpos[map.qpos[ji]];
        v[k] = md->qvel[map.dof[ji]];
      }
      a_cmd = a_ref + kp * (q_ref - q) + kd * (v_ref - v);
      a_all.noalias() = G * a_cmd;
      mujoco_inverse_dynamics(m, mm, md, map, a_all, rne, tau_all);
      tau.noalias() = G.transpose() * tau_all;
      tau = tau.cwiseMax(-effort).cwiseMin(effort);
      mju_zero(md->qfrc_applied, mm->nv);
      for (int k = 0; k < m.nv; ++k) md->qfrc_applied[map.dof[m.independent[k]]] = tau[k];
      mj_step2(mm, md);
      reference(md->time);
      for (int k = 0; k < m.nv; ++k)
        mj_error = std::max(mj_error, std::abs(md->qpos[map.qpos[m.independent[k]]] - q_ref[k]));
    };
    double end_difference = 0, e_klimt = 0, e_mujoco = 0, klimt_error = 0;
    auto check = [&] {
      if (!g_mujoco_warning.empty()) throw Error("MuJoCo peer: " + g_mujoco_warning);
      for (int i = 0; i < mjNWARNING; ++i)
        if (md->warning[i].number > 0) throw Error("MuJoCo peer: warning " + std::to_string(i) + " raised");
      const Eigen::VectorXd qk = w->q(), vk = w->v();
      for (int k = 0; k < m.nv; ++k) {
        q[k] = md->qpos[map.qpos[m.independent[k]]];
        v[k] = md->qvel[map.dof[m.independent[k]]];
      }
      end_difference = std::max(end_difference, (qk - q).cwiseAbs().maxCoeff());
      e_klimt = mechanical_energy(m, ed, qk, vk, wo.gravity);
      e_mujoco = mechanical_energy(m, ed, q, v, wo.gravity);
      const sim::Summary sum = sim->summary();
      for (double e : sum.max_tracking_error) klimt_error = std::max(klimt_error, e);
      // Both track the same PTP: a diverging or unstable side ends far from the other.
      if (!(end_difference < 1e-3) || !(klimt_error < 1e-2) || !(mj_error < 1e-2)) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "sim_ptp: the two sides end %.1e rad apart, tracking errors %.1e (klimt) and %.1e (MuJoCo)",
                      end_difference, klimt_error, mj_error);
        throw Error(buf);
      }
    };
    const auto [k_ns, j_ns] = paired_batches(
        steps,
        [&] {
          reset_klimt();
          reset_mujoco();
        },
        klimt_step, mujoco_step, check);
    rows.push_back({"sim_ptp", robot,
                    "MuJoCo " + std::string(mj_versionString()) + " mj_step1 + mj_rne computed torque + mj_step2", k_ns,
                    j_ns,
                    "both: Panda with hand, PTP at 1 kHz with computed torque (Kp 3600, Kd 120), damping from the "
                    "file, no contacts; klimt: Simulation::step (Bullet), recording at 100 Hz",
                    {{"steps_per_batch", static_cast<double>(steps)},
                     {"peer_mass_matrix_difference", model_M},
                     {"peer_inverse_dynamics_difference", model_tau},
                     {"klimt_max_tracking_error_rad", klimt_error},
                     {"peer_max_tracking_error_rad", mj_error},
                     {"end_state_difference_rad", end_difference},
                     {"klimt_end_energy_j", e_klimt},
                     {"peer_end_energy_j", e_mujoco}}});
    mj_deleteData(md);
    mj_deleteModel(mm);
    mju_user_warning = nullptr;
#else
    reset_klimt();
    const auto t0 = Clock::now();
    for (long i = 0; i < steps; ++i) klimt_step();
    const double k_ns = std::chrono::duration<double>(Clock::now() - t0).count() * 1e9 / static_cast<double>(steps);
    rows.push_back({"sim_ptp", robot, "(MuJoCo not found at build time)", k_ns, 0,
                    "klimt: Simulation::step, computed torque along a PTP, recording at 100 Hz", {}});
#endif
  }
  return rows;
}

}  // namespace klimt::bench
