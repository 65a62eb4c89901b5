// OpenHRP / Choreonoid VRML97 robot files into a chain (cad.hpp). How the reference loaders read
// them (Choreonoid's VRMLBodyLoader, OpenHRP3's ModelNodeSet) is summarised in
// ../shared/cad/FORMAT-NOTES.md; this reader follows them: link name = the Joint's DEF name, the
// joint frame from the Joint's translation and rotation only, the first value of each limit list,
// gearRatio^2 * rotorInertia as armature, Segments summed with the parallel-axis theorem.
#include <Inventor/fields/SoMFFloat.h>
#include <Inventor/fields/SoMFNode.h>
#include <Inventor/fields/SoSFFloat.h>
#include <Inventor/fields/SoSFInt32.h>
#include <Inventor/fields/SoSFRotation.h>
#include <Inventor/fields/SoSFString.h>
#include <Inventor/fields/SoSFVec3f.h>
#include <Inventor/misc/SoProtoInstance.h>
#include <Inventor/nodes/SoNode.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "cad/scene.hpp"
#include "klimt/cad.hpp"
#include "klimt/error.hpp"

namespace klimt::cad {
namespace {

namespace fs = std::filesystem;

// Coin keeps VRML's numbers as floats; the file's decimal is recovered as the shortest one that
// gives the same float (0.2f -> 0.2), so that a joint 0.2 m up is at 0.2 in double precision.
double decimal(float f) {
  if (!std::isfinite(f)) return f;
  char buf[32];
  for (int digits = 1; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(f));
    if (std::strtof(buf, nullptr) == f) return std::strtod(buf, nullptr);
  }
  return f;
}

SoField* field(SoNode* node, const char* name) {
  SoProtoInstance* p = SoProtoInstance::findProtoInstance(node);
  return p ? p->getField(name) : nullptr;
}

std::optional<Eigen::Vector3d> vec3(SoNode* node, const char* name) {
  SoField* f = field(node, name);
  if (!f || !f->isOfType(SoSFVec3f::getClassTypeId())) return std::nullopt;
  const SbVec3f v = static_cast<SoSFVec3f*>(f)->getValue();
  return Eigen::Vector3d(decimal(v[0]), decimal(v[1]), decimal(v[2]));
}

std::optional<double> number(SoNode* node, const char* name) {
  SoField* f = field(node, name);
  if (!f) return std::nullopt;
  if (f->isOfType(SoSFFloat::getClassTypeId())) return decimal(static_cast<SoSFFloat*>(f)->getValue());
  if (f->isOfType(SoSFInt32::getClassTypeId())) return static_cast<SoSFInt32*>(f)->getValue();
  return std::nullopt;
}

// Only the first value of a limit list counts; an empty list is "none" (Choreonoid's getLimitValue).
std::optional<double> first(SoNode* node, const char* name) {
  SoField* f = field(node, name);
  if (!f || !f->isOfType(SoMFFloat::getClassTypeId())) return std::nullopt;
  auto* m = static_cast<SoMFFloat*>(f);
  if (m->getNum() == 0) return std::nullopt;
  return decimal((*m)[0]);
}

std::vector<double> floats(SoNode* node, const char* name) {
  std::vector<double> out;
  SoField* f = field(node, name);
  if (!f || !f->isOfType(SoMFFloat::getClassTypeId())) return out;
  auto* m = static_cast<SoMFFloat*>(f);
  for (int i = 0; i < m->getNum(); ++i) out.push_back(decimal((*m)[i]));
  return out;
}

std::string text(SoNode* node, const char* name) {
  SoField* f = field(node, name);
  if (!f || !f->isOfType(SoSFString::getClassTypeId())) return "";
  return static_cast<SoSFString*>(f)->getValue().getString();
}

Eigen::Isometry3d joint_offset(SoNode* joint) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (auto t = vec3(joint, "translation")) X.translation() = *t;
  if (SoField* f = field(joint, "rotation"); f && f->isOfType(SoSFRotation::getClassTypeId())) {
    SbVec3f axis;
    float angle = 0;
    static_cast<SoSFRotation*>(f)->getValue(axis, angle);
    const Eigen::Vector3d a(decimal(axis[0]), decimal(axis[1]), decimal(axis[2]));
    if (a.norm() > 0) X.linear() = Eigen::AngleAxisd(decimal(angle), a.normalized()).toRotationMatrix();
  }
  return X;
}

bool is_sensor(const std::string& proto) {
  return proto.find("Sensor") != std::string::npos || proto == "Gyro";
}

struct Segment {
  double mass = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  // link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about com, link frame
};

class Reader {
 public:
  Reader(const std::string& path, const LoadOptions& options) : path_(fs::absolute(path).lexically_normal().string()) {
    (void)options;
  }

  Chain read() {
    doc_ = read_document(path_);
    std::lock_guard<std::recursive_mutex> lock(coin_mutex());
    SoNode* humanoid = nullptr;
    std::vector<SoNode*> extra;
    find(doc_->root, humanoid, extra, 0);
    if (!humanoid)
      throw Error(path_ + ": no OpenHRP Humanoid node (a robot file has one; for the parts of a plain CAD file use "
                          "`klimt import`)");
    chain_.source = path_;
    chain_.name = def_name(humanoid);
    if (chain_.name.empty()) chain_.name = fs::path(path_).stem().string();
    SoField* body = field(humanoid, "humanoidBody");
    std::vector<SoNode*> roots;
    if (body && body->isOfType(SoMFNode::getClassTypeId()))
      for (int i = 0; i < static_cast<SoMFNode*>(body)->getNum(); ++i)
        if (SoNode* n = (*static_cast<SoMFNode*>(body))[i]; n && proto_name(n) == "Joint") roots.push_back(n);
    if (roots.size() != 1)
      throw Error(located("DEF " + chain_.name) + ": Humanoid '" + chain_.name + "': humanoidBody holds " +
                  std::to_string(roots.size()) + " root Joints (expected exactly one)");
    // The root Joint's translation and rotation are the robot's initial pose: its base's.
    joint(roots[0], -1, joint_offset(roots[0]), Eigen::Matrix4d::Identity());
    for (SoNode* e : extra) extra_joint(e);
    return chain_;
  }

 private:
  std::string located(const std::string& needle) const {
    const int line = line_of(path_, needle);
    return path_ + (line > 0 ? ":" + std::to_string(line) : "");
  }

  void find(SoNode* node, SoNode*& humanoid, std::vector<SoNode*>& extra, int depth) {
    if (!node || depth > 64) return;
    const std::string proto = proto_name(node);
    if (proto == "Humanoid") {
      if (!humanoid) humanoid = node;
      return;  // its joints/segments lists repeat the tree: only humanoidBody counts
    }
    if (proto == "ExtraJoint") {
      extra.push_back(node);
      return;
    }
    for (SoNode* c : children(node)) find(c, humanoid, extra, depth + 1);
  }

  // A Joint node: link `name`, attached to link `parent` (-1: a base) by X_PJ.
  void joint(SoNode* node, int parent, const Eigen::Isometry3d& X_PJ, const Eigen::Matrix4d& X_between) {
    const std::string name = def_name(node);
    if (name.empty()) throw Error(path_ + ": a Joint without a DEF name (the link's name is its DEF name)");
    const std::string where = located("DEF " + name + " Joint");
    if (!X_between.isIdentity(1e-12))
      throw Error(where + ": Joint '" + name +
                  "' is not in a correct place: it sits under a Transform that is not the identity (OpenHRP "
                  "and Choreonoid refuse this; put the offset in the Joint's translation and rotation)");
    if (chain_.find_link(name)) throw Error(where + ": a second Joint named '" + name + "'");
    Link l;
    l.name = name;
    l.line = line_of(path_, "DEF " + name + " Joint");
    const std::string type = text(node, "jointType");
    if (type == "free") l.joint.type = JointType::Floating;
    else if (type == "fixed") l.joint.type = JointType::Fixed;
    else if (type == "rotate") l.joint.type = JointType::Revolute;
    else if (type == "slide") l.joint.type = JointType::Prismatic;
    else if (type == "crawler" || type == "pseudoContinuousTrack") {
      warn(where + ": Joint '" + name + "': jointType '" + type + "' (a track) is read as fixed");
      l.joint.type = JointType::Fixed;
    } else
      throw Error(where + ": Joint '" + name + "': unknown jointType '" + type +
                  "' (expected free, fixed, rotate or slide)");
    if (l.joint.type == JointType::Floating && parent >= 0)
      throw Error(where + ": Joint '" + name + "': jointType 'free' is only allowed at the root");
    if (is_scalar(l.joint.type)) {
      SoField* f = field(node, "jointAxis");
      if (f && f->isOfType(SoSFVec3f::getClassTypeId())) {
        l.joint.axis = *vec3(node, "jointAxis");
      } else if (f && f->isOfType(SoSFString::getClassTypeId())) {
        const std::string a = text(node, "jointAxis");
        if (a == "X") l.joint.axis = Eigen::Vector3d::UnitX();
        else if (a == "Y") l.joint.axis = Eigen::Vector3d::UnitY();
        else if (a == "Z") l.joint.axis = Eigen::Vector3d::UnitZ();
        else throw Error(where + ": Joint '" + name + "': jointAxis '" + a + "' (expected X, Y, Z or a vector)");
      }
      if (!(l.joint.axis.norm() > 0))
        throw Error(where + ": Joint '" + name + "': jointAxis is the zero vector");
      l.joint.axis.normalize();
      l.ext.limits.lower = first(node, "llimit");
      l.ext.limits.upper = first(node, "ulimit");
      const std::optional<double> uv = first(node, "uvlimit"), lv = first(node, "lvlimit");
      if (uv || lv) l.ext.limits.velocity = std::min(uv ? std::abs(*uv) : INFINITY, lv ? std::abs(*lv) : INFINITY);
      if (l.ext.limits.lower && l.ext.limits.upper && *l.ext.limits.lower > *l.ext.limits.upper)
        throw Error(where + ": Joint '" + name + "': llimit " + format_number(*l.ext.limits.lower) +
                    " is above ulimit " + format_number(*l.ext.limits.upper));
      if (l.ext.limits.lower && l.ext.limits.upper && *l.ext.limits.lower == *l.ext.limits.upper) {
        l.ext.limits.lower.reset();
        l.ext.limits.upper.reset();
      }
      if (auto v = number(node, "jointValue")) l.value = *v;
      const double gear = number(node, "gearRatio").value_or(1), rotor = number(node, "rotorInertia").value_or(0);
      double armature = gear * gear * rotor;
      if (auto eq = number(node, "equivalentInertia"); eq && *eq > 0) armature = *eq;  // obsolete, still honoured
      if (!(armature >= 0)) throw Error(where + ": Joint '" + name + "': negative rotor inertia");
      l.joint.dynamics.armature = armature;
    }
    if (auto id = number(node, "jointId"); id && *id >= 0) l.ext.extras["jointId"] = std::to_string(static_cast<int>(*id));
    const Attribute attribute = Attribute::from_origin(Origin::from_transform(X_PJ));
    const int index = static_cast<int>(chain_.links.size());
    X_W_[name] = parent < 0 ? X_PJ : X_W_.at(chain_.links[static_cast<std::size_t>(parent)].name) * X_PJ;
    chain_.links.push_back(l);
    if (parent < 0) {
      Base b;
      b.name = name;
      b.attribute = attribute;
      chain_.bases.push_back(b);
    } else {
      Successor s;
      s.name = name;
      s.attribute = attribute;
      chain_.links[static_cast<std::size_t>(parent)].successors.push_back(s);
    }
    std::vector<Segment> segments;
    for (SoNode* c : children(node)) visit(c, index, Eigen::Matrix4d::Identity(), segments);
    Link& link = chain_.links[static_cast<std::size_t>(index)];
    link.ext.inertial = sum(segments);
    // The shapes of the link (its Segments', Surfaces' and sensors'), in the Joint's frame.
    const std::string reference = path_ + "#" + name;
    if (cad::read_triangles(path_, name).triangles() > 0) {
      Geometry g;
      g.kind = Geometry::Kind::Mesh;
      g.mesh_uri = fs::path(path_).filename().string() + "#" + name;
      g.mesh_path = reference;
      link.ext.visual.push_back(g);
      if (!surface_links_.count(index)) link.ext.collision.push_back(g);
    }
    // Choreonoid's Surface: the collision shapes kept apart from the visual ones.
    if (surface_links_.count(index) && cad::read_triangles(path_, name + "@collision").triangles() > 0) {
      Geometry g;
      g.kind = Geometry::Kind::Mesh;
      g.mesh_uri = fs::path(path_).filename().string() + "#" + name + "@collision";
      g.mesh_path = reference + "@collision";
      link.ext.collision.push_back(g);
    }
  }

  // What lies under a Joint: more Joints (X_between since the Joint's frame), Segments, sensors.
  void visit(SoNode* node, int link, const Eigen::Matrix4d& X, std::vector<Segment>& segments) {
    if (!node) return;
    const std::string proto = proto_name(node);
    if (proto == "Joint") {
      joint(node, link, joint_offset(node), X);
      return;
    }
    if (proto == "Segment") {
      Segment s;
      s.mass = number(node, "mass").value_or(0);
      const Eigen::Vector3d c = vec3(node, "centerOfMass").value_or(Eigen::Vector3d::Zero());
      s.com = (X * c.homogeneous()).head<3>();
      const std::vector<double> I = floats(node, "momentsOfInertia");
      Eigen::Matrix3d Ic = Eigen::Matrix3d::Zero();
      if (I.size() == 9)
        for (int r = 0; r < 3; ++r)
          for (int k = 0; k < 3; ++k) Ic(r, k) = I[static_cast<std::size_t>(3 * r + k)];
      const Eigen::Matrix3d R = X.topLeftCorner<3, 3>();
      s.inertia = R * Ic * R.transpose();
      if (!(s.mass >= 0))
        throw Error(located("DEF " + def_name(node)) + ": Segment '" + def_name(node) + "': negative mass");
      segments.push_back(s);
      for (SoNode* c2 : children(node)) visit(c2, link, X, segments);  // Joints do not belong here, but look
      return;
    }
    if (proto == "Surface") surface_links_.insert(link);  // its visual shapes are in the graph below
    if (is_sensor(proto)) {
      const std::string name = def_name(node);
      if (!name.empty() && !chain_.find_end_effector(name) && !chain_.find_link(name)) {
        Eigen::Isometry3d X_LS;
        X_LS.matrix() = X;
        X_LS = X_LS * joint_offset(node);
        EndEffector e;
        e.name = name;
        e.kind = EndEffectorKind::VTCP;
        chain_.end_effectors.push_back(e);
        Successor s;
        s.name = name;
        s.attribute = Attribute::from_origin(Origin::from_transform(X_LS));
        chain_.links[static_cast<std::size_t>(link)].successors.push_back(s);
      }
      return;
    }
    const Eigen::Matrix4d X_child = X * local_matrix(node);
    for (SoNode* c : children(node)) visit(c, link, X_child, segments);
  }

  static std::optional<Inertial> sum(const std::vector<Segment>& segments) {
    double m = 0;
    Eigen::Vector3d mc = Eigen::Vector3d::Zero();
    for (const Segment& s : segments) {
      m += s.mass;
      mc += s.mass * s.com;
    }
    if (!(m > 0)) return std::nullopt;
    const Eigen::Vector3d c = mc / m;
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    for (const Segment& s : segments) {
      const Eigen::Vector3d d = s.com - c;
      I += s.inertia + s.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
    }
    Inertial in;
    in.mass = m;
    in.origin.xyz = c;
    in.inertia = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
    return in;
  }

  // ExtraJoint: a point of link1 (link1LocalPos) held on a point of link2 (link2LocalPos). klimt's
  // closures hold joint frames together, so the point of link2 becomes a massless fixed link of
  // its own, attached a second time to link1 at link1's point.
  void extra_joint(SoNode* node) {
    const std::string name = def_name(node).empty() ? "extra_joint" : def_name(node);
    const std::string where = located("DEF " + name);
    const std::string l1 = text(node, "link1Name"), l2 = text(node, "link2Name");
    for (const std::string& l : {l1, l2})
      if (!chain_.find_link(l)) {
        std::vector<std::string> names;
        for (const Link& k : chain_.links) names.push_back(k.name);
        throw Error(where + ": ExtraJoint '" + name + "': " + unknown_name("link", l, names));
      }
    const std::string type = text(node, "jointType");
    if (type != "xyz" && type != "xy" && type != "z")
      throw Error(where + ": ExtraJoint '" + name + "': unknown jointType '" + type + "' (expected xyz, xy or z)");
    if (type == "z")
      warn(where + ": ExtraJoint '" + name + "': jointType 'z' (one constraint axis) is held as a point (three)");
    Eigen::Vector3d p1 = vec3(node, "link1LocalPos").value_or(Eigen::Vector3d::Zero());
    const Eigen::Vector3d p2 = vec3(node, "link2LocalPos").value_or(Eigen::Vector3d::Zero());
    // "xy": the points are held together across the axis only (two rows, as OpenHRP's); along
    // it they keep the offset the file gives at zero (a planar loop keeps it in every pose). klimt
    // holds whole points, so link1's point is moved along the axis by that offset.
    if (type == "xy") {
      const Eigen::Vector3d axis = vec3(node, "jointAxis").value_or(Eigen::Vector3d::UnitZ()).normalized();
      const Eigen::Isometry3d& X1 = X_W_.at(l1);
      const Eigen::Vector3d d = X_W_.at(l2) * p2 - X1 * p1;
      const Eigen::Vector3d axis_W = X1.linear() * axis;
      p1 += X1.linear().transpose() * (axis_W * axis_W.dot(d));
    }
    std::string aux = name;
    while (chain_.find_link(aux) || chain_.find_end_effector(aux)) aux += "_";
    Link a;
    a.name = aux;
    a.ext.extras["extra_joint"] = l1 + " " + l2 + " " + type;
    chain_.links.push_back(a);
    Origin o2, o1;
    o2.xyz = p2;
    o1.xyz = p1;
    Successor s2{aux, Attribute::from_origin(o2)}, s1{aux, Attribute::from_origin(o1)};
    s1.closure = "point";
    chain_.find_link(l2)->successors.push_back(s2);
    chain_.find_link(l1)->successors.push_back(s1);
  }

  std::string path_;
  std::shared_ptr<const Document> doc_;
  Chain chain_;
  std::map<std::string, Eigen::Isometry3d> X_W_;  // link frames at zero, in the root's frame
  std::set<int> surface_links_;                  // links with a Choreonoid Surface
};

}  // namespace

bool is_scene_graph_file(const std::string& path) { return io::is_scene_graph_file(path); }

Chain read_openhrp(const std::string& path, const LoadOptions& options) { return Reader(path, options).read(); }

std::vector<Node> list_nodes(const std::string& path) {
  std::vector<Node> out;
  for (const NodeInfo& n : node_tree(path)) {
    Node o;
    o.name = n.name;
    o.type = n.type;
    o.depth = n.depth;
    o.X_file_node = n.X_file_node;
    o.triangles = n.triangles;
    o.bounds = n.bounds;
    out.push_back(o);
  }
  return out;
}

}  // namespace klimt::cad
