// klimt YAML robot files: the writer (the reader is yaml_robot_read.cpp). The schema mirrors the
// paper's chain structure; it is documented in README.md.
#include <yaml-cpp/yaml.h>

#include "io/mesh_paths.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"

namespace klimt {
namespace {

void emit_num(YAML::Emitter& e, double v) { e << format_number(v); }

void emit_vec(YAML::Emitter& e, const Eigen::Vector3d& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (int i = 0; i < 3; ++i) emit_num(e, v[i]);
  e << YAML::EndSeq;
}

void emit_origin(YAML::Emitter& e, const Origin& o) {
  e << YAML::Key << "origin" << YAML::Value << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "xyz" << YAML::Value;
  emit_vec(e, o.xyz);
  if (!o.rpy.isZero(0)) {
    e << YAML::Key << "rpy" << YAML::Value;
    emit_vec(e, o.rpy);
  }
  e << YAML::EndMap;
}

void emit_step(YAML::Emitter& e, const Attribute::Step& s) {
  if (!s.is_dh) {
    emit_origin(e, s.origin);
    return;
  }
  e << YAML::Key << "dh" << YAML::Value << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "a" << YAML::Value;
  emit_num(e, s.dh.a);
  e << YAML::Key << "alpha" << YAML::Value;
  emit_num(e, s.dh.alpha);
  e << YAML::Key << "d" << YAML::Value;
  emit_num(e, s.dh.d);
  e << YAML::Key << "theta" << YAML::Value;
  emit_num(e, s.dh.theta);
  e << YAML::EndMap;
  e << YAML::Key << "convention" << YAML::Value << to_string(s.dh.convention);
}

// Writes the attribute's keys into the current map.
void emit_attribute(YAML::Emitter& e, const Attribute& a) {
  if (a.steps.empty()) {
    emit_origin(e, Origin{});
  } else if (a.steps.size() == 1) {
    emit_step(e, a.steps[0]);
  } else {
    e << YAML::Key << "steps" << YAML::Value << YAML::BeginSeq;
    for (const Attribute::Step& s : a.steps) {
      e << YAML::Flow << YAML::BeginMap;
      emit_step(e, s);
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
}

void emit_geometry(YAML::Emitter& e, const Geometry& g, const std::string& out_dir) {
  e << YAML::Flow << YAML::BeginMap;
  switch (g.kind) {
    case Geometry::Kind::Box:
      e << YAML::Key << "box" << YAML::Value;
      emit_vec(e, g.size);
      break;
    case Geometry::Kind::Sphere:
      e << YAML::Key << "sphere" << YAML::Value << YAML::BeginMap << YAML::Key << "radius" << YAML::Value;
      emit_num(e, g.radius);
      e << YAML::EndMap;
      break;
    case Geometry::Kind::Cylinder:
    case Geometry::Kind::Capsule:
      e << YAML::Key << (g.kind == Geometry::Kind::Cylinder ? "cylinder" : "capsule") << YAML::Value
        << YAML::BeginMap << YAML::Key << "radius" << YAML::Value;
      emit_num(e, g.radius);
      e << YAML::Key << "length" << YAML::Value;
      emit_num(e, g.length);
      e << YAML::EndMap;
      break;
    case Geometry::Kind::Mesh:
      e << YAML::Key << "mesh" << YAML::Value << YAML::BeginMap << YAML::Key << "file" << YAML::Value
        << detail::mesh_reference(g, out_dir);
      if (g.scale != Eigen::Vector3d::Ones()) {
        e << YAML::Key << "scale" << YAML::Value;
        emit_vec(e, g.scale);
      }
      e << YAML::EndMap;
      break;
  }
  if (!g.origin.xyz.isZero(0) || !g.origin.rpy.isZero(0)) emit_origin(e, g.origin);
  if (g.color) {
    e << YAML::Key << "color" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 4; ++i) emit_num(e, (*g.color)[i]);
    e << YAML::EndSeq;
  }
  if (!g.material.empty()) e << YAML::Key << "material" << YAML::Value << g.material;
  if (!g.name.empty()) e << YAML::Key << "name" << YAML::Value << g.name;
  e << YAML::EndMap;
}

void emit_link(YAML::Emitter& e, const Link& l, const std::string& out_dir) {
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << l.name;
  e << YAML::Key << "joint" << YAML::Value << YAML::Flow << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << to_string(l.joint.type);
  if (l.joint.type != JointType::Fixed && l.joint.type != JointType::Floating) {
    e << YAML::Key << "axis" << YAML::Value;
    emit_vec(e, l.joint.axis);
  }
  if (!l.joint.name.empty()) e << YAML::Key << "name" << YAML::Value << l.joint.name;
  if (l.joint.elastic) {
    e << YAML::Key << "elastic" << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "stiffness" << YAML::Value;
    emit_num(e, l.joint.elastic->stiffness);
    e << YAML::Key << "damping" << YAML::Value;
    emit_num(e, l.joint.elastic->damping);
    e << YAML::Key << "motor_inertia" << YAML::Value;
    emit_num(e, l.joint.elastic->motor_inertia);
    e << YAML::EndMap;
  }
  if (const JointDynamics& d = l.joint.dynamics; !d.empty()) {
    e << YAML::Key << "dynamics" << YAML::Value << YAML::Flow << YAML::BeginMap;
    const std::pair<const char*, double> values[] = {{"damping", d.damping}, {"friction", d.friction}, {"armature", d.armature}};
    for (const auto& [key, value] : values) {
      if (value == 0) continue;
      e << YAML::Key << key << YAML::Value;
      emit_num(e, value);
    }
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  if (l.value != 0) {
    e << YAML::Key << "value" << YAML::Value;
    emit_num(e, l.value);
  }
  if (!l.depends.empty()) {
    e << YAML::Key << "depends" << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "on" << YAML::Value << YAML::Flow << l.depends.on;
    if (l.depends.is_linear_form()) {
      e << YAML::Key << "multiplier" << YAML::Value;
      emit_num(e, l.depends.multiplier);
      e << YAML::Key << "offset" << YAML::Value;
      emit_num(e, l.depends.offset);
    } else {
      e << YAML::Key << "fn" << YAML::Value << YAML::DoubleQuoted << l.depends.fn;
    }
    e << YAML::EndMap;
  }
  const Limits& lim = l.ext.limits;
  if (lim.lower || lim.upper || lim.velocity || lim.acceleration || lim.jerk || lim.effort) {
    e << YAML::Key << "limits" << YAML::Value << YAML::Flow << YAML::BeginMap;
    auto opt = [&](const char* k, const std::optional<double>& v) {
      if (!v) return;
      e << YAML::Key << k << YAML::Value;
      emit_num(e, *v);
    };
    opt("lower", lim.lower);
    opt("upper", lim.upper);
    opt("velocity", lim.velocity);
    opt("acceleration", lim.acceleration);
    opt("jerk", lim.jerk);
    opt("effort", lim.effort);
    e << YAML::EndMap;
  }
  if (l.ext.inertial) {
    const Inertial& in = *l.ext.inertial;
    e << YAML::Key << "inertial" << YAML::Value << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "mass" << YAML::Value;
    emit_num(e, in.mass);
    e << YAML::Key << "com" << YAML::Value;
    emit_vec(e, in.origin.xyz);
    if (!in.origin.rpy.isZero(0)) {
      e << YAML::Key << "rpy" << YAML::Value;
      emit_vec(e, in.origin.rpy);
    }
    e << YAML::Key << "inertia" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double v : in.inertia) emit_num(e, v);
    e << YAML::EndSeq << YAML::EndMap;
  }
  for (const char* kind : {"visual", "collision"}) {
    const auto& list = std::string(kind) == "visual" ? l.ext.visual : l.ext.collision;
    if (list.empty()) continue;
    e << YAML::Key << kind << YAML::Value << YAML::BeginSeq;
    for (const Geometry& g : list) emit_geometry(e, g, out_dir);
    e << YAML::EndSeq;
  }
  if (!l.ext.extras.empty()) {
    e << YAML::Key << "extras" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : l.ext.extras) e << YAML::Key << k << YAML::Value << v;
    e << YAML::EndMap;
  }
  if (!l.successors.empty()) {
    e << YAML::Key << "successors" << YAML::Value << YAML::BeginSeq;
    for (const Successor& s : l.successors) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << s.name;
      emit_attribute(e, s.attribute);
      if (s.closure != "point") e << YAML::Key << "closure" << YAML::Value << s.closure;
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
}

void emit_base(YAML::Emitter& e, const Base& b) {
  e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << b.name;
  emit_attribute(e, b.attribute);
  e << YAML::EndMap;
}

}  // namespace

void emit_datasheet(YAML::Emitter& e, const Datasheet& d) {
  e << YAML::Key << "datasheet" << YAML::Value << YAML::BeginMap;
  auto text = [&](const char* k, const std::string& v) {
    if (!v.empty()) e << YAML::Key << k << YAML::Value << v;
  };
  auto num = [&](const char* k, const std::optional<double>& v) {
    if (!v) return;
    e << YAML::Key << k << YAML::Value;
    emit_num(e, *v);
  };
  text("maker", d.maker);
  text("model", d.model);
  text("kind", d.kind);
  text("type", d.type);
  num("payload", d.payload);
  num("reach", d.reach);
  num("mass", d.mass);
  num("repeatability", d.repeatability);
  num("stroke", d.stroke);
  if (d.grip_force_min && d.grip_force_max && *d.grip_force_min != *d.grip_force_max) {
    e << YAML::Key << "grip_force" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    emit_num(e, *d.grip_force_min);
    emit_num(e, *d.grip_force_max);
    e << YAML::EndSeq;
  } else {
    num("grip_force", d.grip_force_max);
  }
  text("reach_point", d.reach_point);
  text("reach_from", d.reach_from);
  e << YAML::Key << "sources" << YAML::Value << YAML::BeginSeq;
  for (const std::string& s : d.sources) e << s;
  e << YAML::EndSeq;
  text("notes", d.notes);
  e << YAML::EndMap;
}

std::string write_yaml_robot(const Chain& chain, const std::string& out_dir) {
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << chain.name;
  if (chain.datasheet) emit_datasheet(e, *chain.datasheet);
  // The reader sets the switch for the whole robot; a chain whose meshes are hulls says so.
  bool hull = false;
  for (const Link& l : chain.links)
    for (const auto* list : {&l.ext.visual, &l.ext.collision})
      for (const Geometry& g : *list) hull = hull || (g.kind == Geometry::Kind::Mesh && g.collider == MeshCollider::Hull);
  bool ignores = false;
  for (const Link& l : chain.links) ignores = ignores || !l.ext.collision_ignore.empty();
  if (hull || ignores) {
    e << YAML::Key << "collision" << YAML::Value << YAML::Flow << YAML::BeginMap;
    if (hull) e << YAML::Key << "decompose" << YAML::Value << "hull";
    if (ignores) {
      e << YAML::Key << "ignore" << YAML::Value << YAML::BeginSeq;
      for (const Link& l : chain.links)
        for (const std::string& other : l.ext.collision_ignore) e << YAML::Flow << YAML::BeginSeq << l.name << other << YAML::EndSeq;
      e << YAML::EndSeq;
    }
    e << YAML::EndMap;
  }
  e << YAML::Key << "links" << YAML::Value << YAML::BeginSeq;
  for (const Link& l : chain.links) emit_link(e, l, out_dir);
  e << YAML::EndSeq;
  if (!chain.end_effectors.empty()) {
    e << YAML::Key << "end_effectors" << YAML::Value << YAML::BeginSeq;
    for (const EndEffector& ee : chain.end_effectors)
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "name" << YAML::Value << ee.name << YAML::Key
        << "kind" << YAML::Value << to_string(ee.kind) << YAML::EndMap;
    e << YAML::EndSeq;
  }
  e << YAML::Key << "bases" << YAML::Value << YAML::BeginSeq;
  for (const Base& b : chain.bases) emit_base(e, b);
  e << YAML::EndSeq;
  if (!chain.mounts.empty()) {
    e << YAML::Key << "mounts" << YAML::Value << YAML::BeginSeq;
    for (const MountRecord& r : chain.mounts) {
      e << YAML::BeginMap;
      e << YAML::Key << "guest" << YAML::Value << r.guest;
      if (!r.host_link.empty()) e << YAML::Key << "host_link" << YAML::Value << r.host_link;
      e << YAML::Key << "rtcp" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "name"
        << YAML::Value << r.rtcp.name;
      emit_attribute(e, r.rtcp_attribute);
      e << YAML::EndMap;
      e << YAML::Key << "guest_bases" << YAML::Value << YAML::BeginSeq;
      for (const Base& b : r.guest_bases) emit_base(e, b);
      e << YAML::EndSeq;
      if (!r.renamed.empty()) {
        e << YAML::Key << "renamed" << YAML::Value << YAML::BeginMap;
        for (const auto& [k, v] : r.renamed) e << YAML::Key << k << YAML::Value << v;
        e << YAML::EndMap;
      }
      e << YAML::Key << "links" << YAML::Value << YAML::Flow << r.links;
      e << YAML::Key << "end_effectors" << YAML::Value << YAML::Flow << r.end_effectors;
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

}  // namespace klimt
