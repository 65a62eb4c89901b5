// A scene as the subject of a response test: the assembly, its payloads and its loop.
#include <cmath>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/response.hpp"
#include "run/stages.hpp"

namespace klimt::response {
namespace {

// The inertia of a uniform solid about its centre, in its own axes (boxes, cylinders, spheres;
// a point for anything else).
Eigen::Matrix3d solid_inertia(const Geometry& g, double m) {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  switch (g.kind) {
    case Geometry::Kind::Box: {
      const Eigen::Vector3d s = g.size.cwiseProduct(g.size);
      d << s.y() + s.z(), s.x() + s.z(), s.x() + s.y();
      d *= m / 12;
      break;
    }
    case Geometry::Kind::Cylinder: {
      const double r2 = g.radius * g.radius, l2 = g.length * g.length;
      d << m * (3 * r2 + l2) / 12, m * (3 * r2 + l2) / 12, m * r2 / 2;
      break;
    }
    case Geometry::Kind::Sphere: d.setConstant(0.4 * m * g.radius * g.radius); break;
    default: break;
  }
  return d.asDiagonal();
}

}  // namespace

SceneSubject scene_subject(const Scene& scene, const LoadOptions& load) {
  Assembly a = assemble(scene, load);
  // The linearisation and the experiment are of the tree: a loop the scene closes would be open
  // in them, and a robot whose legs fall apart is not the one the scene describes.
  if (!a.closures.empty())
    throw Error(a.closures.front().where + ": klimt response does not take a scene's loop closures (its linear model is of the open tree)");
  SceneSubject s;
  Model& m = a.model;
  const std::vector<Eigen::Isometry3d> poses = object_start_poses(scene, a);
  Data d(m);
  fk(m, d, a.q_start);
  // What the program attaches before it first moves is carried through the whole test.
  for (const SceneStep& step : scene.program) {
    if (step.kind != SceneStep::Kind::Attach) {
      if (step.kind == SceneStep::Kind::Detach) continue;
      if (step.kind == SceneStep::Kind::Motion && step.spec.motion.kind == Motion::Kind::Wait) continue;
      break;
    }
    const AssembledRobot* robot = a.find(step.robot);
    const int o = scene.object_index(step.object);
    if (!robot || !robot->tcp.valid() || o < 0) continue;
    const SceneObject& obj = scene.objects[o];
    const Eigen::Isometry3d X_TO = frame_pose(d, robot->tcp).inverse() * poses[o];
    Payload p;
    p.mass = obj.spec.mass;
    p.com = X_TO.translation();
    p.inertia = X_TO.linear() * solid_inertia(obj.spec.geometry, p.mass) * X_TO.linear().transpose();
    add_payload(m, robot->tcp_name, p);
    s.payloads.push_back(obj.spec.name + " (" + format_number(p.mass) + " kg) at " + robot->tcp_name);
  }
  Options& o = s.options;
  const SceneSimulation& ss = scene.simulation;
  o.q0 = a.q_start;
  o.dt = ss.world.dt;
  o.gravity = ss.world.gravity.norm() > 0;
  o.joint_damping = ss.world.joint_damping;
  o.controller = ss.controller == sim::ControllerKind::Passive ? sim::ControllerKind::Pd : ss.controller;
  o.omega = ss.omega;
  o.zeta = ss.zeta;
  const sim::ControllerOptions c = run::controller_options(scene, a);
  for (const sim::ControllerOptions::GainOverride& g : c.overrides) {
    const std::string& name = m.joints[m.independent[g.iv]].name;
    if (g.kp) o.kp.emplace_back(name, *g.kp);
    if (g.kd) o.kd.emplace_back(name, *g.kd);
  }
  o.source = scene.source;
  s.model = std::move(m);
  return s;
}

}  // namespace klimt::response
