// Assembly: every robot of a scene loaded, the mounted ones mounted on their hosts (section 3.3
// of the paper: only on an RTCP), the whole compiled into one Model, and each robot's joints,
// TCP and start configuration found in it.
#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <map>
#include <set>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/scene.hpp"

namespace klimt {

const AssembledRobot* Assembly::find(const std::string& name) const {
  for (const AssembledRobot& r : robots)
    if (r.name == name) return &r;
  return nullptr;
}

namespace {

// One robot as loaded, with its own compiled model and the names its elements have in the
// assembly (they change when a mount prefixes clashing names).
struct Loaded {
  const SceneRobot* scene = nullptr;
  Chain chain;
  Model own;
  std::map<std::string, std::string> to_assembly;  ///< own name -> name in the assembly
  bool mounted = false;
  /// A floating robot: its root link (own name) and the world pose it starts at.
  std::string floating_link;
  Eigen::Isometry3d floating_pose = Eigen::Isometry3d::Identity();
  std::string name(const std::string& own_name) const {
    auto it = to_assembly.find(own_name);
    return it == to_assembly.end() ? own_name : it->second;
  }
};

std::string names_of(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s.empty() ? "none" : s;
}

// The attribute `X` placed before every base of `chain`.
void prefix_bases(Chain& chain, const Eigen::Isometry3d& X) {
  if (X.isApprox(Eigen::Isometry3d::Identity(), 1e-15)) return;
  const Attribute pre = Attribute::from_origin(Origin::from_transform(X));
  for (Base& b : chain.bases) b.attribute = Attribute::compose(pre, b.attribute);
}

Loaded load(const SceneRobot& r, const LoadOptions& options) {
  Loaded l;
  l.scene = &r;
  try {
    l.chain = load_robot(r.path, options);
  } catch (const Error& e) {
    throw Error(r.where + ": model '" + r.model + "': " + e.what());
  }
  l.chain.name = r.name;  // a mount prefixes clashing names with the scene's robot name
  if (r.collider) set_mesh_collider(l.chain, *r.collider);
  if (r.floating) {
    try {
      l.floating_pose = r.base * free_root(l.chain);
    } catch (const Error& e) {
      throw Error(r.where + ": floating: " + e.what());
    }
    l.floating_link = l.chain.bases.front().name;
  }
  if (!r.tcp_link.empty()) {
    Link* link = l.chain.find_link(r.tcp_link);
    if (!link) {
      std::vector<std::string> names;
      for (const Link& k : l.chain.links) names.push_back(k.name);
      throw Error(r.where + ": tcp: the robot has " + unknown_name("link", r.tcp_link, names));
    }
    if (l.chain.find_link(r.tcp) || l.chain.find_end_effector(r.tcp))
      throw Error(r.where + ": tcp: the robot already has a frame named '" + r.tcp + "' (name the new TCP differently, or give only its name)");
    link->successors.push_back({r.tcp, Attribute::from_origin(Origin::from_transform(r.tcp_offset)), "point", 0});
    l.chain.end_effectors.push_back({r.tcp, EndEffectorKind::VTCP, 0});
  }
  try {
    l.own = compile(l.chain);
  } catch (const Error& e) {
    throw Error(r.where + ": " + e.what());
  }
  return l;
}

// True when no movable joint lies between the frame (or body) and the robot's bases.
bool rigid_to_base(const Model& m, FrameId f) {
  int b = f.frame >= 0 ? m.frames[f.frame].body : f.body;
  for (; b >= 0; b = m.bodies[b].parent)
    if (m.bodies[b].joint >= 0) return false;
  return true;
}

// The end effector `host` offers for a mount `at` (own name of the host), made an RTCP where the
// host is a URDF robot (no end effectors of its own) and `at` names one of its links.
std::string mount_frame(Chain& assembly, const Loaded& host, const SceneRobot& guest) {
  const std::string what = guest.where + ": mount on '" + host.scene->name + "'";
  std::vector<std::string> rtcps, all;
  for (const EndEffector& e : host.chain.end_effectors) {
    all.push_back(e.name + " (" + to_string(e.kind) + ")");
    if (e.kind == EndEffectorKind::RTCP && assembly.find_end_effector(host.name(e.name))) rtcps.push_back(e.name);
  }
  if (guest.mount_at == "RTCP") {
    if (rtcps.empty())
      throw Error(what + ": '" + host.scene->name + "' has no free RTCP (its end effectors: " + names_of(all) +
                  "); name a frame with 'at:'");
    return host.name(rtcps.front());
  }
  if (const EndEffector* e = host.chain.find_end_effector(guest.mount_at)) {
    if (e->kind == EndEffectorKind::VTCP)
      throw Error(what + " at '" + guest.mount_at + "': it is a VTCP; the paper mounts chains only on an RTCP (free RTCPs of '" +
                  host.scene->name + "': " + names_of(rtcps) + ")");
    if (!assembly.find_end_effector(host.name(e->name)))
      throw Error(what + " at '" + guest.mount_at + "': that RTCP already carries another robot");
    return host.name(e->name);
  }
  if (host.chain.find_link(guest.mount_at)) {
    if (!host.chain.end_effectors.empty())
      throw Error(what + " at '" + guest.mount_at + "': it is a link, and '" + host.scene->name +
                  "' declares its end effectors (" + names_of(all) + "); mount on one of its RTCPs");
    // A URDF robot has no end effectors: its link (tool0, flange) stands for an RTCP there.
    const std::string link = host.name(guest.mount_at);
    const std::string rtcp = link + ".rtcp";
    assembly.find_link(link)->successors.push_back({rtcp, Attribute{}, "point", 0});
    assembly.end_effectors.push_back({rtcp, EndEffectorKind::RTCP, 0});
    return rtcp;
  }
  throw Error(what + " at '" + guest.mount_at + "': '" + host.scene->name + "' has no frame of that name (end effectors: " +
              names_of(all) + ")");
}

// Passes every warning on once: compiling the assembly repeats what compiling each robot said
// (with the host's file name in front), and that is said once.
class WarningOnce {
 public:
  WarningOnce() {
    previous_ = set_warning_handler([this](const std::string& w) {
      if (!seen_.insert(without_location(w)).second) return;
      if (previous_) previous_(w);
      else std::cerr << "warning: " << w << '\n';
    });
  }
  ~WarningOnce() { set_warning_handler(previous_); }
  WarningOnce(const WarningOnce&) = delete;
  WarningOnce& operator=(const WarningOnce&) = delete;

 private:
  // "FILE:LINE: rest" -> "rest" (a location has no blank before its ": ").
  static std::string without_location(const std::string& w) {
    const size_t colon = w.find(": ");
    return colon != std::string::npos && w.find(' ') > colon ? w.substr(colon + 2) : w;
  }
  WarningHandler previous_;
  std::set<std::string> seen_;
};

// The root robot placed by its base, then every robot whose host is in, until all are; the
// result compiled.
void mount_all(const Scene& scene, std::vector<Loaded>& loaded, Assembly& a) {
  auto index_of = [&](const std::string& name) {
    for (size_t i = 0; i < loaded.size(); ++i)
      if (loaded[i].scene->name == name) return static_cast<int>(i);
    return -1;
  };
  int root = -1;
  for (size_t i = 0; i < loaded.size(); ++i)
    if (loaded[i].scene->mount_on.empty() && root < 0) root = static_cast<int>(i);
  if (root < 0) throw Error(scene.source + ": no robot stands on the ground (every robot is mounted)");
  a.chain = loaded[root].chain;
  // A floating robot's base pose is in its coordinates (start_configuration), not its base.
  if (!loaded[root].scene->floating) prefix_bases(a.chain, loaded[root].scene->base);
  a.chain.name = scene.name;
  loaded[root].mounted = true;
  // Every other robot on the ground (a work cell) is mounted on an RTCP of the world: a base at
  // the origin that carries it. mount() then places its bases, renames what clashes (two arms of
  // one model) and records it, as for a robot mounted on another.
  for (Loaded& g : loaded) {
    if (g.mounted || !g.scene->mount_on.empty()) continue;
    const std::string ground = g.scene->name + "@world";
    a.chain.bases.push_back({ground, Attribute{}, 0});
    a.chain.end_effectors.push_back({ground, EndEffectorKind::RTCP, 0});
    Chain guest = g.chain;
    if (!g.scene->floating) prefix_bases(guest, g.scene->base);
    try {
      a.chain = mount(a.chain, ground, guest);
    } catch (const Error& e) {
      throw Error(g.scene->where + ": placing it beside '" + loaded[root].scene->name + "': " + e.what());
    }
    for (const auto& [fresh, original] : a.chain.mounts.back().renamed) g.to_assembly[original] = fresh;
    g.mounted = true;
  }
  for (bool progress = true; progress;) {
    progress = false;
    for (Loaded& g : loaded) {
      if (g.mounted) continue;
      const int h = index_of(g.scene->mount_on);
      if (h < 0 || !loaded[h].mounted) continue;
      const std::string rtcp = mount_frame(a.chain, loaded[h], *g.scene);
      Chain guest = g.chain;
      prefix_bases(guest, g.scene->base);
      try {
        a.chain = mount(a.chain, rtcp, guest);
      } catch (const Error& e) {
        throw Error(g.scene->where + ": mount on '" + g.scene->mount_on + "' at '" + g.scene->mount_at + "': " + e.what());
      }
      for (const auto& [fresh, original] : a.chain.mounts.back().renamed) g.to_assembly[original] = fresh;
      g.mounted = true;
      progress = true;
    }
  }
  for (const Loaded& l : loaded)
    if (!l.mounted) throw Error(l.scene->where + ": could not be mounted (its host is not part of the assembly)");
  try {
    a.model = compile(a.chain);
  } catch (const Error& e) {
    throw Error(scene.source + ": the assembly of the scene's robots: " + e.what());
  }
}

// Each robot's joints in the assembly, in its own order and by its own names.
AssembledRobot robot_in_assembly(const Loaded& l, const Model& m) {
  AssembledRobot r;
  r.name = l.scene->name;
  r.where = l.scene->where;
  r.host = l.scene->mount_on;
  r.scope.owner = "robot '" + r.name + "'";
  for (int ji : l.own.independent) {
    const JointInfo& j = l.own.joints[ji];
    if (j.nq != 1) continue;
    const int aj = m.joint_index(l.name(j.name));
    if (aj < 0 || m.joints[aj].iq < 0)
      throw Error(r.where + ": joint '" + j.name + "' is not an independent joint of the assembly");
    r.scope.joints.push_back(aj);
    r.scope.names.push_back(j.name);
  }
  for (const JointInfo& j : l.own.joints) {
    const int aj = m.joint_index(l.name(j.name));
    if (aj < 0) continue;
    if (j.type == JointType::Floating) r.floating = aj;  // its pose is the base's, not a joint's plot
    else r.joints.push_back(aj);
  }
  return r;
}

// The TCP of robot i in the assembly: given, or the frame of what the robot carries, or its own
// RTCP.
std::string tcp_of(const std::vector<Loaded>& loaded, size_t i) {
  const Loaded& l = loaded[i];
  if (!l.scene->tcp.empty()) return l.name(l.scene->tcp);
  for (size_t g = 0; g < loaded.size(); ++g) {
    if (loaded[g].scene->mount_on != l.scene->name) continue;
    // A gripper's frame that moves with its mount (grasp_center on the palm), else the mount.
    const Loaded& guest = loaded[g];
    if (!guest.scene->tcp.empty()) return guest.name(guest.scene->tcp);
    for (size_t f = 0; f < guest.own.frames.size(); ++f)
      if (rigid_to_base(guest.own, FrameId{-1, static_cast<int>(f)})) return guest.name(guest.own.frames[f].name);
    if (!guest.chain.bases.empty()) return guest.name(guest.chain.bases.front().name);
  }
  for (const FrameInfo& f : l.own.frames)
    if (f.kind == EndEffectorKind::RTCP) return l.name(f.name);
  if (!l.own.frames.empty()) return l.name(l.own.frames.front().name);
  return l.own.bodies.empty() ? "" : l.name(l.own.bodies.back().name);
}

// The start configuration: the robot files' values, replaced by each robot's `initial:`.
Eigen::VectorXd start_configuration(const std::vector<Loaded>& loaded, const Assembly& a) {
  const Model& m = a.model;
  Eigen::VectorXd q = m.q_initial;
  for (const Loaded& l : loaded) {
    if (l.floating_link.empty()) continue;
    const JointInfo& j = m.joints[m.bodies[m.body_index(l.name(l.floating_link))].joint];
    const Eigen::Quaterniond r(l.floating_pose.linear());
    q.segment<3>(j.iq) = l.floating_pose.translation();
    q.segment<4>(j.iq + 3) << r.w(), r.x(), r.y(), r.z();
  }
  for (size_t i = 0; i < loaded.size(); ++i) {
    const SceneRobot& sr = *loaded[i].scene;
    if (sr.initial.empty()) continue;
    for (const auto& [iq, v] : resolve_joint_values(sr.initial, sr.initial_in_order, sr.where + ": initial", m, a.robots[i].scope)) {
      for (int ji : m.independent) {
        const JointInfo& j = m.joints[ji];
        if (j.iq == iq && (v < j.lower - 1e-9 || v > j.upper + 1e-9))
          throw Error(sr.where + ": initial: joint '" + j.name + "' at " + format_number(v) + " is outside its limits [" +
                      format_number(j.lower) + ", " + format_number(j.upper) + "]");
      }
      q[iq] = v;
    }
  }
  return q;
}

// Each robot's `closures:` on the bodies of the assembly: links by their own names (a mount may
// rename them), pivots in the link frames, which are the body frames (every link is a body).
// The start configuration must close every loop (a constraint that starts centimetres open
// yanks the links together in the first steps): the pivots may miss each other by 1 mm at most.
std::vector<AssembledClosure> closures_in_assembly(const std::vector<Loaded>& loaded, const Assembly& a) {
  const Model& m = a.model;
  std::vector<AssembledClosure> out;
  bool any = false;
  for (const Loaded& l : loaded) any = any || !l.scene->closures.empty();
  if (!any) return out;
  Data d(m);
  fk(m, d, a.q_start);
  for (const Loaded& l : loaded) {
    if (l.scene->closures.empty()) continue;
    std::vector<std::string> names;
    for (const Link& k : l.chain.links) names.push_back(k.name);
    auto body = [&](const SceneClosure& c, const std::string& link, const char* key) {
      const int b = l.chain.find_link(link) ? m.body_index(l.name(link)) : -1;
      if (b < 0) throw Error(c.where + ": " + key + ": the robot has " + unknown_name("link", link, names));
      return b;
    };
    for (const SceneClosure& c : l.scene->closures) {
      AssembledClosure ac{body(c, c.a, "a"), body(c, c.b, "b"), c.a_pivot, c.b_pivot, c.where};
      const double gap = (d.X_WB[ac.body_a] * ac.p_A - d.X_WB[ac.body_b] * ac.p_B).norm();
      if (!(gap <= 1e-3))
        throw Error(c.where + ": the pivots on '" + c.a + "' and '" + c.b + "' lie " + format_number(std::round(gap * 1e4) / 10) +
                    " mm apart in the start configuration (at most 1 mm: start the robot where its loops are closed, with 'initial:')");
      out.push_back(ac);
    }
  }
  return out;
}

}  // namespace

Assembly assemble(const Scene& scene, const LoadOptions& options) {
  const WarningOnce once;
  std::vector<Loaded> loaded;
  for (const SceneRobot& r : scene.robots) loaded.push_back(load(r, options));
  Assembly a;
  mount_all(scene, loaded, a);
  for (const Loaded& l : loaded) a.robots.push_back(robot_in_assembly(l, a.model));
  for (size_t i = 0; i < loaded.size(); ++i) {
    AssembledRobot& r = a.robots[i];
    r.tcp_name = tcp_of(loaded, i);
    r.tcp = find_frame(a.model, r.tcp_name);
    if (!loaded[i].scene->tcp.empty() && !r.tcp.valid())
      throw Error(r.where + ": tcp '" + loaded[i].scene->tcp + "': no such frame in the assembly (an RTCP that carries a robot is gone)");
  }
  a.q_start = start_configuration(loaded, a);
  a.closures = closures_in_assembly(loaded, a);
  for (const JointInfo& j : a.model.joints) a.joint_labels.push_back(j.name);
  if (loaded.size() > 1)
    for (const Loaded& l : loaded)
      for (const JointInfo& j : l.own.joints) {
        const int aj = a.model.joint_index(l.name(j.name));
        if (aj >= 0) a.joint_labels[aj] = l.scene->name + "." + j.name;
      }
  return a;
}

}  // namespace klimt
