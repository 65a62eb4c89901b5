// Chain lookup and the chain arithmetic of definition 2 (element-of, sub chain, equality,
// junction).
#include <algorithm>
#include <cmath>
#include <set>

#include "chain/graph.hpp"
#include "klimt/error.hpp"

namespace klimt {

const char* to_string(JointType type) {
  switch (type) {
    case JointType::Revolute: return "revolute";
    case JointType::Continuous: return "continuous";
    case JointType::Prismatic: return "prismatic";
    case JointType::Fixed: return "fixed";
    case JointType::Floating: return "floating";
  }
  return "?";
}

JointType joint_type_from_string(const std::string& name, const std::string& context) {
  if (name == "revolute") return JointType::Revolute;
  if (name == "continuous") return JointType::Continuous;
  if (name == "prismatic") return JointType::Prismatic;
  if (name == "fixed") return JointType::Fixed;
  if (name == "floating") return JointType::Floating;
  throw Error(context + ": unknown joint type '" + name +
              "' (expected revolute, continuous, prismatic, fixed or floating)");
}

bool is_scalar(JointType type) {
  return type == JointType::Revolute || type == JointType::Continuous ||
         type == JointType::Prismatic;
}

const char* to_string(EndEffectorKind kind) { return kind == EndEffectorKind::RTCP ? "RTCP" : "VTCP"; }

const Link* Chain::find_link(const std::string& n) const {
  for (const Link& l : links)
    if (l.name == n) return &l;
  return nullptr;
}

Link* Chain::find_link(const std::string& n) {
  for (Link& l : links)
    if (l.name == n) return &l;
  return nullptr;
}

const EndEffector* Chain::find_end_effector(const std::string& n) const {
  for (const EndEffector& e : end_effectors)
    if (e.name == n) return &e;
  return nullptr;
}

const Link* Chain::find_joint(const std::string& n) const {
  // Movable joints first: URDFs name fixed joints after unrelated links (minitaur).
  for (const Link& l : links)
    if (l.joint.type != JointType::Fixed && l.joint_name() == n) return &l;
  for (const Link& l : links)
    if (l.joint_name() == n) return &l;
  return find_link(n);
}

// ---- comparison helpers -------------------------------------------------------------------

namespace {

constexpr double kTol = 1e-12;

bool near(double a, double b) { return std::abs(a - b) <= kTol * std::max(1.0, std::abs(a)); }

bool near(const std::optional<double>& a, const std::optional<double>& b) {
  if (a.has_value() != b.has_value()) return false;
  return !a || near(*a, *b);
}

bool near(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() <= kTol * 10;
}

bool near(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  for (int i = 0; i < 3; ++i)
    if (!near(a[i], b[i])) return false;
  return true;
}

bool equal_geometry(const Geometry& a, const Geometry& b) {
  if (a.kind != b.kind || a.name != b.name || a.material != b.material) return false;
  if (!near(a.size, b.size) || !near(a.radius, b.radius) || !near(a.length, b.length)) return false;
  if (a.kind == Geometry::Kind::Mesh) {
    // Compare the files meant, not how the reference was spelled.
    const std::string& fa = a.mesh_path.empty() ? a.mesh_uri : a.mesh_path;
    const std::string& fb = b.mesh_path.empty() ? b.mesh_uri : b.mesh_path;
    if (fa != fb || !near(a.scale, b.scale) || a.collider != b.collider) return false;
  }
  if (a.color.has_value() != b.color.has_value()) return false;
  if (a.color && (*a.color - *b.color).cwiseAbs().maxCoeff() > kTol) return false;
  return near(a.origin.transform(), b.origin.transform());
}

bool equal_geometry_list(const std::vector<Geometry>& a, const std::vector<Geometry>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (!equal_geometry(a[i], b[i])) return false;
  return true;
}

bool equal_dependency(const Dependency& a, const Dependency& b) {
  if (a.on != b.on || a.fn != b.fn) return false;
  if (a.empty() || !a.is_linear_form()) return true;
  return near(a.multiplier, b.multiplier) && near(a.offset, b.offset);
}

// Everything of a link but its successors: name, j_value, D, E and the joint.
bool equal_link_content(const Link& a, const Link& b) {
  if (a.name != b.name || a.joint.type != b.joint.type || a.joint_name() != b.joint_name())
    return false;
  if (!near(a.joint.axis, b.joint.axis) || !near(a.value, b.value)) return false;
  if (a.joint.elastic.has_value() != b.joint.elastic.has_value()) return false;
  if (a.joint.elastic && (!near(a.joint.elastic->stiffness, b.joint.elastic->stiffness) ||
                          !near(a.joint.elastic->damping, b.joint.elastic->damping) ||
                          !near(a.joint.elastic->motor_inertia, b.joint.elastic->motor_inertia)))
    return false;
  if (!equal_dependency(a.depends, b.depends)) return false;
  const Limits &la = a.ext.limits, &lb = b.ext.limits;
  if (!near(la.lower, lb.lower) || !near(la.upper, lb.upper) || !near(la.velocity, lb.velocity) ||
      !near(la.acceleration, lb.acceleration) || !near(la.jerk, lb.jerk) ||
      !near(la.effort, lb.effort))
    return false;
  if (a.ext.inertial.has_value() != b.ext.inertial.has_value()) return false;
  if (a.ext.inertial) {
    const Inertial &ia = *a.ext.inertial, &ib = *b.ext.inertial;
    if (!near(ia.mass, ib.mass) || !near(ia.origin.transform(), ib.origin.transform())) return false;
    for (int i = 0; i < 6; ++i)
      if (!near(ia.inertia[i], ib.inertia[i])) return false;
  }
  return equal_geometry_list(a.ext.visual, b.ext.visual) &&
         equal_geometry_list(a.ext.collision, b.ext.collision) && a.ext.extras == b.ext.extras;
}

const Successor* find_successor(const Link& l, const std::string& name) {
  for (const Successor& s : l.successors)
    if (s.name == name) return &s;
  return nullptr;
}

bool in_chain(const Chain& c, const std::string& name) {
  return c.find_link(name) || c.find_end_effector(name);
}

}  // namespace

bool has_base(const Chain& chain, const Base& base) {
  for (const Base& b : chain.bases)
    if (b.name == base.name && near(b.attribute.transform(), base.attribute.transform()))
      return true;
  return false;
}

bool has_link(const Chain& chain, const Link& link) {
  const Link* l = chain.find_link(link.name);
  return l && equal_link_content(*l, link);
}

bool is_sub_chain(const Chain& sub, const Chain& chain) {
  if (!detail::is_chain(sub)) return false;
  for (const Base& b : sub.bases)
    if (!has_base(chain, b)) return false;
  for (const EndEffector& e : sub.end_effectors) {
    const EndEffector* c = chain.find_end_effector(e.name);
    if (!c || c->kind != e.kind) return false;
  }
  for (const Link& ls : sub.links) {
    const Link* lc = chain.find_link(ls.name);
    if (!lc || !equal_link_content(ls, *lc)) return false;
    // The attachments inside `sub` must be the same in both.
    for (const Successor& s : ls.successors) {
      const Successor* t = find_successor(*lc, s.name);
      if (!t || !near(s.attribute.transform(), t->attribute.transform())) return false;
    }
    for (const Successor& t : lc->successors)
      if (in_chain(sub, t.name) && !find_successor(ls, t.name)) return false;
  }
  return true;
}

bool equal(const Chain& a, const Chain& b) { return is_sub_chain(a, b) && is_sub_chain(b, a); }

void set_mesh_collider(Chain& chain, MeshCollider collider) {
  for (Link& l : chain.links)
    for (auto* list : {&l.ext.visual, &l.ext.collision})
      for (Geometry& g : *list) g.collider = collider;
}

bool is_true_sub_chain(const Chain& sub, const Chain& chain) {
  return is_sub_chain(sub, chain) && !is_sub_chain(chain, sub);
}

Chain junction(const Chain& a, const Chain& b) {
  Chain k = a;
  k.name = a.name == b.name ? a.name : a.name + "+" + b.name;
  for (const Base& base : b.bases) {
    bool found = false;
    for (const Base& have : k.bases) {
      if (have.name != base.name) continue;
      if (!near(have.attribute.transform(), base.attribute.transform()))
        throw Error("junction: base '" + base.name + "' has different attributes in '" + a.name +
                    "' and '" + b.name + "'");
      found = true;
    }
    if (!found) k.bases.push_back(base);
  }
  for (const EndEffector& e : b.end_effectors) {
    const EndEffector* have = k.find_end_effector(e.name);
    if (have && have->kind != e.kind)
      throw Error("junction: end effector '" + e.name + "' is an RTCP in one chain, a VTCP in the other");
    if (!have) k.end_effectors.push_back(e);
  }
  for (const Link& l : b.links) {
    Link* have = k.find_link(l.name);
    if (!have) {
      k.links.push_back(l);
      continue;
    }
    if (!equal_link_content(*have, l))
      throw Error("junction: link '" + l.name + "' differs between '" + a.name + "' and '" +
                  b.name + "'");
    for (const Successor& s : l.successors) {
      const Successor* t = find_successor(*have, s.name);
      if (!t) {
        have->successors.push_back(s);
      } else if (!near(s.attribute.transform(), t->attribute.transform())) {
        throw Error("junction: link '" + l.name + "': successor '" + s.name +
                    "' has different attributes in the two chains");
      }
    }
  }
  for (const Link& l : k.links)
    if (k.find_end_effector(l.name))
      throw Error("junction: '" + l.name + "' is a link in one chain and an end effector in the other");
  return k;
}

}  // namespace klimt
