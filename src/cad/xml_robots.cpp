// OpenRAVE and GraspIt robot XML into chains (cad.hpp). How their reference loaders read them
// (OpenRAVE's xmlreaders-core.cpp, GraspIt's joint.cpp / kinematicChain.cpp) is summarised in
// ../shared/cad/FORMAT-NOTES.md, section 3.
#include <tinyxml.h>

#include <Eigen/Dense>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>

#include "klimt/cad.hpp"
#include "klimt/error.hpp"

namespace klimt::cad {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is(const TiXmlElement* e, const char* tag) { return lower(e->Value()) == tag; }

std::string text_of(const TiXmlElement* e) { return e && e->GetText() ? e->GetText() : ""; }

std::string where(const std::string& file, const TiXmlElement* e) {
  return file + (e && e->Row() > 0 ? ":" + std::to_string(e->Row()) : "");
}

std::vector<double> numbers(const std::string& file, const TiXmlElement* e, std::size_t count) {
  std::istringstream in(text_of(e));
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  if (count && v.size() < count)
    throw Error(where(file, e) + ": <" + e->Value() + "> holds " + std::to_string(v.size()) + " numbers (expected " +
                std::to_string(count) + ")");
  return v;
}

std::unique_ptr<TiXmlDocument> parse(const std::string& path) {
  auto doc = std::make_unique<TiXmlDocument>();
  if (!doc->LoadFile(path.c_str()))
    throw Error(path + (doc->ErrorRow() > 0 ? ":" + std::to_string(doc->ErrorRow()) : "") + ": " + doc->ErrorDesc());
  // TinyXML accepts a file whose declaration swallows the rest (found by the cad fuzz target):
  // every reader below needs a root element.
  if (!doc->RootElement()) throw Error(path + ": no XML element in the file");
  return doc;
}

// A file named in an XML file: beside it, then in the folders above it (OpenRAVE's data root:
// the WAM's models/ lies beside robots/), then in `extra` folders below it (GraspIt's iv/).
std::string find_file(const std::string& name, const std::string& from, const TiXmlElement* e,
                      const std::vector<std::string>& below = {}) {
  std::vector<fs::path> tried;
  for (fs::path d = fs::absolute(from).parent_path();; d = d.parent_path()) {
    tried.push_back(d / name);
    for (const std::string& b : below) tried.push_back(d / b / name);
    if (d == d.root_path() || tried.size() > 8) break;
  }
  for (const fs::path& p : tried) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.lexically_normal().string();
  }
  std::string list;
  for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.lexically_normal().string();
  throw Error(where(from, e) + ": file '" + name + "' not found; searched: " + list);
}

Eigen::Isometry3d from_rt(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = t;
  return X;
}

// ---- OpenRAVE ------------------------------------------------------------------------------

// OpenRAVE's pose elements: translations add up; rotationaxis (axis, degrees), rotationmat (row
// major) and quat (w x y z) pre-multiply the rotation and leave the translation alone.
bool pose_element(const std::string& file, const TiXmlElement* c, Eigen::Matrix3d& R, Eigen::Vector3d& t) {
  if (is(c, "translation")) {
    const auto v = numbers(file, c, 3);
    t += Eigen::Vector3d(v[0], v[1], v[2]);
  } else if (is(c, "rotationaxis")) {
    const auto v = numbers(file, c, 4);
    const Eigen::Vector3d a(v[0], v[1], v[2]);
    if (a.norm() == 0) throw Error(where(file, c) + ": rotationaxis with a zero axis");
    R = Eigen::AngleAxisd(v[3] * M_PI / 180, a.normalized()).toRotationMatrix() * R;
  } else if (is(c, "rotationmat")) {
    const auto v = numbers(file, c, 9);
    Eigen::Matrix3d M;
    M << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    R = M * R;
  } else if (is(c, "quat")) {
    const auto v = numbers(file, c, 4);
    R = Eigen::Quaterniond(v[0], v[1], v[2], v[3]).normalized().toRotationMatrix() * R;
  } else {
    return false;
  }
  return true;
}

struct RaveGeom {
  Geometry g;
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();
  bool visual = true, collision = true;
};

struct RaveBody {
  std::string name, offsetfrom;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  std::vector<RaveGeom> geoms;
  std::optional<Inertial> inertial;  // in the body frame
  int line = 0;
};

struct RaveJoint {
  std::string name, type, offsetfrom, parent, child, mimic;
  bool enabled = true;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ(), anchor = Eigen::Vector3d::Zero();
  Limits limits;
  std::string file;
  int line = 0;
};

class RaveReader {
 public:
  Chain read(const std::string& path) {
    const std::string abs = fs::absolute(path).lexically_normal().string();
    auto doc = parse(abs);
    const TiXmlElement* root = doc->RootElement();
    if (!root) throw Error(abs + ": empty XML file");
    chain_.source = abs;
    const char* name = root->Attribute("name");
    chain_.name = name ? name : fs::path(abs).stem().string();
    element(root, abs, 0);
    return build();
  }

 private:
  // <Robot> or <KinBody>: its file= include first, then its own children.
  void element(const TiXmlElement* e, const std::string& file, int depth) {
    if (depth > 16) throw Error(where(file, e) + ": KinBody includes nested more than 16 deep (a cycle?)");
    if (const char* inc = e->Attribute("file")) {
      const std::string f = find_file(inc, file, e);
      auto doc = parse(f);
      if (const TiXmlElement* r = doc->RootElement()) element(r, f, depth + 1);
    }
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (is(c, "kinbody") || is(c, "robot")) element(c, file, depth + 1);
      else if (is(c, "body")) body(c, file);
      else if (is(c, "joint")) joint(c, file);
      else if (is(c, "manipulator")) manipulator(c, file);
    }
  }

  void body(const TiXmlElement* e, const std::string& file) {
    const char* n = e->Attribute("name");
    if (!n) throw Error(where(file, e) + ": <Body> without a name");
    auto it = index_.find(n);
    const bool reopened = it != index_.end();
    if (!reopened) {
      index_[n] = bodies_.size();
      bodies_.push_back({});
      bodies_.back().name = n;
      bodies_.back().line = e->Row();
    }
    RaveBody& b = bodies_[index_[n]];
    bool posed = false;
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (is(c, "offsetfrom")) {
        b.offsetfrom = text_of(c);
        posed = true;
      } else if (pose_element(file, c, R, t)) {
        posed = true;
      } else if (is(c, "geom")) {
        geom(c, file, b);
      } else if (is(c, "mass")) {
        mass(c, file, b);
      }
    }
    // A re-opened body (barrettwam.robot.xml's handbase) takes the new placement; the bodies
    // placed from it follow, as poses are resolved at the end.
    if (posed || !reopened) {
      b.R = R;
      b.t = t;
    }
  }

  void geom(const TiXmlElement* e, const std::string& file, RaveBody& b) {
    const std::string type = lower(e->Attribute("type") ? e->Attribute("type") : "");
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    std::string data, render;
    const TiXmlElement *data_e = nullptr, *render_e = nullptr;
    std::optional<Eigen::Vector3d> extents;
    std::optional<double> radius, height;
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (pose_element(file, c, R, t)) continue;
      if (is(c, "data")) data = text_of(c), data_e = c;
      else if (is(c, "render")) render = text_of(c), render_e = c;
      else if (is(c, "extents")) {
        const auto v = numbers(file, c, 3);
        extents = Eigen::Vector3d(v[0], v[1], v[2]);
      } else if (is(c, "radius")) radius = numbers(file, c, 1)[0];
      else if (is(c, "height")) height = numbers(file, c, 1)[0];
    }
    const Eigen::Isometry3d X = from_rt(R, t);
    auto mesh = [&](const std::string& spec, const TiXmlElement* at, bool visual) {
      // "FILE [SCALE]": the scale factor follows the file name (Barrett's fingers: 0.001).
      std::istringstream in(spec);
      std::string name;
      in >> name;
      double s = 1;
      if (!(in >> s)) s = 1;
      RaveGeom rg;
      rg.X_BG = X;
      rg.g.kind = Geometry::Kind::Mesh;
      rg.g.mesh_path = find_file(name, file, at);
      rg.g.mesh_uri = rg.g.mesh_path;
      rg.g.scale = Eigen::Vector3d::Constant(s);
      rg.visual = visual;
      rg.collision = !visual;
      b.geoms.push_back(rg);
    };
    if (type == "trimesh") {
      if (!render.empty()) mesh(render, render_e, true);
      if (!data.empty()) mesh(data, data_e, false);
      if (render.empty() && !data.empty()) b.geoms.back().visual = true;
      return;
    }
    RaveGeom rg;
    rg.X_BG = X;
    if (type == "box" && extents) {
      rg.g.kind = Geometry::Kind::Box;
      rg.g.size = 2 * *extents;  // half extents
    } else if (type == "sphere" && radius) {
      rg.g.kind = Geometry::Kind::Sphere;
      rg.g.radius = *radius;
    } else if (type == "cylinder" && radius && height) {
      // OpenRAVE's cylinders lie along y; klimt's along z.
      rg.g.kind = Geometry::Kind::Cylinder;
      rg.g.radius = *radius;
      rg.g.length = *height;
      rg.X_BG = X * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
    } else {
      warn(where(file, e) + ": body '" + b.name + "': geometry of type '" + type + "' is not read");
      return;
    }
    b.geoms.push_back(rg);
  }

  void mass(const TiXmlElement* e, const std::string& file, RaveBody& b) {
    const std::string type = lower(e->Attribute("type") ? e->Attribute("type") : "");
    Inertial in;
    Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (is(c, "total")) in.mass = numbers(file, c, 1)[0];
      else if (is(c, "com")) {
        const auto v = numbers(file, c, 3);
        in.origin.xyz = Eigen::Vector3d(v[0], v[1], v[2]);
      } else if (is(c, "inertia")) {
        const auto v = numbers(file, c, 9);
        I << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
      }
    }
    if (type != "custom") warn(where(file, e) + ": body '" + b.name + "': mass of type '" + type + "' read as a point mass");
    in.inertia = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
    if (in.mass > 0) b.inertial = in;
  }

  void joint(const TiXmlElement* e, const std::string& file) {
    RaveJoint j;
    j.file = file;
    j.line = e->Row();
    const char* n = e->Attribute("name");
    j.name = n ? n : "";
    j.type = lower(e->Attribute("type") ? e->Attribute("type") : "hinge");
    if (const char* en = e->Attribute("enable")) j.enabled = lower(en) != "false" && std::string(en) != "0";
    if (const char* m = e->Attribute("mimic_pos")) j.mimic = m;
    std::vector<std::string> links;
    std::vector<double> limits;
    bool degrees = false;
    std::optional<Eigen::Vector3d> axis2, axis3;
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (is(c, "body")) links.push_back(text_of(c));
      else if (is(c, "offsetfrom")) j.offsetfrom = text_of(c);
      else if (is(c, "axis") || is(c, "axis1")) {
        const auto v = numbers(file, c, 3);
        j.axis = Eigen::Vector3d(v[0], v[1], v[2]);
      } else if (is(c, "axis2") || is(c, "axis3")) {
        const auto v = numbers(file, c, 3);
        (is(c, "axis2") ? axis2 : axis3) = Eigen::Vector3d(v[0], v[1], v[2]);
      } else if (is(c, "anchor")) {
        const auto v = numbers(file, c, 3);
        j.anchor = Eigen::Vector3d(v[0], v[1], v[2]);
      } else if (is(c, "limitsdeg")) limits = numbers(file, c, 2), degrees = true;
      else if (is(c, "limits") || is(c, "limitsrad")) limits = numbers(file, c, 2), degrees = false;
      else if (is(c, "maxvel")) j.limits.velocity = numbers(file, c, 1)[0];
      else if (is(c, "maxtorque")) j.limits.effort = numbers(file, c, 1)[0];
    }
    if (links.size() != 2)
      throw Error(where(file, e) + ": joint '" + j.name + "': " + std::to_string(links.size()) +
                  " <Body> elements (expected two: parent and child)");
    j.parent = links[0];
    j.child = links[1];
    // Joints of several degrees of freedom become hinges in a row through the anchor, with a
    // massless body between each two: universal and hinge2 turn about axis1 (fixed in the
    // parent) then about axis2 (carried by the first turn), spherical about the offsetfrom
    // body's x, y and z axes in turn (a ball joint as three hinges: singular where the second
    // turns the first and third axes onto each other). Their limits are pairs, one per degree
    // of freedom, in this order; the hinges are named NAME_1, NAME_2 (, NAME_3).
    std::vector<Eigen::Vector3d> axes;
    if (j.type == "hinge" || j.type == "slider") {
      axes = {j.axis};
    } else if (j.type == "universal" || j.type == "hinge2") {
      if (!axis2) throw Error(where(file, e) + ": joint '" + j.name + "': a " + j.type + " joint needs <axis2>");
      axes = {j.axis, *axis2};
    } else if (j.type == "spherical") {
      axes = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()};
    } else {
      throw Error(where(file, e) + ": joint '" + j.name + "': type '" + j.type +
                  "' is not supported (klimt reads hinge, slider, universal, hinge2 and spherical joints)");
    }
    if (!j.mimic.empty() && axes.size() > 1)
      throw Error(where(file, e) + ": joint '" + j.name + "': mimic_pos on a joint of several degrees of freedom");
    const bool several = axes.size() > 1;
    const std::string name = j.name, child = j.child;
    for (std::size_t k = 0; k < axes.size(); ++k) {
      RaveJoint h = j;
      h.type = j.type == "slider" ? "slider" : "hinge";
      h.axis = axes[k];
      if (several) {
        h.name = name + "_" + std::to_string(k + 1);
        if (k > 0) h.parent = joints_.back().child;
        if (k + 1 < axes.size()) {
          // The massless body between two hinges: at the anchor, oriented as the offsetfrom body
          // (or the parent), so that the next axis reads in the same frame at zero.
          RaveBody between;
          between.name = name + "_link" + std::to_string(k + 1);
          if (index_.count(between.name)) throw Error(where(file, e) + ": joint '" + name + "': a body is named '" + between.name + "'");
          between.offsetfrom = j.offsetfrom.empty() ? j.parent : j.offsetfrom;
          between.t = j.anchor;
          between.line = j.line;
          index_[between.name] = bodies_.size();
          bodies_.push_back(between);
          h.child = between.name;
        } else {
          h.child = child;
        }
      }
      if (limits.size() >= 2 * k + 2 && limits[2 * k] < limits[2 * k + 1]) {
        const double f = degrees && h.type == "hinge" ? M_PI / 180 : 1;
        h.limits.lower = limits[2 * k] * f;
        h.limits.upper = limits[2 * k + 1] * f;
      }
      joints_.push_back(h);
    }
  }

  void manipulator(const TiXmlElement* e, const std::string& file) {
    const char* n = e->Attribute("name");
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    std::string effector;
    for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (is(c, "effector")) effector = text_of(c);
      else pose_element(file, c, R, t);
    }
    if (!n || effector.empty()) return;
    manipulators_.push_back({n, effector, from_rt(R, t)});
  }

  Eigen::Isometry3d world(const std::string& name, int depth = 0) {
    auto it = index_.find(name);
    if (it == index_.end()) throw Error(chain_.source + ": offsetfrom names an unknown body '" + name + "'");
    if (depth > 256) throw Error(chain_.source + ": offsetfrom bodies form a cycle through '" + name + "'");
    const RaveBody& b = bodies_[it->second];
    const Eigen::Isometry3d local = from_rt(b.R, b.t);
    return b.offsetfrom.empty() ? local : world(b.offsetfrom, depth + 1) * local;
  }

  Chain build() {
    if (bodies_.empty()) throw Error(chain_.source + ": no <Body>");
    std::map<std::string, const RaveJoint*> joint_of_child;
    std::map<std::string, std::string> link_of_joint;
    std::vector<const RaveJoint*> closing;  // joints to a body that already has its parent joint
    for (const RaveJoint& j : joints_) {
      for (const std::string& b : {j.parent, j.child})
        if (!index_.count(b)) throw Error(j.file + ":" + std::to_string(j.line) + ": joint '" + j.name + "': unknown body '" + b + "'");
      if (joint_of_child.count(j.child)) {
        if (j.type != "hinge" || !j.mimic.empty())
          throw Error(j.file + ":" + std::to_string(j.line) + ": joint '" + j.name + "': body '" + j.child +
                      "' already has a parent joint, and a closed chain is read only through a hinge without mimic_pos");
        closing.push_back(&j);
        continue;
      }
      joint_of_child[j.child] = &j;
      link_of_joint[j.name] = j.child;
    }
    // Link frames: a hinge's frame sits on its anchor, with the child body's orientation.
    std::map<std::string, Eigen::Isometry3d> X_WL, X_WB;
    for (const RaveBody& b : bodies_) {
      X_WB[b.name] = world(b.name);
      Eigen::Isometry3d L = X_WB[b.name];
      auto j = joint_of_child.find(b.name);
      // (A disabled joint without a mimic is held fixed: its link keeps the body's frame.)
      if (j != joint_of_child.end() && j->second->type == "hinge" && (j->second->enabled || !j->second->mimic.empty())) {
        const Eigen::Isometry3d X_WO = world(j->second->offsetfrom.empty() ? j->second->parent : j->second->offsetfrom);
        L.translation() = X_WO * j->second->anchor;
      }
      X_WL[b.name] = L;
    }
    for (const RaveBody& b : bodies_) {
      Link l;
      l.name = b.name;
      l.line = b.line;
      const Eigen::Isometry3d X_LB = X_WL[b.name].inverse() * X_WB[b.name];
      for (const RaveGeom& g : b.geoms) {
        Geometry geo = g.g;
        geo.origin = Origin::from_transform(X_LB * g.X_BG);
        if (g.visual) l.ext.visual.push_back(geo);
        if (g.collision) l.ext.collision.push_back(geo);
      }
      if (b.inertial) {
        Inertial in = *b.inertial;
        in.origin.xyz = X_LB * in.origin.xyz;
        in.origin.rpy = Origin::from_transform(X_LB).rpy;  // the inertia's axes are the body's
        l.ext.inertial = in;
      }
      auto jt = joint_of_child.find(b.name);
      if (jt != joint_of_child.end()) {
        const RaveJoint& j = *jt->second;
        l.joint.name = j.name;
        // Anchor and axis are in the offsetfrom body's frame (the parent's when there is none).
        const Eigen::Isometry3d X_WO = world(j.offsetfrom.empty() ? j.parent : j.offsetfrom);
        const Eigen::Vector3d axis_W = X_WO.linear() * j.axis;
        if (!(axis_W.norm() > 0)) throw Error(j.file + ":" + std::to_string(j.line) + ": joint '" + j.name + "': zero axis");
        l.joint.axis = (X_WL[b.name].linear().transpose() * axis_W).normalized();
        l.joint.type = j.type == "hinge" ? JointType::Revolute : JointType::Prismatic;
        l.ext.limits = j.limits;
        if (!j.mimic.empty()) {
          // mimic_pos="JF1/3+0.8727": the other joint's name becomes x.
          std::string fn, on;
          std::size_t last = 0;
          const std::string& m = j.mimic;
          auto word_char = [](char ch) { return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_'; };
          for (std::size_t i = 0; i < m.size();) {
            const bool starts = (std::isalpha(static_cast<unsigned char>(m[i])) || m[i] == '_') &&
                                (i == 0 || !(word_char(m[i - 1]) || m[i - 1] == '.'));
            if (!starts) {
              ++i;
              continue;
            }
            std::size_t e = i;
            while (e < m.size() && word_char(m[e])) ++e;
            const std::string word = m.substr(i, e - i);
            fn += m.substr(last, i - last);
            if (link_of_joint.count(word)) {
              if (!on.empty() && on != link_of_joint[word])
                throw Error(j.file + ":" + std::to_string(j.line) + ": joint '" + j.name + "': mimic_pos over several joints");
              on = link_of_joint[word];
              fn += "x";
            } else {
              fn += word;
            }
            last = i = e;
          }
          fn += m.substr(last);
          if (on.empty())
            throw Error(j.file + ":" + std::to_string(j.line) + ": joint '" + j.name + "': mimic_pos '" + m +
                        "' names no joint of the robot");
          l.depends.on = {on};
          l.depends.fn = fn;
        } else if (!j.enabled) {
          // A disabled joint without a mimic is passive: held fixed here.
          l.joint.type = JointType::Fixed;
          l.joint.axis = Eigen::Vector3d::UnitZ();
          l.ext.limits = {};
        }
        if (l.ext.limits.lower && (0 < *l.ext.limits.lower || 0 > *l.ext.limits.upper)) l.value = *l.ext.limits.lower;
      }
      chain_.links.push_back(l);
    }
    for (const RaveBody& b : bodies_) {
      auto jt = joint_of_child.find(b.name);
      const Eigen::Isometry3d& L = X_WL[b.name];
      if (jt == joint_of_child.end()) {
        if (!chain_.bases.empty())
          warn(chain_.source + ": body '" + b.name + "' has no joint to the robot: fixed to the world");
        Base base;
        base.name = b.name;
        base.attribute = Attribute::from_origin(Origin::from_transform(L));
        chain_.bases.push_back(base);
        continue;
      }
      Successor s;
      s.name = b.name;
      s.attribute = Attribute::from_origin(Origin::from_transform(X_WL[jt->second->parent].inverse() * L));
      chain_.find_link(jt->second->parent)->successors.push_back(s);
    }
    // A hinge that closes a loop holds its anchor as one point of both bodies (klimt's point
    // closure, as OpenHRP's ExtraJoint): a massless link at the anchor, fixed to the child and
    // attached a second time to the parent there. The hinge's axis is not held (two rows fewer):
    // enough for a planar loop, whose other joints keep the axes parallel.
    for (const RaveJoint* j : closing) {
      const Eigen::Vector3d a_W = world(j->offsetfrom.empty() ? j->parent : j->offsetfrom) * j->anchor;
      std::string aux = j->name.empty() ? "closure" : j->name;
      while (chain_.find_link(aux) || chain_.find_end_effector(aux)) aux += "_";
      warn(j->file + ":" + std::to_string(j->line) + ": joint '" + j->name + "' closes a loop: its anchor is held as a point (its axis is not)");
      Link a;
      a.name = aux;
      chain_.links.push_back(a);
      Origin in_child, in_parent;
      in_child.xyz = X_WL[j->child].inverse() * a_W;
      in_parent.xyz = X_WL[j->parent].inverse() * a_W;
      in_parent.rpy = Origin::from_transform(X_WL[j->parent].inverse() * X_WL[j->child]).rpy;
      in_child.rpy = Eigen::Vector3d::Zero();
      Successor tree{aux, Attribute::from_origin(in_child)}, loop{aux, Attribute::from_origin(in_parent)};
      loop.closure = "point";
      chain_.find_link(j->child)->successors.push_back(tree);
      chain_.find_link(j->parent)->successors.push_back(loop);
    }
    for (const auto& [name, effector, X_ET] : manipulators_) {
      if (!index_.count(effector)) continue;
      EndEffector e;
      e.name = name;
      e.kind = EndEffectorKind::RTCP;
      chain_.end_effectors.push_back(e);
      Successor s;
      s.name = name;
      s.attribute = Attribute::from_origin(Origin::from_transform(X_WL[effector].inverse() * X_WB[effector] * X_ET));
      chain_.find_link(effector)->successors.push_back(s);
    }
    return chain_;
  }

  Chain chain_;
  std::vector<RaveBody> bodies_;
  std::map<std::string, std::size_t> index_;
  std::vector<RaveJoint> joints_;
  struct Manip {
    std::string name, effector;
    Eigen::Isometry3d X_ET;
  };
  std::vector<Manip> manipulators_;
};

// ---- GraspIt ----------------------------------------------------------------------------------

// A DH value: a number, or the DOF variable "dK" with a factor and an offset ("d1*0.5+10").
struct DhValue {
  int dof = -1;
  double factor = 1, offset = 0;
};

DhValue dh_value(const std::string& file, const TiXmlElement* e) {
  std::string s;
  for (char ch : text_of(e))
    if (!std::isspace(static_cast<unsigned char>(ch))) s += ch;
  DhValue v;
  // [-]dK[*factor][+-offset]
  {
    std::size_t i = 0;
    bool negative = false;
    if (i < s.size() && s[i] == '-' && i + 1 < s.size() && s[i + 1] == 'd') negative = true, ++i;
    if (i < s.size() && s[i] == 'd' && i + 1 < s.size() && std::isdigit(static_cast<unsigned char>(s[i + 1]))) {
      const char* p = s.c_str() + i + 1;
      char* end = nullptr;
      v.dof = static_cast<int>(std::strtol(p, &end, 10));
      v.factor = negative ? -1 : 1;
      bool ok = true;
      if (*end == '*') {
        char* e2 = nullptr;
        const double f = std::strtod(end + 1, &e2);
        ok = e2 != end + 1;
        v.factor *= f;
        end = e2;
      }
      if (ok && (*end == '+' || *end == '-')) {
        char* e2 = nullptr;
        v.offset = std::strtod(end, &e2);
        ok = e2 != end;
        end = e2;
      }
      if (ok && *end == '\0') return v;
      v = DhValue{};
    }
  }
  try {
    std::size_t used = 0;
    v.offset = std::stod(s, &used);
    if (used == s.size()) return v;
  } catch (const std::exception&) {
  }
  throw Error(where(file, e) + ": <" + e->Value() + "> '" + s + "' (expected a number or dK[*f][+o])");
}

// A GraspIt link file: <mass> g, <cog> mm, <inertia_matrix> (per unit mass, mm^2), <geometryFile>.
void graspit_link(const std::string& file, Link& l) {
  auto doc = parse(file);
  const TiXmlElement* root = doc->RootElement();
  if (!root) throw Error(file + ": empty XML file");
  Inertial in;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const TiXmlElement* c = root->FirstChildElement(); c; c = c->NextSiblingElement()) {
    if (is(c, "mass")) in.mass = numbers(file, c, 1)[0] / 1000;
    else if (is(c, "cog")) {
      const auto v = numbers(file, c, 3);
      in.origin.xyz = Eigen::Vector3d(v[0], v[1], v[2]) / 1000;
    } else if (is(c, "inertia_matrix")) {
      const auto v = numbers(file, c, 9);
      I << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    } else if (is(c, "geometryfile")) {
      Geometry g;
      g.kind = Geometry::Kind::Mesh;
      g.mesh_path = find_file(text_of(c), file, c, {"iv"});
      g.mesh_uri = g.mesh_path;
      g.scale = Eigen::Vector3d::Constant(0.001);  // GraspIt's geometry is in millimetres
      l.ext.visual.push_back(g);
      l.ext.collision.push_back(g);
    }
  }
  if (in.mass > 0) {
    // GraspIt's <inertia_matrix> is per unit mass, in the geometry's mm^2, about the cog: its
    // DynamicBody::loadFromXml takes it as it is, and computeDefaultInertiaMatrix, which makes
    // the same quantity from the mesh, "assumes unity mass" (graspit src/body.cpp).
    I *= in.mass * 1e-6;  // mm^2 per unit mass -> kg m^2
    in.inertia = {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)};
    l.ext.inertial = in;
  }
}

Eigen::Isometry3d graspit_transform(const std::string& file, const TiXmlElement* e) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (const TiXmlElement* c = e->FirstChildElement(); c; c = c->NextSiblingElement()) {
    if (is(c, "translation")) {
      const auto v = numbers(file, c, 3);
      X = X * Eigen::Translation3d(Eigen::Vector3d(v[0], v[1], v[2]) / 1000);
    } else if (is(c, "rotation")) {
      std::istringstream in(text_of(c));
      double angle = 0;
      std::string axis;
      in >> angle >> axis;
      const std::string a = lower(axis);
      const Eigen::Vector3d u = a == "x" ? Eigen::Vector3d::UnitX() : a == "y" ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
      if (a != "x" && a != "y" && a != "z") throw Error(where(file, c) + ": rotation axis '" + axis + "' (expected x, y or z)");
      X = X * Eigen::AngleAxisd(angle * M_PI / 180, u);
    } else if (is(c, "rotationmatrix")) {
      const auto v = numbers(file, c, 9);
      Eigen::Matrix3d M;
      M << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
      X = X * Eigen::Isometry3d(M);
    }
  }
  return X;
}

Chain read_graspit_file(const std::string& path) {
  const std::string abs = fs::absolute(path).lexically_normal().string();
  auto doc = parse(abs);
  const TiXmlElement* root = doc->RootElement();
  Chain chain;
  chain.source = abs;
  chain.name = root->Attribute("type") ? root->Attribute("type") : fs::path(abs).stem().string();
  Link palm;
  palm.name = "palm";
  if (const TiXmlElement* p = root->FirstChildElement("palm")) {
    palm.name = fs::path(text_of(p)).stem().string();
    graspit_link(find_file(text_of(p), abs, p, {"iv"}), palm);
  }
  chain.links.push_back(palm);
  chain.bases.push_back({palm.name, {}, 0});
  std::map<int, std::string> dof_owner;  // the first joint of each DOF is the independent one
  int chain_index = 0;
  for (const TiXmlElement* c = root->FirstChildElement("chain"); c; c = c->NextSiblingElement("chain"), ++chain_index) {
    Eigen::Isometry3d X_chain = Eigen::Isometry3d::Identity();
    if (const TiXmlElement* t = c->FirstChildElement("transform")) X_chain = graspit_transform(abs, t);
    std::vector<const TiXmlElement*> joints, links;
    for (const TiXmlElement* j = c->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) joints.push_back(j);
    for (const TiXmlElement* l = c->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) links.push_back(l);
    if (joints.size() != links.size())
      throw Error(where(abs, c) + ": chain with " + std::to_string(joints.size()) + " joints and " +
                  std::to_string(links.size()) + " links (expected one link per joint)");
    std::string previous = palm.name;
    Attribute into = Attribute::from_origin(Origin::from_transform(X_chain));
    for (std::size_t k = 0; k < joints.size(); ++k) {
      const TiXmlElement* j = joints[k];
      const std::string type = lower(j->Attribute("type") ? j->Attribute("type") : "revolute");
      if (type != "revolute" && type != "prismatic")
        throw Error(where(abs, j) + ": joint type '" + type + "' (expected Revolute or Prismatic)");
      const TiXmlElement *te = j->FirstChildElement("theta"), *de = j->FirstChildElement("d"),
                         *ae = j->FirstChildElement("a"), *al = j->FirstChildElement("alpha");
      if (!te || !de || !ae || !al) throw Error(where(abs, j) + ": joint without theta, d, a and alpha");
      const DhValue theta = dh_value(abs, te), d = dh_value(abs, de), a = dh_value(abs, ae), alpha = dh_value(abs, al);
      const DhValue& var = type == "revolute" ? theta : d;
      if (var.dof < 0 || a.dof >= 0 || alpha.dof >= 0 || (type == "revolute" ? d.dof : theta.dof) >= 0)
        throw Error(where(abs, j) + ": the DOF variable must stand in " + (type == "revolute" ? "theta" : "d") + " alone");
      Link l;
      l.name = fs::path(text_of(links[k])).stem().string();
      if (chain.find_link(l.name)) l.name += "_" + std::to_string(chain_index);
      l.joint.name = "chain" + std::to_string(chain_index) + "_joint" + std::to_string(k);
      l.joint.type = type == "revolute" ? JointType::Revolute : JointType::Prismatic;
      const double unit = type == "revolute" ? M_PI / 180 : 0.001;
      const TiXmlElement *lo = j->FirstChildElement("minValue"), *hi = j->FirstChildElement("maxValue");
      if (lo && hi) {
        const double a0 = numbers(abs, lo, 1)[0] * unit, a1 = numbers(abs, hi, 1)[0] * unit;
        if (a0 < a1) {
          l.ext.limits.lower = a0;
          l.ext.limits.upper = a1;
          if (0 < a0 || 0 > a1) l.value = a0;
        }
      }
      // The joint's DH row with its variable at zero: theta = offset (deg), d = offset (mm).
      DhRow row;
      row.convention = DhConvention::Standard;
      row.theta = (type == "revolute" ? var.offset : theta.offset) * M_PI / 180;
      row.d = (type == "prismatic" ? var.offset : d.offset) / 1000;
      row.a = a.offset / 1000;
      row.alpha = alpha.offset * M_PI / 180;
      graspit_link(find_file(text_of(links[k]), abs, links[k], {"iv"}), l);
      // Its geometry is given in the frame after the row: placed from the joint frame by it.
      const Eigen::Isometry3d X_row = row.transform();
      for (auto* list : {&l.ext.visual, &l.ext.collision})
        for (Geometry& g : *list) g.origin = Origin::from_transform(X_row * g.origin.transform());
      if (l.ext.inertial) {
        const Eigen::Isometry3d X = X_row * l.ext.inertial->origin.transform();
        l.ext.inertial->origin = Origin::from_transform(X);
      }
      auto owner = dof_owner.find(var.dof);
      if (owner == dof_owner.end()) {
        dof_owner[var.dof] = l.name;
        if (var.factor != 1)
          warn(where(abs, j) + ": joint '" + l.joint.name + "': the factor of the first joint of DOF " +
               std::to_string(var.dof) + " is taken as 1");
      } else {
        l.depends.on = {owner->second};
        l.depends.multiplier = var.factor;
      }
      Successor s;
      s.name = l.name;
      s.attribute = into;
      chain.find_link(previous)->successors.push_back(s);
      chain.links.push_back(l);
      previous = l.name;
      into = Attribute::from_dh(row);
    }
    // The chain's end: a frame after the last row.
    EndEffector e;
    e.name = "chain" + std::to_string(chain_index) + "_tip";
    e.kind = EndEffectorKind::RTCP;
    chain.end_effectors.push_back(e);
    chain.find_link(previous)->successors.push_back({e.name, into, "point", 0});
  }
  return chain;
}

}  // namespace

std::string xml_robot_format(const std::string& text) {
  const std::string l = lower(text);
  if (l.find("<kinbody") != std::string::npos) return "openrave";
  if (l.find("<palm") != std::string::npos && l.find("<chain") != std::string::npos) return "graspit";
  if (l.find("<link") == std::string::npos && l.find("<body") != std::string::npos) return "openrave";
  return "urdf";
}

Chain read_openrave(const std::string& path, const LoadOptions&) { return RaveReader().read(path); }

Chain read_graspit(const std::string& path, const LoadOptions&) { return read_graspit_file(path); }

}  // namespace klimt::cad
