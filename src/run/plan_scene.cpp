// The program of a scene planned on its assembly: motions resolved per robot and planned into
// one trajectory (or steps into a piecewise-constant reference), attach/detach events, the
// grasps the program makes and where they carry their objects, and the plan's collision check.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "klimt/error.hpp"
#include "klimt/kinematics.hpp"
#include "run/internal.hpp"

namespace klimt {

namespace run {

std::string at_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "at t = %.4f s", t);
  return buf;
}

int entry_at(const ScenePlan& plan, double t) {
  int found = -1;
  for (size_t i = 0; i < plan.entries.size(); ++i)
    if (plan.entries[i].start <= t + 1e-12) found = static_cast<int>(i);
  return found;
}

}  // namespace run

void ScenePlan::sample(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a) const {
  if (has_trajectory) {
    trajectory.sample(std::min(t, trajectory.duration()), q, v, a);
    if (t >= trajectory.duration()) {
      v.setZero();
      a.setZero();
    }
    return;
  }
  v.setZero();
  a.setZero();
  if (input.t.empty()) {
    q = q_start;
    return;
  }
  // Piecewise constant: the last sample at or before t.
  const size_t k = std::upper_bound(input.t.begin(), input.t.end(), t) - input.t.begin();
  q = input.values[k == 0 ? 0 : k - 1];
}

namespace {

const char* kind_name(const SceneStep& s) {
  switch (s.kind) {
    case SceneStep::Kind::Step: return "step";
    case SceneStep::Kind::Attach: return "attach";
    case SceneStep::Kind::Detach: return "detach";
    case SceneStep::Kind::Motion: break;
  }
  switch (s.spec.motion.kind) {
    case Motion::Kind::Ptp: return "ptp";
    case Motion::Kind::Lin: return "lin";
    case Motion::Kind::Circ: return "circ";
    case Motion::Kind::Grip: return "grip";
    case Motion::Kind::Wait: return "wait";
  }
  return "?";
}

const AssembledRobot& robot_of(const Assembly& a, const SceneStep& s) {
  const AssembledRobot* r = a.find(s.robot);
  if (!r) throw Error(s.label + ": no robot named '" + s.robot + "'");
  return *r;
}

bool cartesian(const Motion& m) {
  return m.kind == Motion::Kind::Lin || m.kind == Motion::Kind::Circ || (m.kind == Motion::Kind::Ptp && m.goal);
}

// Programs of motions: one trajectory planned on the whole assembly, each Cartesian motion with
// the TCP of its robot (one that stands on the ground; a work cell has several).
void plan_motions(const Scene& scene, const Assembly& a, ScenePlan& plan) {
  std::string tcp;
  for (const AssembledRobot& r : a.robots)
    if (r.host.empty() && tcp.empty()) tcp = r.tcp_name;
  std::vector<Motion> motions;
  std::vector<int> motion_of_entry(scene.program.size(), -1);
  for (size_t i = 0; i < scene.program.size(); ++i) {
    const SceneStep& s = scene.program[i];
    if (s.kind != SceneStep::Kind::Motion) continue;
    Motion m;
    if (s.spec.motion.kind == Motion::Kind::Wait) {
      m = s.spec.motion;
    } else {
      const AssembledRobot& r = robot_of(a, s);
      if (cartesian(s.spec.motion)) {
        if (!r.host.empty())
          throw Error(s.label + ": robot '" + r.name + "' is mounted on '" + r.host +
                      "'; Cartesian targets go to the robot that stands on the ground, whose TCP is the frame of what it carries");
        if (!r.tcp.valid()) throw Error(s.label + ": robot '" + r.name + "' has no TCP for a Cartesian target (give it 'tcp:')");
      }
      m = resolve_motion(s.spec, a.model, r.scope);
      if (cartesian(s.spec.motion)) m.frame = r.tcp_name;
    }
    m.with_previous = s.with_previous;
    m.label = s.label;
    motion_of_entry[i] = static_cast<int>(motions.size());
    motions.push_back(std::move(m));
  }
  PlanOptions po;
  po.frame = tcp;
  po.rate = 500;
  plan.trajectory = klimt::plan(a.model, motions, a.q_start, po);
  plan.has_trajectory = true;
  plan.duration = plan.trajectory.duration();
  const auto& spans = plan.trajectory.spans();
  double t = 0;  // end of the motions so far
  for (size_t i = 0; i < scene.program.size(); ++i) {
    const SceneStep& s = scene.program[i];
    ScenePlan::Entry e{s.label, kind_name(s), s.robot, t, 0};
    if (motion_of_entry[i] >= 0) {
      const auto& span = spans[motion_of_entry[i]];
      e.start = span.start;
      e.duration = span.duration;
      t = std::max(t, span.start + span.duration);
    }
    plan.entries.push_back(e);
  }
}

// Programs of steps: the reference jumps at each step and holds.
void plan_steps(const Scene& scene, const Assembly& a, ScenePlan& plan) {
  plan.has_trajectory = false;
  plan.input.kind = sim::JointInput::Kind::Position;
  Eigen::VectorXd q = a.q_start;
  plan.input.t.push_back(0);
  plan.input.values.push_back(q);
  double t = 0;
  for (size_t i = 0; i < scene.program.size(); ++i) {
    const SceneStep& s = scene.program[i];
    ScenePlan::Entry e{s.label, kind_name(s), s.robot, t, 0};
    if (s.kind == SceneStep::Kind::Step) {
      const AssembledRobot& r = robot_of(a, s);
      MotionSpec spec = s.spec;
      const Motion m = resolve_motion(spec, a.model, r.scope);
      ScenePlan::Step st;
      st.entry = static_cast<int>(i);
      st.t = t;
      st.hold = s.spec.motion.wait;
      Eigen::VectorXd q1 = q;
      for (const auto& [iq, v] : m.joints) {
        for (int ji : a.model.independent) {
          const JointInfo& j = a.model.joints[ji];
          if (j.iq == iq && (v < j.lower - 1e-9 || v > j.upper + 1e-9))
            throw Error(s.label + ": joint '" + j.name + "' would be at " + format_number(v) + ", outside its limits [" +
                        format_number(j.lower) + ", " + format_number(j.upper) + "]");
        }
        st.iq.push_back(iq);
        st.from.push_back(q[iq]);
        st.to.push_back(v);
        q1[iq] = v;
      }
      // A jump: two samples a nanosecond apart, between two simulation steps.
      if (plan.input.t.back() < t) {
        plan.input.t.push_back(t);
        plan.input.values.push_back(q);
      }
      plan.input.t.push_back(t + 1e-9);
      plan.input.values.push_back(q1);
      q = q1;
      plan.steps.push_back(st);
      e.duration = st.hold;
      t += st.hold;
    } else if (s.kind == SceneStep::Kind::Motion) {  // wait (the reader allows nothing else here)
      e.duration = s.spec.motion.wait;
      t += e.duration;
    }
    plan.entries.push_back(e);
  }
  plan.input.t.push_back(t + 2e-9);
  plan.input.values.push_back(q);
  plan.duration = t;
}

Eigen::Isometry3d tcp_pose(const ScenePlan& plan, const Assembly& a, Data& d, FrameId tcp, double t) {
  const int n = a.model.nq;
  Eigen::VectorXd q(n), v(n), acc(n);
  plan.sample(t, q, v, acc);
  fk(a.model, d, q);
  return frame_pose(d, tcp);
}

// Events of attach/detach entries, and the grasps of grip entries: the free object nearest to
// the TCP when the gripper closes is carried with the planned TCP until the gripper opens.
void events_and_grasps(const Scene& scene, const Assembly& a, ScenePlan& plan, const std::vector<Eigen::Isometry3d>& poses) {
  Data d(a.model);
  for (size_t i = 0; i < scene.program.size(); ++i) {
    const SceneStep& s = scene.program[i];
    const ScenePlan::Entry& e = plan.entries[i];
    if (s.kind == SceneStep::Kind::Attach) {
      const AssembledRobot& r = robot_of(a, s);
      if (!r.tcp.valid()) throw Error(s.label + ": robot '" + r.name + "' has no TCP to hold an object (give it 'tcp:')");
      plan.events.push_back({e.start, true, scene.object_index(s.object), r.tcp, static_cast<int>(i)});
    } else if (s.kind == SceneStep::Kind::Detach) {
      plan.events.push_back({e.start, false, scene.object_index(s.object), FrameId{}, static_cast<int>(i)});
    }
  }
  std::stable_sort(plan.events.begin(), plan.events.end(), [](const auto& x, const auto& y) { return x.t < y.t; });

  for (size_t i = 0; i < scene.program.size(); ++i) {
    const SceneStep& s = scene.program[i];
    const bool close = s.kind == SceneStep::Kind::Attach ||
                       (s.kind == SceneStep::Kind::Motion && s.spec.motion.kind == Motion::Kind::Grip && s.spec.grip == MotionSpec::Grip::Close);
    if (!close) continue;
    const AssembledRobot& r = robot_of(a, s);
    if (!r.tcp.valid()) continue;
    ScenePlan::Grasp g;
    g.robot = r.name;
    g.entry_close = static_cast<int>(i);
    g.t_close = plan.entries[i].start + plan.entries[i].duration;
    const Eigen::Isometry3d X_close = tcp_pose(plan, a, d, r.tcp, g.t_close);
    if (s.kind == SceneStep::Kind::Attach) {
      g.object = scene.object_index(s.object);
    } else {
      double best = 0.15;  // m: farther objects are not in the gripper
      for (size_t o = 0; o < scene.objects.size(); ++o) {
        if (scene.objects[o].spec.mass == 0) continue;
        const double dist = (poses[o].translation() - X_close.translation()).norm();
        if (dist < best) {
          best = dist;
          g.object = static_cast<int>(o);
        }
      }
      if (g.object < 0) continue;  // closing on nothing (a gripper demonstration)
    }
    // Released by the next opening of the same robot (or detach of the object).
    for (size_t k = i + 1; k < scene.program.size() && g.entry_open < 0; ++k) {
      const SceneStep& o = scene.program[k];
      const bool open = (o.kind == SceneStep::Kind::Detach && scene.object_index(o.object) == g.object) ||
                        (o.kind == SceneStep::Kind::Motion && o.robot == r.name && o.spec.motion.kind == Motion::Kind::Grip &&
                         s.kind != SceneStep::Kind::Attach && o.spec.grip == MotionSpec::Grip::Open);
      if (open) {
        g.entry_open = static_cast<int>(k);
        g.t_open = plan.entries[k].start;
      }
    }
    const double t_release = g.entry_open >= 0 ? g.t_open : plan.duration;
    const Eigen::Isometry3d X_open = tcp_pose(plan, a, d, r.tcp, t_release);
    g.expected = X_open * (X_close.inverse() * poses[g.object].translation());
    plan.grasps.push_back(g);
  }
}

}  // namespace

std::vector<Eigen::Isometry3d> object_start_poses(const Scene& scene, const Assembly& a) {
  std::vector<Eigen::Isometry3d> poses;
  Data d(a.model);
  fk(a.model, d, a.q_start);
  for (const SceneObject& o : scene.objects) {
    if (o.relative_to.empty()) {
      poses.push_back(o.spec.pose);
      continue;
    }
    const AssembledRobot* r = a.find(o.relative_to);
    if (!r || !r->tcp.valid()) throw Error(o.where + ": pose relative to '" + o.relative_to + "', which has no TCP");
    poses.push_back(frame_pose(d, r->tcp) * o.spec.pose);
  }
  return poses;
}

ScenePlan plan_scene(const Scene& scene, const Assembly& assembly) {
  ScenePlan plan;
  plan.q_start = assembly.q_start;
  bool steps = false;
  for (const SceneStep& s : scene.program) steps = steps || s.kind == SceneStep::Kind::Step;
  if (steps) plan_steps(scene, assembly, plan);
  else plan_motions(scene, assembly, plan);
  const std::vector<Eigen::Isometry3d> poses = object_start_poses(scene, assembly);
  events_and_grasps(scene, assembly, plan, poses);
  if (steps) plan.grasps.clear();  // a payload held for a step test is dropped, not placed
  run::check_collisions(scene, assembly, plan, poses);
  return plan;
}

}  // namespace klimt
