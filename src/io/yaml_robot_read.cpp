// klimt YAML robot files: the reader (strict: unknown keys are errors with their line); the writer
// is yaml_robot_write.cpp.
// The schema mirrors the paper's chain structure; it is documented in README.md.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <set>

#include "io/yaml_util.hpp"
#include "io/mesh_file.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;

class Reader {
 public:
  Reader(std::string source, LoadOptions options) : source_(std::move(source)), options_(std::move(options)) {}

  Chain read(const std::string& text) {
    const YAML::Node root = detail::load_yaml(text, source_);
    if (!root.IsMap()) fail(root, "expected a robot description (a map with name, links, bases, ...)");
    keys(root, "robot", {"name", "links", "bases", "end_effectors", "dh_table", "mounts", "datasheet", "collision"});
    Chain c;
    c.source = source_;
    c.name = root["name"] ? str(root["name"], "robot", "name") : fs::path(source_).stem().string();
    if (root["dh_table"]) {
      if (root["links"] || root["bases"])
        fail(root["dh_table"], "dh_table cannot be combined with links or bases");
      read_dh_table(root["dh_table"], c);
    } else {
      for (const YAML::Node& n : seq(root["links"], "robot", "links")) c.links.push_back(read_link(n));
      for (const YAML::Node& n : seq(root["bases"], "robot", "bases")) c.bases.push_back(read_base(n));
    }
    for (const YAML::Node& n : seq(root["end_effectors"], "robot", "end_effectors"))
      c.end_effectors.push_back(read_end_effector(n));
    for (const YAML::Node& n : seq(root["mounts"], "robot", "mounts")) c.mounts.push_back(read_mount(n));
    if (root["datasheet"]) c.datasheet = read_datasheet(root["datasheet"], c);
    if (root["collision"]) collision(root["collision"], c);
    return c;
  }

 private:
  std::string source_;
  LoadOptions options_;

  static std::string without_prefix(const std::string& s, const std::string& prefix) {
    return s.rfind(prefix, 0) == 0 ? s.substr(prefix.size()) : s;
  }

  static int line(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const {
    throw Error(detail::yaml_where(source_, n) + ": " + what);
  }

  void keys(const YAML::Node& n, const std::string& ctx, std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) fail(n, ctx + ": expected a map");
    if (const auto unknown = detail::unknown_key(n, allowed)) fail(unknown->first, ctx + ": " + unknown->second);
  }

  std::vector<YAML::Node> seq(const YAML::Node& n, const std::string& ctx, const std::string& key) const {
    std::vector<YAML::Node> out;
    if (!n || n.IsNull()) return out;
    if (!n.IsSequence()) fail(n, ctx + ": '" + key + "' must be a list");
    for (const auto& e : n) out.push_back(e);
    return out;
  }

  std::string str(const YAML::Node& n, const std::string& ctx, const std::string& key) const {
    if (!n.IsScalar()) fail(n, ctx + ": '" + key + "' must be a text value");
    return n.Scalar();
  }

  // klimt's number grammar (yaml_util.hpp); infinities pass (limits), compile() refuses NaN.
  double num(const YAML::Node& n, const std::string& ctx, const std::string& key) const {
    return detail::yaml_number(n, source_, ctx + ": '" + key + "'", detail::Finite::NotRequired);
  }

  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& ctx, const std::string& key) const {
    if (!n.IsSequence() || n.size() != 3) fail(n, ctx + ": '" + key + "' must be a list of 3 numbers");
    return {num(n[0], ctx, key), num(n[1], ctx, key), num(n[2], ctx, key)};
  }

  Origin origin(const YAML::Node& n, const std::string& ctx) const {
    keys(n, ctx + " origin", {"xyz", "rpy"});
    Origin o;
    if (n["xyz"]) o.xyz = vec3(n["xyz"], ctx, "xyz");
    if (n["rpy"]) o.rpy = vec3(n["rpy"], ctx, "rpy");
    return o;
  }

  // The DH row `n`; its convention is the key 'convention' of `owner`, the map that holds it.
  DhRow dh(const YAML::Node& n, const YAML::Node& owner, const std::string& ctx) const {
    keys(n, ctx + " dh", {"a", "alpha", "d", "theta"});
    DhRow r;
    if (n["a"]) r.a = num(n["a"], ctx, "a");
    if (n["alpha"]) r.alpha = num(n["alpha"], ctx, "alpha");
    if (n["d"]) r.d = num(n["d"], ctx, "d");
    if (n["theta"]) r.theta = num(n["theta"], ctx, "theta");
    r.convention = dh_convention(owner, ctx);
    return r;
  }

  // The key 'convention' of map `owner`; a missing one is reported at `owner`.
  DhConvention dh_convention(const YAML::Node& owner, const std::string& ctx) const {
    const YAML::Node& n = owner["convention"];
    if (!n) fail(owner, ctx + ": a DH attribute needs 'convention: standard' or 'convention: modified'");
    const std::string s = str(n, ctx, "convention");
    if (s == "standard") return DhConvention::Standard;
    if (s == "modified") return DhConvention::Modified;
    fail(n, ctx + ": convention '" + s + "' (expected standard or modified)");
  }

  // A joint type by name, an unknown one reported at its line (str() reports its own).
  JointType joint_type(const YAML::Node& n, const std::string& ctx) const {
    const std::string name = str(n, ctx, "type");
    try {
      return joint_type_from_string(name, ctx);
    } catch (const Error& e) {
      fail(n, e.what());
    }
  }

  // An attribute inside a map that may hold origin, dh + convention, or steps.
  Attribute attribute(const YAML::Node& n, const std::string& ctx) const {
    const int forms = (n["origin"] ? 1 : 0) + (n["dh"] ? 1 : 0) + (n["steps"] ? 1 : 0);
    if (forms > 1) fail(n, ctx + ": give one of origin, dh or steps");
    if (n["origin"]) return Attribute::from_origin(origin(n["origin"], ctx));
    if (n["dh"]) return Attribute::from_dh(dh(n["dh"], n, ctx));
    if (n["convention"]) fail(n["convention"], ctx + ": 'convention' without 'dh'");
    Attribute a;
    for (const YAML::Node& s : seq(n["steps"], ctx, "steps")) {
      keys(s, ctx + " step", {"origin", "dh", "convention"});
      Attribute one = attribute(s, ctx);
      a.steps.insert(a.steps.end(), one.steps.begin(), one.steps.end());
    }
    return a;
  }

  // collision: {decompose: auto | hull, ignore: [[LINK, LINK], ...]}: how the simulator makes
  // colliders of the robot's meshes, and the pairs of its links self-collision leaves out.
  void collision(const YAML::Node& n, Chain& c) const {
    keys(n, "collision", {"decompose", "ignore"});
    if (!n["decompose"] && !n["ignore"]) fail(n, "collision: needs 'decompose: auto|hull' or 'ignore: [[LINK, LINK], ...]'");
    if (n["decompose"]) {
      const std::string v = str(n["decompose"], "collision", "decompose");
      if (v != "auto" && v != "hull") fail(n["decompose"], "collision: decompose '" + v + "' (expected auto or hull)");
      set_mesh_collider(c, v == "auto" ? MeshCollider::Auto : MeshCollider::Hull);
    }
    for (const YAML::Node& pair : seq(n["ignore"], "collision", "ignore")) {
      if (!pair.IsSequence() || pair.size() != 2) fail(pair, "collision: ignore: expected a pair of link names [LINK, LINK]");
      const std::string a = str(pair[0], "collision", "ignore"), b = str(pair[1], "collision", "ignore");
      for (const YAML::Node& name : {pair[0], pair[1]})
        if (!c.find_link(name.as<std::string>())) fail(name, "collision: ignore: no link '" + name.as<std::string>() + "'");
      if (a == b) fail(pair, "collision: ignore: a link paired with itself ('" + a + "')");
      c.find_link(a)->ext.collision_ignore.push_back(b);
    }
  }

  Limits limits(const YAML::Node& n, const std::string& ctx) const {
    keys(n, ctx + " limits", {"lower", "upper", "velocity", "acceleration", "jerk", "effort"});
    Limits l;
    auto opt = [&](const char* k, std::optional<double>& v) {
      if (n[k]) v = num(n[k], ctx, k);
    };
    opt("lower", l.lower);
    opt("upper", l.upper);
    opt("velocity", l.velocity);
    opt("acceleration", l.acceleration);
    opt("jerk", l.jerk);
    opt("effort", l.effort);
    return l;
  }

  // Checked for its values by compile(), like every other number of the chain.
  Elastic elastic(const YAML::Node& n, const std::string& ctx) const {
    keys(n, ctx + " elastic", {"stiffness", "damping", "motor_inertia"});
    if (!n["stiffness"] || !n["motor_inertia"]) fail(n, ctx + ": elastic needs 'stiffness' and 'motor_inertia'");
    Elastic e;
    e.stiffness = num(n["stiffness"], ctx, "stiffness");
    e.motor_inertia = num(n["motor_inertia"], ctx, "motor_inertia");
    if (n["damping"]) e.damping = num(n["damping"], ctx, "damping");
    return e;
  }

  // damping, friction, and the armature either as itself or as gear_ratio and rotor_inertia
  // (armature = gear_ratio^2 rotor_inertia); values checked by compile().
  JointDynamics joint_dynamics(const YAML::Node& n, const std::string& ctx) const {
    keys(n, ctx + " dynamics", {"damping", "friction", "armature", "gear_ratio", "rotor_inertia"});
    JointDynamics d;
    if (n["damping"]) d.damping = num(n["damping"], ctx, "damping");
    if (n["friction"]) d.friction = num(n["friction"], ctx, "friction");
    if (n["armature"]) d.armature = num(n["armature"], ctx, "armature");
    if (n["gear_ratio"] || n["rotor_inertia"]) {
      if (n["armature"]) fail(n, ctx + ": dynamics: give 'armature' or 'gear_ratio' with 'rotor_inertia', not both");
      if (!n["gear_ratio"] || !n["rotor_inertia"])
        fail(n, ctx + ": dynamics: 'gear_ratio' and 'rotor_inertia' go together (armature = gear_ratio^2 * rotor_inertia)");
      const double ratio = num(n["gear_ratio"], ctx, "gear_ratio");
      const double rotor = num(n["rotor_inertia"], ctx, "rotor_inertia");
      if (!std::isfinite(ratio) || ratio == 0) fail(n["gear_ratio"], ctx + ": dynamics: gear_ratio is " + format_number(ratio) + " (must be finite and not 0)");
      if (!(rotor >= 0) || !std::isfinite(rotor))
        fail(n["rotor_inertia"], ctx + ": dynamics: rotor_inertia is " + format_number(rotor) + " (must be finite and not negative)");
      d.armature = ratio * ratio * rotor;
    }
    return d;
  }

  Inertial inertial(const YAML::Node& n, const std::string& ctx) const {
    keys(n, ctx + " inertial", {"mass", "com", "rpy", "inertia"});
    Inertial in;
    if (!n["mass"]) fail(n, ctx + ": inertial needs 'mass'");
    in.mass = num(n["mass"], ctx, "mass");
    if (n["com"]) in.origin.xyz = vec3(n["com"], ctx, "com");
    if (n["rpy"]) in.origin.rpy = vec3(n["rpy"], ctx, "rpy");
    if (n["inertia"]) {
      const YAML::Node& I = n["inertia"];
      if (!I.IsSequence() || I.size() != 6)
        fail(I, ctx + ": 'inertia' must be 6 numbers: ixx iyy izz ixy ixz iyz");
      for (int i = 0; i < 6; ++i) in.inertia[i] = num(I[i], ctx, "inertia");
    }
    return in;
  }

  Geometry geometry(const YAML::Node& n, const std::string& ctx) const {
    keys(n, ctx + " geometry", {"box", "cylinder", "sphere", "capsule", "mesh", "cad", "node", "scale", "origin", "color", "material", "name"});
    Geometry g;
    int shapes = 0;
    if (n["box"]) {
      ++shapes;
      g.kind = Geometry::Kind::Box;
      g.size = vec3(n["box"], ctx, "box");
    }
    auto round = [&](const char* key, Geometry::Kind kind, bool has_length) {
      if (!n[key]) return;
      ++shapes;
      g.kind = kind;
      const YAML::Node& s = n[key];
      if (s.IsScalar() && !has_length) {
        g.radius = num(s, ctx, key);
        return;
      }
      if (has_length) keys(s, ctx + " " + key, {"radius", "length"});
      else keys(s, ctx + " " + key, {"radius"});
      if (!s["radius"]) fail(s, ctx + ": " + key + " needs 'radius'");
      g.radius = num(s["radius"], ctx, "radius");
      if (has_length) {
        if (!s["length"]) fail(s, ctx + ": " + key + " needs 'length'");
        g.length = num(s["length"], ctx, "length");
      }
    };
    round("cylinder", Geometry::Kind::Cylinder, true);
    round("sphere", Geometry::Kind::Sphere, false);
    round("capsule", Geometry::Kind::Capsule, true);
    if (n["mesh"]) {
      ++shapes;
      g.kind = Geometry::Kind::Mesh;
      const YAML::Node& m = n["mesh"];
      if (m.IsScalar()) {
        g.mesh_uri = m.Scalar();
      } else {
        keys(m, ctx + " mesh", {"file", "scale"});
        if (!m["file"]) fail(m, ctx + ": mesh needs 'file'");
        g.mesh_uri = str(m["file"], ctx, "file");
        if (m["scale"]) g.scale = vec3(m["scale"], ctx, "scale");
      }
      try {
        g.mesh_path = resolve_resource(g.mesh_uri, source_, options_, ctx);
      } catch (const Error& e) {
        // resolve_resource names the file; the message gets the mesh's line instead.
        if (options_.check_meshes) fail(m, without_prefix(e.what(), source_ + ": "));
      }
    }
    // A node of a CAD scene graph (issue 12): {cad: parts.wrl, node: UPPER_ARM}, its geometry in
    // the node's own frame, placed by `origin` (the mesh reference parts.wrl#UPPER_ARM).
    if (n["cad"]) {
      ++shapes;
      g.kind = Geometry::Kind::Mesh;
      const std::string file = str(n["cad"], ctx, "cad");
      if (!io::is_scene_graph_file(file))
        fail(n["cad"], ctx + ": cad '" + file + "' is not a VRML or Inventor file (.wrl, .wrz, .vrml, .iv)");
      if (!n["node"]) fail(n, ctx + ": cad needs 'node' (the DEF name of the part)");
      g.mesh_uri = file + "#" + str(n["node"], ctx, "node");
      if (n["scale"]) g.scale = vec3(n["scale"], ctx, "scale");
      try {
        g.mesh_path = resolve_resource(g.mesh_uri, source_, options_, ctx);
      } catch (const Error& e) {
        if (options_.check_meshes) fail(n["cad"], without_prefix(e.what(), source_ + ": "));
      }
    } else if (n["node"] || n["scale"]) {
      fail(n, ctx + ": 'node' and 'scale' belong to a cad geometry ({cad: FILE, node: NAME})");
    }
    if (shapes != 1) fail(n, ctx + ": a geometry needs exactly one of box, cylinder, sphere, capsule, mesh, cad");
    if (n["origin"]) g.origin = origin(n["origin"], ctx);
    if (n["color"]) {
      const YAML::Node& c = n["color"];
      if (!c.IsSequence() || (c.size() != 3 && c.size() != 4)) fail(c, ctx + ": 'color' must be [r, g, b] or [r, g, b, a]");
      Eigen::Vector4d rgba(1, 1, 1, 1);
      for (size_t i = 0; i < c.size(); ++i) rgba[static_cast<int>(i)] = num(c[i], ctx, "color");
      g.color = rgba;
    }
    if (n["material"]) g.material = str(n["material"], ctx, "material");
    if (n["name"]) g.name = str(n["name"], ctx, "name");
    return g;
  }

  Link read_link(const YAML::Node& n) {
    if (!n.IsMap() || !n["name"]) fail(n, "link: needs a 'name'");
    Link l;
    l.line = line(n);
    l.name = str(n["name"], "link", "name");
    const std::string ctx = "link '" + l.name + "'";
    keys(n, ctx, {"name", "joint", "value", "depends", "limits", "inertial", "visual", "collision", "extras", "successors"});
    if (n["joint"]) {
      const YAML::Node& j = n["joint"];
      keys(j, ctx + " joint", {"type", "axis", "name", "elastic", "dynamics"});
      if (!j["type"]) fail(j, ctx + ": joint needs a 'type'");
      l.joint.type = joint_type(j["type"], ctx);
      if (j["axis"]) l.joint.axis = vec3(j["axis"], ctx, "axis");
      if (j["name"]) l.joint.name = str(j["name"], ctx, "joint name");
      if (j["elastic"]) l.joint.elastic = elastic(j["elastic"], ctx);
      if (j["dynamics"]) l.joint.dynamics = joint_dynamics(j["dynamics"], ctx);
    }
    if (n["value"]) l.value = num(n["value"], ctx, "value");
    if (n["depends"]) {
      const YAML::Node& d = n["depends"];
      keys(d, ctx + " depends", {"on", "fn", "multiplier", "offset"});
      if (!d["on"]) fail(d, ctx + ": depends needs 'on' (the links it depends on)");
      if (d["on"].IsScalar()) {
        l.depends.on.push_back(d["on"].Scalar());
      } else {
        for (const YAML::Node& o : seq(d["on"], ctx, "on")) l.depends.on.push_back(str(o, ctx, "on"));
      }
      if (l.depends.on.empty()) fail(d, ctx + ": depends: 'on' is empty");
      if (d["fn"] && (d["multiplier"] || d["offset"]))
        fail(d, ctx + ": depends: give either 'fn' or 'multiplier'/'offset'");
      if (d["fn"]) {
        l.depends.fn = str(d["fn"], ctx, "fn");
        if (l.depends.fn.empty()) fail(d["fn"], ctx + ": depends: 'fn' is empty");
      }
      if (d["multiplier"]) l.depends.multiplier = num(d["multiplier"], ctx, "multiplier");
      if (d["offset"]) l.depends.offset = num(d["offset"], ctx, "offset");
    }
    if (n["limits"]) l.ext.limits = limits(n["limits"], ctx);
    if (n["inertial"]) l.ext.inertial = inertial(n["inertial"], ctx);
    for (const YAML::Node& g : seq(n["visual"], ctx, "visual")) l.ext.visual.push_back(geometry(g, ctx));
    for (const YAML::Node& g : seq(n["collision"], ctx, "collision")) l.ext.collision.push_back(geometry(g, ctx));
    if (n["extras"]) {
      if (!n["extras"].IsMap()) fail(n["extras"], ctx + ": 'extras' must be a map");
      for (const auto& kv : n["extras"]) {
        YAML::Emitter e;
        e << kv.second;
        l.ext.extras[str(kv.first, ctx, "extras key")] = kv.second.IsScalar() ? kv.second.Scalar() : e.c_str();
      }
    }
    for (const YAML::Node& s : seq(n["successors"], ctx, "successors")) {
      if (!s.IsMap() || !s["name"]) fail(s, ctx + ": a successor needs a 'name'");
      keys(s, ctx + " successor", {"name", "origin", "dh", "convention", "steps", "closure"});
      Successor succ;
      succ.line = line(s);
      succ.name = str(s["name"], ctx, "successor name");
      succ.attribute = attribute(s, ctx + " successor '" + succ.name + "'");
      if (s["closure"]) succ.closure = str(s["closure"], ctx, "closure");
      l.successors.push_back(succ);
    }
    return l;
  }

  Base read_base(const YAML::Node& n) const {
    if (!n.IsMap() || !n["name"]) fail(n, "base: needs a 'name' (the link or end effector it carries)");
    Base b;
    b.line = line(n);
    b.name = str(n["name"], "base", "name");
    keys(n, "base '" + b.name + "'", {"name", "origin", "dh", "convention", "steps"});
    b.attribute = attribute(n, "base '" + b.name + "'");
    return b;
  }

  EndEffector read_end_effector(const YAML::Node& n) const {
    if (!n.IsMap() || !n["name"]) fail(n, "end effector: needs a 'name'");
    EndEffector e;
    e.line = line(n);
    e.name = str(n["name"], "end effector", "name");
    const std::string ctx = "end effector '" + e.name + "'";
    keys(n, ctx, {"name", "kind"});
    if (!n["kind"]) fail(n, ctx + ": needs 'kind: RTCP' or 'kind: VTCP'");
    const std::string k = str(n["kind"], ctx, "kind");
    if (k == "RTCP") e.kind = EndEffectorKind::RTCP;
    else if (k == "VTCP") e.kind = EndEffectorKind::VTCP;
    else fail(n["kind"], ctx + ": kind '" + k + "' (expected RTCP or VTCP)");
    return e;
  }

  MountRecord read_mount(const YAML::Node& n) const {
    keys(n, "mount", {"guest", "host_link", "rtcp", "guest_bases", "renamed", "links", "end_effectors"});
    MountRecord r;
    if (!n["guest"] || !n["rtcp"]) fail(n, "mount: needs 'guest' and 'rtcp'");
    r.guest = str(n["guest"], "mount", "guest");
    const std::string ctx = "mount '" + r.guest + "'";
    if (n["host_link"]) r.host_link = str(n["host_link"], ctx, "host_link");
    const YAML::Node& rt = n["rtcp"];
    keys(rt, ctx + " rtcp", {"name", "origin", "dh", "convention", "steps"});
    if (!rt["name"]) fail(rt, ctx + ": rtcp needs a 'name'");
    r.rtcp.name = str(rt["name"], ctx, "rtcp name");
    r.rtcp.kind = EndEffectorKind::RTCP;
    r.rtcp_attribute = attribute(rt, ctx + " rtcp");
    for (const YAML::Node& b : seq(n["guest_bases"], ctx, "guest_bases")) r.guest_bases.push_back(read_base(b));
    if (n["renamed"]) {
      if (!n["renamed"].IsMap()) fail(n["renamed"], ctx + ": 'renamed' must be a map new: old");
      for (const auto& kv : n["renamed"]) r.renamed[str(kv.first, ctx, "renamed")] = str(kv.second, ctx, "renamed");
    }
    for (const YAML::Node& x : seq(n["links"], ctx, "links")) r.links.push_back(str(x, ctx, "links"));
    for (const YAML::Node& x : seq(n["end_effectors"], ctx, "end_effectors"))
      r.end_effectors.push_back(str(x, ctx, "end_effectors"));
    return r;
  }

  // The maker's published data. Numbers must be finite and positive (payload, reach, mass, ...):
  // a catalogue that is filtered by them must not hold a NaN or a negative reach. Frame names
  // are checked against the chain here, since compile() does not look at the datasheet.
  Datasheet read_datasheet(const YAML::Node& n, const Chain& c) const {
    const std::string ctx = "datasheet";
    keys(n, ctx, {"maker", "model", "kind", "type", "payload", "reach", "mass", "repeatability", "stroke",
                  "grip_force", "reach_point", "reach_from", "sources", "notes"});
    Datasheet d;
    auto text = [&](const char* k, std::string& out) {
      if (n[k]) out = str(n[k], ctx, k);
    };
    auto positive = [&](const YAML::Node& v, const char* k) {
      const double x = detail::yaml_number(v, source_, ctx + ": '" + k + "'", detail::Finite::Required);
      if (!(x > 0)) fail(v, ctx + ": '" + std::string(k) + "' is " + v.Scalar() + " (expected a positive number)");
      return x;
    };
    auto opt = [&](const char* k, std::optional<double>& out) {
      if (n[k]) out = positive(n[k], k);
    };
    text("maker", d.maker);
    text("model", d.model);
    text("type", d.type);
    text("notes", d.notes);
    if (!n["kind"]) fail(n, ctx + ": needs 'kind: arm' or 'kind: gripper'");
    text("kind", d.kind);
    if (d.kind != "arm" && d.kind != "gripper") fail(n["kind"], ctx + ": kind '" + d.kind + "' (expected arm or gripper)");
    opt("payload", d.payload);
    opt("reach", d.reach);
    opt("mass", d.mass);
    opt("repeatability", d.repeatability);
    opt("stroke", d.stroke);
    if (const YAML::Node& f = n["grip_force"]) {
      // One number, or [min, max] for grippers whose force is set between the two.
      if (f.IsSequence()) {
        if (f.size() != 2) fail(f, ctx + ": 'grip_force' must be a number or [min, max] in N");
        d.grip_force_min = positive(f[0], "grip_force");
        d.grip_force_max = positive(f[1], "grip_force");
        if (*d.grip_force_min > *d.grip_force_max)
          fail(f, ctx + ": 'grip_force' [" + f[0].Scalar() + ", " + f[1].Scalar() + "]: min above max");
      } else {
        d.grip_force_min = d.grip_force_max = positive(f, "grip_force");
      }
    }
    auto frame = [&](const char* k, std::string& out, bool axis_allowed) {
      if (!n[k]) return;
      out = str(n[k], ctx, k);
      if (axis_allowed && out == "axis1") return;
      if (!c.find_link(out) && !c.find_end_effector(out))
        fail(n[k], ctx + ": " + k + " '" + out + "' is neither a link nor an end effector of the chain" +
                       (axis_allowed ? " (nor 'axis1')" : ""));
    };
    frame("reach_point", d.reach_point, false);
    frame("reach_from", d.reach_from, true);
    if (!n["sources"]) fail(n, ctx + ": needs 'sources' (the datasheets the figures come from)");
    for (const YAML::Node& s : seq(n["sources"], ctx, "sources")) d.sources.push_back(str(s, ctx, "sources"));
    if (d.sources.empty()) fail(n["sources"], ctx + ": 'sources' is empty");
    return d;
  }

  // The DH shorthand for serial arms. Standard: link i carries joint i about z of DH frame i-1,
  // and row i is the attribute from link i to link i+1. Modified (Craig): row i is the
  // attribute into link i, whose joint moves about z of DH frame i.
  void read_dh_table(const YAML::Node& t, Chain& c) {
    keys(t, "dh_table", {"convention", "rows", "end_effector", "base"});
    const DhConvention conv = dh_convention(t, "dh_table");
    const std::vector<YAML::Node> rows = seq(t["rows"], "dh_table", "rows");
    if (rows.empty()) fail(t, "dh_table: 'rows' is empty");
    Attribute base_att;
    if (t["base"]) {
      keys(t["base"], "dh_table base", {"origin"});
      if (t["base"]["origin"]) base_att = Attribute::from_origin(origin(t["base"]["origin"], "dh_table base"));
    }
    std::vector<DhRow> dh_rows;
    for (const YAML::Node& r : rows) {
      if (!r.IsMap() || !r["name"]) fail(r, "dh_table: a row needs a 'name'");
      Link l;
      l.line = line(r);
      l.name = str(r["name"], "dh_table row", "name");
      const std::string ctx = "dh_table row '" + l.name + "'";
      keys(r, ctx, {"name", "type", "a", "alpha", "d", "theta", "value", "limits", "inertial", "visual", "collision", "joint_name"});
      l.joint.type = JointType::Revolute;
      if (r["type"]) l.joint.type = joint_type(r["type"], ctx);
      if (r["joint_name"]) l.joint.name = str(r["joint_name"], ctx, "joint_name");
      l.joint.axis = Eigen::Vector3d::UnitZ();
      DhRow row;
      row.convention = conv;
      if (r["a"]) row.a = num(r["a"], ctx, "a");
      if (r["alpha"]) row.alpha = num(r["alpha"], ctx, "alpha");
      if (r["d"]) row.d = num(r["d"], ctx, "d");
      if (r["theta"]) row.theta = num(r["theta"], ctx, "theta");
      dh_rows.push_back(row);
      if (r["value"]) l.value = num(r["value"], ctx, "value");
      if (r["limits"]) l.ext.limits = limits(r["limits"], ctx);
      if (r["inertial"]) l.ext.inertial = inertial(r["inertial"], ctx);
      for (const YAML::Node& g : seq(r["visual"], ctx, "visual")) l.ext.visual.push_back(geometry(g, ctx));
      for (const YAML::Node& g : seq(r["collision"], ctx, "collision")) l.ext.collision.push_back(geometry(g, ctx));
      c.links.push_back(l);
    }
    const size_t n = c.links.size();
    EndEffector ee;
    Attribute ee_origin;
    bool has_ee = false;
    if (t["end_effector"]) {
      const YAML::Node& e = t["end_effector"];
      keys(e, "dh_table end_effector", {"name", "kind", "origin"});
      if (!e["name"]) fail(e, "dh_table end_effector: needs a 'name'");
      ee = read_end_effector_inline(e);
      if (e["origin"]) ee_origin = Attribute::from_origin(origin(e["origin"], "dh_table end_effector"));
      has_ee = true;
    }
    Base base;
    base.name = c.links[0].name;
    base.line = line(t);
    if (conv == DhConvention::Standard) {
      base.attribute = base_att;
      for (size_t i = 0; i + 1 < n; ++i)
        c.links[i].successors.push_back({c.links[i + 1].name, Attribute::from_dh(dh_rows[i]), "point", c.links[i + 1].line});
      if (has_ee)
        c.links[n - 1].successors.push_back({ee.name, Attribute::compose(Attribute::from_dh(dh_rows[n - 1]), ee_origin), "point", ee.line});
    } else {
      base.attribute = Attribute::compose(base_att, Attribute::from_dh(dh_rows[0]));
      for (size_t i = 0; i + 1 < n; ++i)
        c.links[i].successors.push_back({c.links[i + 1].name, Attribute::from_dh(dh_rows[i + 1]), "point", c.links[i + 1].line});
      if (has_ee) c.links[n - 1].successors.push_back({ee.name, ee_origin, "point", ee.line});
    }
    c.bases.push_back(base);
    if (has_ee) c.end_effectors.push_back(ee);
  }

  EndEffector read_end_effector_inline(const YAML::Node& n) const {
    EndEffector e;
    e.line = line(n);
    e.name = str(n["name"], "end effector", "name");
    e.kind = EndEffectorKind::RTCP;
    if (n["kind"]) {
      const std::string k = str(n["kind"], "end effector '" + e.name + "'", "kind");
      if (k == "VTCP") e.kind = EndEffectorKind::VTCP;
      else if (k != "RTCP") fail(n["kind"], "end effector '" + e.name + "': kind '" + k + "' (expected RTCP or VTCP)");
    }
    return e;
  }
};

}  // namespace

Chain read_yaml_robot(const std::string& text, const std::string& source, const LoadOptions& options) {
  return Reader(source, options).read(text);
}

}  // namespace klimt
