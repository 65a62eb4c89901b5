// Reading URDF into a Chain.
//
// urdfdom validates the file and finds the tree (its messages are captured, never printed);
// TinyXML walks the same text for what urdfdom loses: file order (urdfdom keeps std::maps),
// line numbers, whether an attribute was written at all, and origins exactly as written (urdfdom
// keeps quaternions). Mapping:
//   URDF link            -> klimt::Link of the same name, in file order; the root gets a Base
//   joint parent->child  -> the child's Joint, and a Successor of the parent (joint origin)
//   <mimic>              -> the child's Dependency in linear form on the mimicked joint's link
//   degenerate limits    -> "not given", with a warning (lower == upper, effort 0, velocity 0)
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <charconv>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "io/mesh_file.hpp"

namespace klimt {
namespace {

// ---- Messages -----------------------------------------------------------------------------

/// Names the file (and line) in every message.
struct Where {
  std::string label;  ///< the source, or a stand-in when the text has no file

  std::string at(const TiXmlNode* node) const {
    if (node != nullptr && node->Row() > 0) return label + ":" + std::to_string(node->Row());
    return label;
  }
  [[noreturn]] void fail(const TiXmlNode* node, const std::string& what) const {
    throw Error(at(node) + ": " + what);
  }
};

std::string quoted(const std::string& s) {
  return "'" + s + "'";
}

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) out += sep;
    out += parts[i];
  }
  return out;
}

// ---- Numbers as written -------------------------------------------------------------------

/// Parses whitespace-separated numbers, locale-independently. nullopt on any malformed value or
/// a count other than `n`.
std::optional<std::vector<double>> parse_numbers(const char* text, std::size_t n) {
  std::vector<double> values;
  if (text == nullptr) return std::nullopt;
  const char* p = text;
  const char* end = text + std::strlen(text);
  while (true) {
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')) ++p;
    if (p == end) break;
    if (*p == '+') ++p;  // from_chars does not take a leading '+'; istream (urdfdom) does
    double v = 0;
    auto res = std::from_chars(p, end, v);
    if (res.ec != std::errc() || (res.ptr < end && !(*res.ptr == ' ' || *res.ptr == '\t' ||
                                                     *res.ptr == '\n' || *res.ptr == '\r'))) {
      return std::nullopt;
    }
    values.push_back(v);
    p = res.ptr;
  }
  if (values.size() != n) return std::nullopt;
  return values;
}

Eigen::Vector3d parse_vector3(const Where& where, const TiXmlElement* element, const char* attr,
                              const Eigen::Vector3d& fallback) {
  const char* text = element == nullptr ? nullptr : element->Attribute(attr);
  if (text == nullptr) return fallback;
  auto v = parse_numbers(text, 3);
  if (!v) {
    where.fail(element, std::string("<") + element->Value() + "> " + attr + "=\"" + text +
                            "\" is not three numbers");
  }
  return Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
}

/// An <origin xyz rpy> element (absent: identity), exactly as written.
Origin parse_origin(const Where& where, const TiXmlElement* origin) {
  Origin o;
  if (origin == nullptr) return o;
  o.xyz = parse_vector3(where, origin, "xyz", Eigen::Vector3d::Zero());
  o.rpy = parse_vector3(where, origin, "rpy", Eigen::Vector3d::Zero());
  return o;
}

// ---- urdfdom with its console output captured ---------------------------------------------

class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      add(errors, text);
    } else if (level == console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      add(warnings, text);
    }
  }
  std::vector<std::string> errors, warnings;

 private:
  static void add(std::vector<std::string>& list, std::string text) {
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    for (const std::string& s : list) {
      if (s == text) return;
    }
    list.push_back(text);
  }
};

/// Runs urdfdom with console_bridge redirected (console_bridge is process-global, hence the
/// lock). Every error message is a failure: urdfdom ignores some of its own (a bad <inertial>
/// leaves the link half-read but the model is still returned).
urdf::ModelInterfaceSharedPtr parse_with_urdfdom(const std::string& text, const Where& where) {
  static std::mutex mutex;
  CapturingHandler handler;
  urdf::ModelInterfaceSharedPtr model;
  {
    std::lock_guard<std::mutex> lock(mutex);
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    const console_bridge::LogLevel previous_level = console_bridge::getLogLevel();
    console_bridge::useOutputHandler(&handler);
    console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_WARN);
    try {
      model = urdf::parseURDF(text);
    } catch (const std::exception& e) {
      handler.errors.push_back(e.what());
      model.reset();
    }
    console_bridge::setLogLevel(previous_level);
    console_bridge::useOutputHandler(previous);
  }
  if (!model || !handler.errors.empty()) {
    std::string reason =
        handler.errors.empty() ? "urdfdom rejected the file" : join(handler.errors, "; ");
    throw Error(where.label + ": invalid URDF: " + reason);
  }
  for (const std::string& w : handler.warnings) warn(where.label + ": " + w);
  return model;
}

// ---- The XML itself -----------------------------------------------------------------------

void check_text(const std::string& text, const Where& where) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw Error(where.label + ": invalid URDF: the file is empty");
  }
  const std::string::size_type nul = text.find('\0');
  if (nul != std::string::npos) {
    throw Error(where.label + ": invalid URDF: not a text file (binary data at byte " +
                std::to_string(nul) + ")");
  }
}

// TinyXML parses nested elements by recursion: a file of a few megabytes of nested tags (the
// fuzz target's deep.urdf, 300,000 levels) overflowed the stack. URDF is a few levels deep; the
// text is scanned for its depth before any parser sees it.
constexpr int kMaxXmlDepth = 200;

void check_depth(const std::string& text, const Where& where) {
  int depth = 0, line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') ++line;
    if (text[i] != '<') continue;
    auto skip_to = [&](const char* end) {
      const std::size_t e = text.find(end, i);
      const std::size_t stop = e == std::string::npos ? text.size() : e;
      for (; i < stop; ++i) line += text[i] == '\n';
    };
    if (text.compare(i, 4, "<!--") == 0) { skip_to("-->"); continue; }
    if (text.compare(i, 9, "<![CDATA[") == 0) { skip_to("]]>"); continue; }
    if (i + 1 < text.size() && (text[i + 1] == '?' || text[i + 1] == '!')) { skip_to(">"); continue; }
    const bool closing = i + 1 < text.size() && text[i + 1] == '/';
    // The end of the tag, outside quoted attribute values.
    char quote = 0;
    std::size_t j = i + 1;
    for (; j < text.size(); ++j) {
      const char c = text[j];
      if (c == '\n') ++line;
      if (quote) { if (c == quote) quote = 0; }
      else if (c == '"' || c == '\'') quote = c;
      else if (c == '>') break;
    }
    const bool empty = j < text.size() && j > i && text[j - 1] == '/';
    if (closing) --depth;
    else if (!empty && ++depth > kMaxXmlDepth)
      throw Error(where.label + ":" + std::to_string(line) + ": invalid URDF: elements nested more than " +
                  std::to_string(kMaxXmlDepth) + " deep");
    i = j;
  }
}

void parse_xml(TiXmlDocument& doc, const std::string& text, const Where& where) {
  doc.Parse(text.c_str());
  if (!doc.Error()) return;
  std::string reason = doc.ErrorDesc();
  if (doc.ErrorId() == TiXmlBase::TIXML_ERROR_DOCUMENT_EMPTY) {
    reason = "no XML element found (not an XML file?)";
  } else if (doc.ErrorRow() <= 0) {
    reason += " (the file ends early: truncated?)";
  }
  if (doc.ErrorRow() > 0) {
    throw Error(where.label + ":" + std::to_string(doc.ErrorRow()) + ": invalid URDF: " + reason);
  }
  throw Error(where.label + ": invalid URDF: " + reason);
}

std::vector<const TiXmlElement*> children(const TiXmlElement* parent, const char* name) {
  std::vector<const TiXmlElement*> out;
  for (const TiXmlElement* e = parent->FirstChildElement(name); e != nullptr;
       e = e->NextSiblingElement(name)) {
    out.push_back(e);
  }
  return out;
}

std::string attribute(const TiXmlElement* e, const char* name) {
  const char* v = e == nullptr ? nullptr : e->Attribute(name);
  return v == nullptr ? std::string() : std::string(v);
}

// ---- Materials (urdfdom's resolution, with colours kept as doubles) -----------------------

/// An rgba colour as written; nullopt when absent or malformed (malformed: warned).
std::optional<Eigen::Vector4d> parse_rgba(const Where& where, const TiXmlElement* material) {
  const TiXmlElement* color = material->FirstChildElement("color");
  const char* rgba = color == nullptr ? nullptr : color->Attribute("rgba");
  if (rgba == nullptr) return std::nullopt;
  auto v = parse_numbers(rgba, 4);
  if (!v) {
    warn(where.at(color) + ": material " + quoted(attribute(material, "name")) + ": rgba=\"" +
         rgba + "\" is not four numbers; ignored");
    return std::nullopt;
  }
  return Eigen::Vector4d((*v)[0], (*v)[1], (*v)[2], (*v)[3]);
}

/// Materials by name as urdfdom sees them: all robot-level ones first, then each visual's
/// complete inline material the first time its name appears (later visuals naming it get it,
/// even when they define their own colour: urdfdom and the ROS tools behave so).
class Materials {
 public:
  Materials(const Where& where, const TiXmlElement* robot) : where_(where) {
    for (const TiXmlElement* m : children(robot, "material")) {
      known_.emplace(attribute(m, "name"), parse_rgba(where_, m));
    }
  }

  /// Fills color and material of a visual from its <material> element (may be null).
  void apply(const TiXmlElement* material, Geometry& g) {
    if (material == nullptr) return;
    g.material = attribute(material, "name");
    const std::optional<Eigen::Vector4d> local = parse_rgba(where_, material);
    if (g.material.empty()) {
      g.color = local;
      return;
    }
    auto it = known_.find(g.material);
    if (it != known_.end()) {
      g.color = it->second;
      return;
    }
    const TiXmlElement* texture = material->FirstChildElement("texture");
    const bool complete = local.has_value() || attribute(texture, "filename") != "";
    if (complete) known_.emplace(g.material, local);
    g.color = local;
  }

 private:
  const Where& where_;
  std::map<std::string, std::optional<Eigen::Vector4d>> known_;
};

// ---- Pieces of a link ---------------------------------------------------------------------

std::optional<JointType> joint_type(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE: return JointType::Revolute;
    case urdf::Joint::CONTINUOUS: return JointType::Continuous;
    case urdf::Joint::PRISMATIC: return JointType::Prismatic;
    case urdf::Joint::FIXED: return JointType::Fixed;
    case urdf::Joint::FLOATING: return JointType::Floating;
    default: return std::nullopt;  // planar, unknown
  }
}

/// Limits of a scalar joint; degenerate values become "not given" with one warning.
Limits read_limits(const Where& where, const urdf::Joint& joint, JointType type,
                   const TiXmlElement* joint_xml) {
  Limits limits;
  if (!is_scalar(type) || !joint.limits) return limits;
  const TiXmlElement* limit_xml = joint_xml->FirstChildElement("limit");
  const urdf::JointLimits& l = *joint.limits;
  std::vector<std::string> notes;

  if (type != JointType::Continuous) {
    const bool has_lower = limit_xml->Attribute("lower") != nullptr;
    const bool has_upper = limit_xml->Attribute("upper") != nullptr;
    if (!has_lower && !has_upper) {
      notes.push_back("<limit> without lower/upper: no position limits");
    } else {
      if (!has_lower) notes.push_back("<limit> without lower: taken as 0 (the URDF default)");
      if (!has_upper) notes.push_back("<limit> without upper: taken as 0 (the URDF default)");
      if (l.lower > l.upper) {
        where.fail(limit_xml, "joint " + quoted(joint.name) + ": lower limit " +
                                  format_number(l.lower) + " is above upper limit " +
                                  format_number(l.upper));
      }
      if (l.lower == l.upper) {
        notes.push_back("lower == upper (" + format_number(l.lower) + "): no position limits");
      } else {
        limits.lower = l.lower;
        limits.upper = l.upper;
      }
    }
  }
  if (l.effort == 0) {
    notes.push_back("effort 0: no effort limit");
  } else {
    limits.effort = l.effort;
  }
  if (l.velocity == 0) {
    notes.push_back("velocity 0: no velocity limit");
  } else {
    limits.velocity = l.velocity;
  }
  if (!notes.empty())
    warn(where.label + ": joint " + quoted(joint.name) + ": " + join(notes, "; "));
  return limits;
}

Inertial read_inertial(const Where& where, const std::string& link, const urdf::Inertial& in,
                       const TiXmlElement* inertial_xml) {
  Inertial inertial;
  inertial.mass = in.mass;
  if (in.mass < 0) {
    where.fail(inertial_xml->FirstChildElement("mass"),
               "link " + quoted(link) + ": negative mass " + format_number(in.mass));
  }
  inertial.origin = parse_origin(where, inertial_xml->FirstChildElement("origin"));
  inertial.inertia = {in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz};
  return inertial;
}

/// The default for a moving link without <inertial>: 0.01 kg as a solid box over the bounds of
/// its collision geometry (else its visual), each side at least 0.02 m; a solid sphere of radius
/// 0.01 m at the link frame where it has no geometry (or a mesh cannot be read). A sphere at the
/// joint gave the Robotiq 2F-85's fingers (whose URDF comments its inertials out) 4e-7 kg m^2
/// about their joints where their geometry implies about 7e-6: grasping, a pad weighed 1/200 of
/// a 0.1 kg cube, Bullet's solver let the mimic rows slip by 1e-2 rad and the computed-torque
/// squeeze (M Kp e) came to 0.9 N a pad.
Inertial default_inertial(const std::vector<Geometry>& geometry, const LoadOptions& options) {
  constexpr double m = 0.01, r = 0.01, min_side = 2 * r;
  Inertial inertial;
  inertial.mass = m;
  const double i = 0.4 * m * r * r;
  inertial.inertia = {i, i, i, 0, 0, 0};
  Eigen::AlignedBox3d bounds;
  for (const Geometry& g : geometry) {
    std::vector<Eigen::Vector3d> points;
    const auto corners = [&](const Eigen::Vector3d& half) {
      for (int k = 0; k < 8; ++k)
        points.emplace_back(k & 1 ? half.x() : -half.x(), k & 2 ? half.y() : -half.y(), k & 4 ? half.z() : -half.z());
    };
    switch (g.kind) {
      case Geometry::Kind::Box: corners(g.size / 2); break;
      case Geometry::Kind::Sphere: corners(Eigen::Vector3d::Constant(g.radius)); break;
      case Geometry::Kind::Cylinder: corners(Eigen::Vector3d(g.radius, g.radius, g.length / 2)); break;
      case Geometry::Kind::Capsule: corners(Eigen::Vector3d(g.radius, g.radius, g.length / 2 + g.radius)); break;
      case Geometry::Kind::Mesh: {
        if (!options.check_meshes || g.mesh_path.empty()) return inertial;
        try {
          for (const Eigen::Vector3f& p : io::read_mesh_file(g.mesh_path, g.scale).positions) points.push_back(p.cast<double>());
        } catch (const Error&) {
          return inertial;  // the mesh's own reader reports it where the mesh is used
        }
        break;
      }
    }
    const Eigen::Isometry3d X = g.origin.transform();
    for (const Eigen::Vector3d& p : points) bounds.extend(X * p);
  }
  if (bounds.isEmpty() || !bounds.min().allFinite() || !bounds.max().allFinite()) return inertial;
  const Eigen::Vector3d side = bounds.sizes().cwiseMax(min_side);
  inertial.origin.xyz = bounds.center();
  const Eigen::Vector3d sq = side.cwiseProduct(side);
  inertial.inertia = {m * (sq.y() + sq.z()) / 12, m * (sq.x() + sq.z()) / 12, m * (sq.x() + sq.y()) / 12, 0, 0, 0};
  return inertial;
}

Geometry read_geometry(const Where& where, const std::string& link, const urdf::Geometry& shape,
                       const std::string& name, const TiXmlElement* element,
                       const std::string& source, const LoadOptions& options) {
  Geometry g;
  g.name = name;
  g.origin = parse_origin(where, element->FirstChildElement("origin"));
  switch (shape.type) {
    case urdf::Geometry::BOX: {
      const auto& box = static_cast<const urdf::Box&>(shape);
      g.kind = Geometry::Kind::Box;
      g.size = Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& cylinder = static_cast<const urdf::Cylinder&>(shape);
      g.kind = Geometry::Kind::Cylinder;
      g.radius = cylinder.radius;
      g.length = cylinder.length;
      break;
    }
    case urdf::Geometry::SPHERE: {
      g.kind = Geometry::Kind::Sphere;
      g.radius = static_cast<const urdf::Sphere&>(shape).radius;
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& mesh = static_cast<const urdf::Mesh&>(shape);
      g.kind = Geometry::Kind::Mesh;
      g.mesh_uri = mesh.filename;
      g.scale = Eigen::Vector3d(mesh.scale.x, mesh.scale.y, mesh.scale.z);
      const std::string context = "link " + quoted(link);
      try {
        g.mesh_path = resolve_resource(g.mesh_uri, source, options, context);
      } catch (const Error& e) {
        g.mesh_path.clear();
        if (options.check_meshes) {
          // resolve_resource names the file; the message gets the line of the <mesh> instead.
          const TiXmlElement* geometry = element->FirstChildElement("geometry");
          const TiXmlElement* mesh_xml = geometry == nullptr ? nullptr : geometry->FirstChildElement("mesh");
          std::string what = e.what();
          if (!source.empty() && what.rfind(source + ": ", 0) == 0) what.erase(0, source.size() + 2);
          where.fail(mesh_xml != nullptr ? mesh_xml : element, what);
        }
      }
      break;
    }
  }
  return g;
}

// ---- Mimic --------------------------------------------------------------------------------

struct Mimic {
  std::string joint;   ///< the dependent joint
  std::string target;  ///< the joint it mimics
  double multiplier = 1, offset = 0;
  const TiXmlElement* xml = nullptr;
};

struct JointRecord {
  std::string child_link;
  JointType type = JointType::Fixed;
};

void check_mimics(const Where& where, const std::vector<Mimic>& mimics,
                  const std::map<std::string, JointRecord>& joints) {
  std::map<std::string, std::string> target_of;
  for (const Mimic& m : mimics) {
    auto it = joints.find(m.target);
    if (it == joints.end()) {
      where.fail(m.xml, "joint " + quoted(m.joint) + ": mimic refers to unknown joint " +
                            quoted(m.target));
    }
    if (!is_scalar(it->second.type)) {
      where.fail(m.xml, "joint " + quoted(m.joint) + ": mimic refers to joint " + quoted(m.target) +
                            ", which is " + to_string(it->second.type));
    }
    target_of[m.joint] = m.target;
  }
  for (const Mimic& m : mimics) {
    std::vector<std::string> path{m.joint};
    std::set<std::string> seen{m.joint};
    for (auto it = target_of.find(m.joint); it != target_of.end();
         it = target_of.find(it->second)) {
      path.push_back(it->second);
      if (it->second == m.joint) {
        where.fail(m.xml, "joint " + quoted(m.joint) + ": mimic cycle: " + join(path, " -> "));
      }
      if (!seen.insert(it->second).second) break;  // a cycle that does not pass m.joint
    }
  }
}

// What reading one URDF shares: the XML (file order, lines), urdfdom's model, the chain built.
struct UrdfReading {
  Where where;
  const TiXmlElement* robot = nullptr;
  urdf::ModelInterfaceSharedPtr model;
  Chain chain;
  std::vector<const TiXmlElement*> link_xml;
  std::map<std::string, std::size_t> link_index;
  std::map<std::string, JointRecord> joints;
  std::vector<Mimic> mimics;

  Link& link(const std::string& name) { return chain.links.at(link_index.at(name)); }
};

// Links in file order, each fixed until a joint names it as its child.
void read_links(UrdfReading& r) {
  r.link_xml = children(r.robot, "link");
  for (const TiXmlElement* e : r.link_xml) {
    Link link;
    link.name = attribute(e, "name");
    link.joint.type = JointType::Fixed;
    link.line = e->Row();
    r.link_index[link.name] = r.chain.links.size();
    r.chain.links.push_back(std::move(link));
  }
}

// Joints in file order: the child's joint, the parent's successor; mimics are collected.
void read_joints(UrdfReading& r) {
  const Where& where = r.where;
  for (const TiXmlElement* e : children(r.robot, "joint")) {
    const std::string name = attribute(e, "name");
    const urdf::JointConstSharedPtr joint = r.model->getJoint(name);
    if (!joint) where.fail(e, "joint " + quoted(name) + ": not read by urdfdom");
    const std::optional<JointType> type = joint_type(*joint);
    if (!type) {
      where.fail(e, "joint " + quoted(name) + ": type '" + attribute(e, "type") +
                        "' is not supported (revolute, continuous, prismatic, fixed, floating)");
    }
    Link& child = r.link(joint->child_link_name);
    Link& parent = r.link(joint->parent_link_name);

    child.joint.type = *type;
    child.joint.name = name == child.name ? std::string() : name;
    const TiXmlElement* axis = e->FirstChildElement("axis");
    if (is_scalar(*type)) {
      child.joint.axis = parse_vector3(where, axis, "xyz", Eigen::Vector3d::UnitX());
    } else {
      // urdfdom ignores the axis of fixed and floating joints; keep it when it reads cleanly.
      auto v = parse_numbers(axis == nullptr ? nullptr : axis->Attribute("xyz"), 3);
      child.joint.axis = v ? Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]) : Eigen::Vector3d::UnitX();
    }
    child.ext.limits = read_limits(where, *joint, *type, e);
    if (const TiXmlElement* d = e->FirstChildElement("dynamics"); d != nullptr && joint->dynamics) {
      const std::pair<const char*, double> values[] = {{"damping", joint->dynamics->damping},
                                                       {"friction", joint->dynamics->friction}};
      for (const auto& [key, value] : values)
        if (!(value >= 0) || !std::isfinite(value))
          where.fail(d, "joint " + quoted(name) + ": <dynamics> " + key + "=\"" + attribute(d, key) +
                            "\" (must be a finite number, not negative)");
      if (is_scalar(*type)) {
        child.joint.dynamics.damping = joint->dynamics->damping;
        child.joint.dynamics.friction = joint->dynamics->friction;
      } else if (joint->dynamics->damping != 0 || joint->dynamics->friction != 0) {
        warn(where.at(d) + ": joint " + quoted(name) + ": <dynamics> on a " + to_string(*type) + " joint is ignored");
      }
    }
    // URDF has no initial value: take 0, or the nearest limit when 0 lies outside them
    // (Panda's joint 4 is limited to [-3.07, -0.07]).
    const Limits& lim = child.ext.limits;
    if (lim.lower && *lim.lower > 0) child.value = *lim.lower;
    if (lim.upper && *lim.upper < 0) child.value = *lim.upper;

    Successor successor;
    successor.name = child.name;
    successor.line = e->Row();
    successor.attribute =
        Attribute::from_origin(parse_origin(where, e->FirstChildElement("origin")));
    parent.successors.push_back(std::move(successor));

    r.joints[name] = JointRecord{child.name, *type};
    if (const TiXmlElement* m = e->FirstChildElement("mimic"); m != nullptr && joint->mimic) {
      if (is_scalar(*type)) {
        r.mimics.push_back(Mimic{name, joint->mimic->joint_name, joint->mimic->multiplier,
                               joint->mimic->offset, m});
      } else {
        warn(where.at(m) + ": joint " + quoted(name) + ": <mimic> on a " + to_string(*type) +
             " joint is ignored");
      }
    }
  }
}

// Mimics become dependencies of the child links: q = multiplier * x + offset.
void apply_mimics(UrdfReading& r) {
  check_mimics(r.where, r.mimics, r.joints);
  for (const Mimic& m : r.mimics) {
    Link& link = r.link(r.joints.at(m.joint).child_link);
    link.depends.on = {r.joints.at(m.target).child_link};
    link.depends.fn.clear();
    link.depends.multiplier = m.multiplier;
    link.depends.offset = m.offset;
  }
}

// Mass properties and geometry, link by link; `root` may go without an inertial.
void read_link_extensions(UrdfReading& r, const std::string& root, const std::string& source, const LoadOptions& options) {
  const Where& where = r.where;
  Materials materials(where, r.robot);
  for (const TiXmlElement* e : r.link_xml) {
    Link& link = r.link(attribute(e, "name"));
    const urdf::LinkConstSharedPtr ulink = r.model->getLink(link.name);
    if (!ulink) where.fail(e, "link " + quoted(link.name) + ": not read by urdfdom");

    if (ulink->inertial) {
      link.ext.inertial =
          read_inertial(where, link.name, *ulink->inertial, e->FirstChildElement("inertial"));
    }
    const bool defaulted = !ulink->inertial && link.name != root && link.joint.type != JointType::Fixed;
    if (defaulted)
      warn(where.label + ": link " + quoted(link.name) +
           ": no <inertial>, using the default 0.01 kg");

    const std::vector<const TiXmlElement*> visual_xml = children(e, "visual");
    if (visual_xml.size() != ulink->visual_array.size()) {
      where.fail(e, "link " + quoted(link.name) + ": urdfdom read " +
                        std::to_string(ulink->visual_array.size()) + " of " +
                        std::to_string(visual_xml.size()) + " <visual> elements");
    }
    for (std::size_t i = 0; i < visual_xml.size(); ++i) {
      const urdf::Visual& v = *ulink->visual_array[i];
      Geometry g =
          read_geometry(where, link.name, *v.geometry, v.name, visual_xml[i], source, options);
      materials.apply(visual_xml[i]->FirstChildElement("material"), g);
      link.ext.visual.push_back(std::move(g));
    }

    const std::vector<const TiXmlElement*> collision_xml = children(e, "collision");
    if (collision_xml.size() != ulink->collision_array.size()) {
      where.fail(e, "link " + quoted(link.name) + ": urdfdom read " +
                        std::to_string(ulink->collision_array.size()) + " of " +
                        std::to_string(collision_xml.size()) + " <collision> elements");
    }
    for (std::size_t i = 0; i < collision_xml.size(); ++i) {
      const urdf::Collision& c = *ulink->collision_array[i];
      link.ext.collision.push_back(
          read_geometry(where, link.name, *c.geometry, c.name, collision_xml[i], source, options));
    }
    if (defaulted)
      link.ext.inertial = default_inertial(!link.ext.collision.empty() ? link.ext.collision : link.ext.visual, options);
  }
}

// The joints must form a tree before urdfdom sees them: urdfdom 3 links its parsed objects by
// shared pointers, and a link that is its own ancestor (a loop of joints) makes a cycle that is
// never freed, whether the parse then fails or not (found by tests/fuzz/fuzz_urdf: every such
// file leaked its whole model). A link with two parent joints is refused here too, with both named.
void check_joint_tree(const TiXmlElement* robot, const Where& where) {
  std::map<std::string, std::pair<std::string, const TiXmlElement*>> parent_of;  // child -> (parent, joint)
  for (const TiXmlElement* j : children(robot, "joint")) {
    const std::string child = attribute(j->FirstChildElement("child"), "link");
    const std::string parent = attribute(j->FirstChildElement("parent"), "link");
    if (child.empty() || parent.empty()) continue;  // urdfdom names what is missing
    auto [it, fresh] = parent_of.emplace(child, std::make_pair(parent, j));
    if (!fresh)
      where.fail(j, "joint " + quoted(attribute(j, "name")) + ": link " + quoted(child) + " is already the child of joint " +
                        quoted(attribute(it->second.second, "name")) + " (a URDF link has one parent joint; a closed chain needs klimt YAML)");
  }
  // Walk up from each link, marking the walk; meeting the walk itself is a loop. Links already
  // walked are not walked again, so this is linear in the number of joints.
  std::map<std::string, int> state;  // 1: on the current walk, 2: leads to a root
  for (const auto& [start, unused] : parent_of) {
    std::vector<std::string> walk;
    std::string link = start;
    while (true) {
      int& st = state[link];
      if (st == 2) break;
      if (st == 1) {
        std::string path = link;
        for (auto w = walk.rbegin(); w != walk.rend() && *w != link; ++w) path += " -> " + *w;
        path += " -> " + link;  // parent to child
        const TiXmlElement* j = parent_of.at(walk.back()).second;
        where.fail(j, "joint " + quoted(attribute(j, "name")) + " closes a loop of joints (" + path + "): a URDF robot is a tree");
      }
      st = 1;
      walk.push_back(link);
      auto it = parent_of.find(link);
      if (it == parent_of.end()) break;
      link = it->second.first;
    }
    for (const std::string& w : walk) state[w] = 2;
  }
}

}  // namespace

Chain read_urdf(const std::string& text, const std::string& source, const LoadOptions& options) {
  UrdfReading r;
  r.where.label = source.empty() ? std::string("<string>") : source;
  check_text(text, r.where);
  check_depth(text, r.where);
  TiXmlDocument doc;
  parse_xml(doc, text, r.where);
  r.robot = doc.FirstChildElement("robot");
  if (r.robot == nullptr) throw Error(r.where.label + ": invalid URDF: no <robot> element");
  check_joint_tree(r.robot, r.where);
  r.model = parse_with_urdfdom(text, r.where);
  r.chain.name = r.model->getName();
  r.chain.source = source;

  read_links(r);
  read_joints(r);
  apply_mimics(r);
  // The root: the one link urdfdom found without a parent, in the global frame (identity attribute).
  const std::string root = r.model->getRoot()->name;
  Base base;
  base.name = root;
  base.line = r.link(root).line;
  r.chain.bases.push_back(std::move(base));
  read_link_extensions(r, root, source, options);
  return std::move(r.chain);
}

}  // namespace klimt
