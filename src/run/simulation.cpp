// The simulation stage of a run: the controller's options and the world at the start.
#include <map>

#include "klimt/dynamics.hpp"
#include "klimt/error.hpp"
#include "run/stages.hpp"

namespace klimt::run {

namespace {

// Grip entries with an effort: their joint is driven on its own, as stiffly as the step allows
// (omega dt = 0.5, critically damped), and its actuator gives at most that effort, so that a
// gripper closing on an object goes on until both fingers touch it and then squeezes with that
// effort. Computed torque's M Kp e came to 0.1 N m on the Robotiq 2F-85's finger_joint (its
// links have no inertials): one pad pushed an off-centre cube, stalled against the table's
// friction, and the other never touched it. Every grip entry of a joint gives it the same effort.
void add_grip_drives(const Scene& scene, const Assembly& a, sim::ControllerOptions& c) {
  const Model& m = a.model;
  std::map<int, std::pair<double, std::string>> efforts;  // iv -> effort, where it was given
  for (const SceneStep& st : scene.program) {
    if (st.kind != SceneStep::Kind::Motion || st.spec.motion.kind != Motion::Kind::Grip || !st.spec.grip_effort) continue;
    const AssembledRobot* r = a.find(st.robot);
    if (!r) continue;  // assemble() names unknown robots
    const int iq = resolve_motion(st.spec, m, r->scope).joints.front().first;
    for (int ji : m.independent) {
      const JointInfo& j = m.joints[ji];
      if (j.iq != iq) continue;
      const double effort = *st.spec.grip_effort;
      const auto [it, fresh] = efforts.emplace(j.iv, std::make_pair(effort, st.spec.grip_effort_where));
      if (!fresh && it->second.first != effort)
        throw Error(st.spec.grip_effort_where + ": grip 'effort' " + format_number(effort) + " on joint '" + j.name +
                    "' differs from the " + format_number(it->second.first) + " given at " + it->second.second +
                    " (a joint's drive has one effort)");
    }
  }
  if (efforts.empty() || c.kind == sim::ControllerKind::Passive) return;
  const double w = 0.5 / scene.simulation.world.dt;
  Eigen::VectorXd inertia = Eigen::VectorXd::Ones(m.nv);  // computed torque's gains are per unit inertia
  if (c.kind == sim::ControllerKind::Pd) {
    Data d(m);
    Eigen::MatrixXd M(m.nv, m.nv);
    crba(m, d, a.q_start, M);
    inertia = M.diagonal();
  }
  for (const auto& [iv, e] : efforts) c.overrides.push_back({iv, inertia[iv] * w * w, inertia[iv] * 2 * w, e.first});
}

}  // namespace

sim::ControllerOptions controller_options(const Scene& scene, const Assembly& a) {
  const SceneSimulation& s = scene.simulation;
  const Model& m = a.model;
  sim::ControllerOptions c;
  c.kind = s.controller;
  c.omega = s.omega;
  c.zeta = s.zeta;
  c.q_gains = a.q_start;  // PD's defaults take the inertia where the run starts
  add_grip_drives(scene, a, c);  // first: the scene's own gains below replace theirs
  for (const SceneSimulation::Gain& g : s.gains) {
    const AssembledRobot* r = g.robot.empty() ? &a.robots.front() : a.find(g.robot);
    const int iq = resolve_coordinate(m, r->scope, g.joint, g.where);
    for (int ji : m.independent)
      if (m.joints[ji].iq == iq) c.overrides.push_back({m.joints[ji].iv, g.kp, g.kd, std::nullopt});
  }
  return c;
}

SimulationSetup build_simulation(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                 const std::vector<Eigen::Isometry3d>& object_poses) {
  const Model& m = assembly.model;
  const SceneSimulation& ss = scene.simulation;
  SimulationSetup s;
  // A floating robot stands on the ground (sim::World makes its links touch it).
  const sim::WorldOptions wo = ss.world;  // its self_collision_ignore is checked with the plan
  s.world = std::make_unique<sim::World>(m, wo);
  s.world->set_state(plan.q_start, Eigen::VectorXd::Zero(m.nv));
  // The scene's loop closures, on the start state (add_point_closure takes off the part of a gap
  // no motion can close, a planar linkage's normal).
  for (const AssembledClosure& c : assembly.closures) {
    try {
      s.world->add_point_closure(c.body_a, c.p_A, c.body_b, c.p_B);
    } catch (const Error& e) {
      throw Error(c.where + ": " + e.what());
    }
  }
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    sim::ObjectSpec spec = scene.objects[o].spec;
    spec.pose = object_poses[o];
    try {
      s.world->add_object(spec);
    } catch (const Error& e) {
      throw Error(scene.objects[o].where + ": " + e.what());
    }
  }
  sim::SimulationOptions options;
  options.record_rate = ss.record_rate;
  options.controller = controller_options(scene, assembly);
  s.simulation = std::make_unique<sim::Simulation>(*s.world, options);
  if (plan.has_trajectory) s.simulation->follow(&plan.trajectory);
  else s.simulation->follow(&plan.input);
  return s;
}

}  // namespace klimt::run
