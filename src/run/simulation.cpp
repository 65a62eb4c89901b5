// The simulation stage of a run: the controller's options and the world at the start.
#include "klimt/error.hpp"
#include "run/stages.hpp"

namespace klimt::run {

sim::ControllerOptions controller_options(const Scene& scene, const Assembly& a) {
  const SceneSimulation& s = scene.simulation;
  const Model& m = a.model;
  sim::ControllerOptions c;
  c.kind = s.controller;
  c.omega = s.omega;
  c.zeta = s.zeta;
  c.q_gains = a.q_start;  // PD's defaults take the inertia where the run starts
  for (const SceneSimulation::Gain& g : s.gains) {
    const AssembledRobot* r = g.robot.empty() ? &a.robots.front() : a.find(g.robot);
    const int iq = resolve_coordinate(m, r->scope, g.joint, g.where);
    for (int ji : m.independent)
      if (m.joints[ji].iq == iq) c.overrides.push_back({m.joints[ji].iv, g.kp, g.kd});
  }
  return c;
}

SimulationSetup build_simulation(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                                 const std::vector<Eigen::Isometry3d>& object_poses) {
  const Model& m = assembly.model;
  const SceneSimulation& ss = scene.simulation;
  SimulationSetup s;
  // A floating robot stands on the ground (sim::World makes its links touch it).
  const sim::WorldOptions wo = ss.world;
  for (const auto& [a, b] : wo.self_collision_ignore)
    for (const std::string& link : {a, b})
      if (m.body_index(link) < 0)
        throw Error(ss.self_collision_ignore_where + ": self_collision_ignore: the scene's robots have no link '" + link +
                    "' (links of a robot renamed in the assembly are named as it names them, e.g. 'right/link3')");
  s.world = std::make_unique<sim::World>(m, wo);
  s.world->set_state(plan.q_start, Eigen::VectorXd::Zero(m.nv));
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
