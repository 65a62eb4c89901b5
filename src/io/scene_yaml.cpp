// Scene files: robots, objects, a program, simulation, camera and output settings, read
// strictly (unknown keys are errors with their line). Names are checked here; models are
// loaded later by assemble().
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "io/yaml_util.hpp"
#include "klimt/error.hpp"
#include "klimt/library.hpp"
#include "klimt/scene.hpp"
#include "io/motion_yaml.hpp"

namespace klimt {

const SceneRobot* Scene::find_robot(const std::string& n) const {
  for (const SceneRobot& r : robots)
    if (r.name == n) return &r;
  return nullptr;
}

int Scene::object_index(const std::string& n) const {
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i].spec.name == n) return static_cast<int>(i);
  return -1;
}

namespace fs = std::filesystem;

namespace {

std::string find_shared_robots(const std::string& scene_dir) {
  std::error_code ec;
  fs::path d = fs::absolute(scene_dir.empty() ? fs::path(".") : fs::path(scene_dir), ec).lexically_normal();
  while (!d.empty()) {
    if (fs::exists(d / "shared" / "robots" / "README.md", ec)) return (d / "shared" / "robots").string();
    if (d == d.parent_path()) break;
    d = d.parent_path();
  }
  return "";
}

}  // namespace

std::string expand_path_variables(const std::string& text, const std::string& scene_dir, const std::string& where) {
  std::string out;
  size_t i = 0;
  while (i < text.size()) {
    if (text.compare(i, 2, "${") != 0) {
      out += text[i++];
      continue;
    }
    const size_t close = text.find('}', i);
    if (close == std::string::npos) throw Error(where + ": '" + text + "': '${' without a closing '}'");
    const std::string var = text.substr(i + 2, close - i - 2);
    const char* value = std::getenv(var.c_str());
    std::string v = value ? value : "";
    if (v.empty() && var == "KLIMT_SHARED_ROBOTS") v = find_shared_robots(scene_dir);
    if (v.empty())
      throw Error(where + ": '" + text + "': ${" + var + "} is not set" +
                  (var == "KLIMT_SHARED_ROBOTS" ? " (and no shared/robots folder lies beside the scene or a folder above it)" : ""));
    out += v;
    i = close + 1;
  }
  return out;
}

namespace {

class SceneReader {
 public:
  explicit SceneReader(const std::string& source) : source_(source) {
    dir_ = fs::path(source).parent_path().string();
  }

  Scene read(const std::string& text) {
    const YAML::Node root = detail::load_yaml(text, source_);
    if (!root.IsMap()) fail(root, "a scene is a map with robots, objects, program, simulation, camera and output");
    keys(root, "scene", {"name", "robots", "objects", "program", "simulation", "camera", "output"});
    Scene s;
    s.source = source_;
    s.name = root["name"] ? str(root["name"], "name") : fs::path(source_).stem().string();
    if (s.name.empty() || s.name.find('/') != std::string::npos || s.name == "." || s.name == "..")
      fail(root["name"] ? root["name"] : root, "the scene's name '" + s.name + "' cannot name a folder");
    if (!root["robots"] || !root["robots"].IsSequence() || root["robots"].size() == 0)
      fail(root["robots"] ? root["robots"] : root, "a scene needs 'robots': a list of {name, model, base | mount}");
    for (const YAML::Node& r : root["robots"]) s.robots.push_back(robot(r));
    if (root["objects"]) {
      if (!root["objects"].IsSequence()) fail(root["objects"], "'objects' must be a list");
      for (const YAML::Node& o : root["objects"]) s.objects.push_back(object(o));
    }
    if (root["simulation"]) simulation(root["simulation"], s.simulation);
    if (root["camera"]) camera(root["camera"], s.camera);
    if (root["output"]) output(root["output"], s.output);
    check_robots(s, root["robots"]);
    check_objects(s, root["objects"]);
    if (root["program"]) {
      if (!root["program"].IsSequence()) fail(root["program"], "'program' must be a list of entries (ptp, lin, circ, grip, wait, step, attach, detach)");
      int index = 0;
      for (const YAML::Node& e : root["program"]) {
        if (e.IsMap() && e.size() == 1 && e["parallel"]) {
          parallel(e["parallel"], index, s);
          continue;
        }
        s.program.push_back(step(e, ++index, s));
      }
    }
    check_program(s);
    check_gains(s);
    return s;
  }

 private:
  std::string source_, dir_;

  std::string where(const YAML::Node& n) const { return detail::yaml_where(source_, n); }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const { throw Error(where(n) + ": " + what); }

  void keys(const YAML::Node& n, const std::string& what, std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) fail(n, what + ": expected a map");
    if (const auto unknown = detail::unknown_key(n, allowed)) fail(unknown->first, what + ": " + unknown->second);
  }
  double num(const YAML::Node& n, const std::string& what) const { return detail::yaml_number(n, source_, what); }
  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& what) const { return detail::yaml_vec3(n, source_, what); }
  std::string str(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, what + " must be a (non-empty) text");
    return n.Scalar();
  }
  bool flag(const YAML::Node& n, const std::string& what) const {
    if (n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false")) return n.Scalar() == "true";
    fail(n, what + " must be true or false");
  }
  double positive(const YAML::Node& n, const std::string& what) const {
    const double v = num(n, what);
    if (!(v > 0)) fail(n, what + " must be positive, not " + format_number(v));
    return v;
  }
  double non_negative(const YAML::Node& n, const std::string& what) const {
    const double v = num(n, what);
    if (v < 0) fail(n, what + " must not be negative, not " + format_number(v));
    return v;
  }

  // {xyz, rpy | quat_wxyz} with every part optional; `extra` keys are left to the caller.
  Eigen::Isometry3d pose(const YAML::Node& n, const std::string& what, std::initializer_list<const char*> extra = {}) const {
    if (!n.IsMap()) fail(n, what + " must be a map {xyz, rpy}");
    YAML::Node plain(YAML::NodeType::Map);
    for (const auto& kv : n) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "";
      bool skip = false;
      for (const char* e : extra) skip = skip || k == e;
      if (!skip) plain[kv.first] = kv.second;
    }
    std::string allowed = "xyz, rpy, quat_wxyz";
    for (const char* e : extra) allowed += std::string(", ") + e;
    for (const auto& kv : plain) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "<not a text>";
      if (k != "xyz" && k != "rpy" && k != "quat_wxyz") fail(kv.first, what + ": unknown key '" + k + "' (expected one of: " + allowed + ")");
    }
    const CartesianGoal g = detail::yaml_pose(plain, source_, what, false);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = g.xyz;
    X.linear() = g.rotation.toRotationMatrix();
    return X;
  }

  // Joint values as a list (the robot's independent joints in order) or a map by name.
  void joint_values(const YAML::Node& n, const std::string& what, std::vector<MotionSpec::JointValue>& out, bool& in_order) const {
    if (n.IsSequence()) {
      in_order = true;
      for (const YAML::Node& v : n) out.push_back({"", num(v, what), where(v)});
    } else if (n.IsMap()) {
      in_order = false;
      for (const auto& kv : n) out.push_back({str(kv.first, what + " joint name"), num(kv.second, what), where(kv.first)});
    } else {
      fail(n, what + " must be a list of joint values (in the robot's order) or a map {JOINT: VALUE}");
    }
  }

  SceneRobot robot(const YAML::Node& n) const {
    keys(n, "robot", {"name", "model", "base", "mount", "tcp", "initial", "floating", "collision", "closures"});
    SceneRobot r;
    if (!n["name"]) fail(n, "robot: needs a 'name'");
    r.name = str(n["name"], "robot name");
    if (r.name.find('/') != std::string::npos || r.name.find('.') != std::string::npos)
      fail(n["name"], "robot name '" + r.name + "' must not contain '/' or '.'");
    r.where = where(n) + ": robot '" + r.name + "'";
    if (!n["model"]) fail(n, "robot '" + r.name + "': needs 'model' (a .urdf or klimt .yaml file)");
    r.model = str(n["model"], "robot '" + r.name + "': model");
    const std::string expanded = expand_path_variables(r.model, dir_, where(n["model"]) + ": robot '" + r.name + "'");
    fs::path p(expanded);
    if (library::is_reference(expanded)) {
      r.path = expanded;  // a catalogue entry, not a file beside the scene
    } else {
      if (p.is_relative()) p = fs::path(dir_) / p;
      r.path = p.lexically_normal().string();
    }
    if (n["base"] && n["mount"]) fail(n, "robot '" + r.name + "': give 'base' (a robot on the ground) or 'mount' (on another robot), not both");
    if (n["base"]) r.base = pose(n["base"], "robot '" + r.name + "': base");
    if (n["floating"]) {
      r.floating = flag(n["floating"], "robot '" + r.name + "': floating");
      if (r.floating && n["mount"]) fail(n["floating"], "robot '" + r.name + "': a mounted robot cannot float (it moves with its host)");
    }
    if (n["mount"]) {
      const YAML::Node& m = n["mount"];
      r.base = pose(m, "robot '" + r.name + "': mount", {"on", "at"});
      if (!m["on"]) fail(m, "robot '" + r.name + "': mount needs 'on' (the robot it is mounted on)");
      r.mount_on = str(m["on"], "mount 'on'");
      if (m["at"]) r.mount_at = str(m["at"], "mount 'at'");
    }
    if (n["tcp"]) {
      const YAML::Node& t = n["tcp"];
      if (t.IsScalar()) {
        r.tcp = str(t, "tcp");
      } else {
        r.tcp_offset = pose(t, "robot '" + r.name + "': tcp", {"name", "link"});
        if (!t["name"] || !t["link"]) fail(t, "robot '" + r.name + "': tcp is a frame name, or {name, link, xyz, rpy} to add one");
        r.tcp = str(t["name"], "tcp name");
        r.tcp_link = str(t["link"], "tcp link");
      }
    }
    if (n["initial"]) joint_values(n["initial"], "robot '" + r.name + "': initial", r.initial, r.initial_in_order);
    if (n["collision"]) {
      const YAML::Node& c = n["collision"];
      const std::string what = "robot '" + r.name + "': collision";
      keys(c, what, {"decompose"});
      if (!c["decompose"]) fail(c, what + ": needs 'decompose: auto' or 'decompose: hull'");
      const std::string v = str(c["decompose"], what + ": decompose");
      if (v == "auto") r.collider = MeshCollider::Auto;
      else if (v == "hull") r.collider = MeshCollider::Hull;
      else fail(c["decompose"], what + ": decompose '" + v + "' (expected auto or hull)");
    }
    if (n["closures"]) closures(n["closures"], r);
    return r;
  }

  // closures: [{a: LINK, a_pivot: [x, y, z], b: LINK, b_pivot: [x, y, z]}, ...]; the links are
  // checked against the robot when it is loaded (assemble).
  void closures(const YAML::Node& list, SceneRobot& r) const {
    const std::string owner = "robot '" + r.name + "': closures";
    if (!list.IsSequence() || list.size() == 0)
      fail(list, owner + ": a list of {a: LINK, a_pivot: [x, y, z], b: LINK, b_pivot: [x, y, z]}");
    for (const YAML::Node& n : list) {
      SceneClosure c;
      const std::string what = "robot '" + r.name + "': closure " + std::to_string(r.closures.size() + 1);
      c.where = where(n) + ": " + what;
      keys(n, what, {"a", "a_pivot", "b", "b_pivot"});
      for (const char* k : {"a", "a_pivot", "b", "b_pivot"})
        if (!n[k]) fail(n, what + ": needs '" + k + "' (a closure is {a: LINK, a_pivot: [x, y, z], b: LINK, b_pivot: [x, y, z]})");
      c.a = str(n["a"], what + ": a");
      c.b = str(n["b"], what + ": b");
      if (c.a == c.b) fail(n["b"], what + ": a and b are both link '" + c.a + "' (a closure joins two links)");
      c.a_pivot = vec3(n["a_pivot"], what + ": a_pivot");
      c.b_pivot = vec3(n["b_pivot"], what + ": b_pivot");
      r.closures.push_back(c);
    }
  }

  SceneObject object(const YAML::Node& n) const {
    keys(n, "object", {"name", "box", "cylinder", "sphere", "capsule", "mesh", "scale", "mass", "friction",
                       "restitution", "pose", "color", "place"});
    SceneObject o;
    if (!n["name"]) fail(n, "object: needs a 'name'");
    o.spec.name = str(n["name"], "object name");
    const std::string what = "object '" + o.spec.name + "'";
    o.where = where(n) + ": " + what;
    Geometry& g = o.spec.geometry;
    int shapes = 0;
    if (n["box"]) {
      ++shapes;
      g.kind = Geometry::Kind::Box;
      g.size = vec3(n["box"], what + ": box");
      if (g.size.minCoeff() <= 0) fail(n["box"], what + ": box sizes must be positive");
    }
    auto round = [&](const YAML::Node& s, Geometry::Kind kind, bool length) {
      ++shapes;
      g.kind = kind;
      if (s.IsScalar() && !length) {
        g.radius = positive(s, what + ": radius");
        return;
      }
      if (length) keys(s, what, {"radius", "length"});
      else keys(s, what, {"radius"});
      if (!s["radius"] || (length && !s["length"])) fail(s, what + ": needs radius" + std::string(length ? " and length" : ""));
      g.radius = positive(s["radius"], what + ": radius");
      if (length) g.length = positive(s["length"], what + ": length");
    };
    if (n["cylinder"]) round(n["cylinder"], Geometry::Kind::Cylinder, true);
    if (n["capsule"]) round(n["capsule"], Geometry::Kind::Capsule, true);
    if (n["sphere"]) round(n["sphere"], Geometry::Kind::Sphere, false);
    if (n["mesh"]) {
      ++shapes;
      g.kind = Geometry::Kind::Mesh;
      g.mesh_uri = str(n["mesh"], what + ": mesh");
      fs::path p(expand_path_variables(g.mesh_uri, dir_, o.where));
      if (p.is_relative()) p = fs::path(dir_) / p;
      g.mesh_path = p.lexically_normal().string();
      std::error_code ec;  // a name the system refuses (too long) does not exist either
      if (!fs::exists(g.mesh_path, ec)) fail(n["mesh"], what + ": mesh file '" + g.mesh_path + "' does not exist");
      if (n["scale"]) g.scale = vec3(n["scale"], what + ": scale");
    } else if (n["scale"]) {
      fail(n["scale"], what + ": 'scale' is for meshes");
    }
    if (shapes != 1) fail(n, what + ": needs exactly one shape: box, cylinder, sphere, capsule or mesh");
    if (n["mass"]) o.spec.mass = non_negative(n["mass"], what + ": mass");
    if (n["friction"]) o.spec.friction = non_negative(n["friction"], what + ": friction");
    if (n["restitution"]) {
      o.spec.restitution = non_negative(n["restitution"], what + ": restitution");
      if (o.spec.restitution > 1) fail(n["restitution"], what + ": restitution must lie in [0, 1]");
    }
    if (n["pose"]) {
      o.spec.pose = pose(n["pose"], what + ": pose", {"relative_to"});
      if (n["pose"]["relative_to"]) o.relative_to = str(n["pose"]["relative_to"], what + ": pose relative_to");
    }
    if (n["color"]) {
      const YAML::Node& c = n["color"];
      if (!c.IsSequence() || (c.size() != 3 && c.size() != 4)) fail(c, what + ": color is [r, g, b] or [r, g, b, a] in 0..1");
      for (size_t k = 0; k < c.size(); ++k) o.color[static_cast<int>(k)] = num(c[k], what + ": color");
      if (o.color.minCoeff() < 0 || o.color.maxCoeff() > 1) fail(c, what + ": color values lie in 0..1");
    }
    if (n["place"]) {
      const YAML::Node& p = n["place"];
      if (p.IsSequence()) {
        o.place = vec3(p, what + ": place");
      } else {
        keys(p, what + ": place", {"xyz", "tolerance"});
        if (!p["xyz"]) fail(p, what + ": place needs 'xyz'");
        o.place = vec3(p["xyz"], what + ": place xyz");
        if (p["tolerance"]) o.place_tolerance = positive(p["tolerance"], what + ": place tolerance");
      }
      if (o.spec.mass == 0) fail(p, what + ": a static object (mass 0) has no place to reach");
    }
    return o;
  }

  void simulation(const YAML::Node& n, SceneSimulation& s) const {
    keys(n, "simulation", {"dt", "controller", "omega", "zeta", "gains", "settle", "record_rate", "gravity", "ground",
                           "ground_height", "ground_friction", "joint_damping", "link_friction", "self_collision",
                           "self_collision_ignore", "solver_iterations", "divergence_speed"});
    sim::WorldOptions& w = s.world;
    if (n["dt"]) {
      w.dt = positive(n["dt"], "simulation dt");
      if (w.dt > 0.01) fail(n["dt"], "simulation dt " + format_number(w.dt) + " s is too coarse (at most 0.01 s)");
    }
    if (n["controller"]) {
      try {
        s.controller = sim::parse_controller(str(n["controller"], "controller"));
      } catch (const Error& e) {
        fail(n["controller"], e.what());
      }
    }
    if (n["omega"]) s.omega = positive(n["omega"], "simulation omega");
    if (n["zeta"]) s.zeta = positive(n["zeta"], "simulation zeta");
    if (n["settle"]) s.settle = non_negative(n["settle"], "simulation settle");
    if (n["record_rate"]) s.record_rate = non_negative(n["record_rate"], "simulation record_rate");
    if (n["gravity"]) w.gravity = vec3(n["gravity"], "simulation gravity");
    if (n["ground"]) w.ground = flag(n["ground"], "simulation ground");
    if (n["ground_height"]) w.ground_height = num(n["ground_height"], "simulation ground_height");
    if (n["ground_friction"]) w.ground_friction = non_negative(n["ground_friction"], "simulation ground_friction");
    if (n["joint_damping"]) w.joint_damping = non_negative(n["joint_damping"], "simulation joint_damping");
    if (n["link_friction"]) w.link_friction = non_negative(n["link_friction"], "simulation link_friction");
    if (n["self_collision"]) w.self_collision = flag(n["self_collision"], "simulation self_collision");
    if (const YAML::Node& ig = n["self_collision_ignore"]) {
      const std::string what = "simulation self_collision_ignore";
      if (!ig.IsSequence()) fail(ig, what + ": a list of link pairs, [[LINK, LINK], ...]");
      for (const YAML::Node& pair : ig) {
        if (!pair.IsSequence() || pair.size() != 2) fail(pair, what + ": each entry is a pair of link names, [LINK, LINK]");
        w.self_collision_ignore.emplace_back(str(pair[0], what), str(pair[1], what));
      }
      s.self_collision_ignore_where = where(ig);
    }
    if (n["solver_iterations"]) {
      const double it = positive(n["solver_iterations"], "simulation solver_iterations");
      if (it != std::floor(it) || it > 10000) fail(n["solver_iterations"], "simulation solver_iterations must be a whole number up to 10000");
      w.solver_iterations = static_cast<int>(it);
    }
    if (n["divergence_speed"]) w.divergence_speed = positive(n["divergence_speed"], "simulation divergence_speed");
    if (n["gains"]) {
      if (!n["gains"].IsSequence()) fail(n["gains"], "simulation gains: a list of {robot, joint, kp, kd}");
      for (const YAML::Node& g : n["gains"]) {
        keys(g, "gain", {"robot", "joint", "kp", "kd"});
        SceneSimulation::Gain gain;
        gain.where = where(g);
        if (!g["joint"]) fail(g, "gain: needs 'joint'");
        gain.joint = str(g["joint"], "gain joint");
        if (g["robot"]) gain.robot = str(g["robot"], "gain robot");
        if (g["kp"]) gain.kp = non_negative(g["kp"], "gain kp");  // 0 with kd 0: a passive joint (PD)
        if (g["kd"]) gain.kd = non_negative(g["kd"], "gain kd");
        if (!gain.kp && !gain.kd) fail(g, "gain: give kp, kd or both");
        s.gains.push_back(gain);
      }
    }
  }

  void camera(const YAML::Node& n, SceneCamera& c) const {
    keys(n, "camera", {"position", "target", "up", "fov"});
    c.given = true;
    if (!n["position"] || !n["target"]) fail(n, "camera: needs 'position' and 'target'");
    c.position = vec3(n["position"], "camera position");
    c.target = vec3(n["target"], "camera target");
    if (n["up"]) c.up = vec3(n["up"], "camera up");
    if (n["fov"]) {
      c.fov_deg = positive(n["fov"], "camera fov");
      if (c.fov_deg >= 170) fail(n["fov"], "camera fov is in degrees, below 170");
    }
    if ((c.position - c.target).norm() < 1e-6) fail(n, "camera: position and target coincide");
    if (c.up.cross(c.target - c.position).norm() < 1e-9) fail(n, "camera: 'up' is parallel to the view direction");
  }

  void output(const YAML::Node& n, SceneOutput& o) const {
    keys(n, "output", {"video", "fps", "size", "plots", "gif", "frames", "keyframes", "replay", "antialias", "shadows"});
    if (n["antialias"]) {
      o.antialias = str(n["antialias"], "output antialias");
      if (o.antialias != "fxaa" && o.antialias != "none" && o.antialias != "msaa2" && o.antialias != "msaa4")
        fail(n["antialias"], "output antialias is fxaa, none, msaa2 or msaa4");
    }
    if (n["shadows"]) o.shadows = flag(n["shadows"], "output shadows");
    if (n["video"]) o.video = flag(n["video"], "output video");
    if (n["plots"]) o.plots = flag(n["plots"], "output plots");
    if (n["gif"]) o.gif = flag(n["gif"], "output gif");
    if (n["frames"]) o.frames = flag(n["frames"], "output frames");
    if (n["keyframes"]) o.keyframes = flag(n["keyframes"], "output keyframes");
    if (n["replay"]) o.replay = flag(n["replay"], "output replay");
    if (n["fps"]) {
      o.fps = positive(n["fps"], "output fps");
      if (o.fps > 240) fail(n["fps"], "output fps at most 240");
    }
    if (n["size"]) {
      const YAML::Node& s = n["size"];
      if (!s.IsSequence() || s.size() != 2) fail(s, "output size is [width, height] in pixels");
      const double w = positive(s[0], "output width"), h = positive(s[1], "output height");
      if (w != std::floor(w) || h != std::floor(h) || w < 16 || h < 16 || w > 7680 || h > 4320)
        fail(s, "output size: whole numbers of pixels from 16 to 7680 x 4320");
      o.width = static_cast<int>(w);
      o.height = static_cast<int>(h);
    }
  }

  SceneStep step(const YAML::Node& entry, int index, const Scene& s) const {
    const std::string what = "program entry " + std::to_string(index);
    if (!entry.IsMap() || entry.size() != 1 || !entry.begin()->first.IsScalar())
      fail(entry, what + ": expected one of ptp:, lin:, circ:, grip:, wait:, step:, attach:, detach:");
    const std::string kind = entry.begin()->first.Scalar();
    const YAML::Node body = entry.begin()->second;
    SceneStep st;
    st.label = where(entry) + ": " + what + " (" + kind + ")";
    auto robot_of = [&](const YAML::Node& b) {
      if (b.IsMap() && b["robot"]) {
        const std::string r = str(b["robot"], "robot");
        if (!s.find_robot(r)) fail(b["robot"], what + " (" + kind + "): no robot named '" + r + "' in the scene");
        return r;
      }
      if (s.robots.size() == 1) return s.robots.front().name;
      fail(b, what + " (" + kind + "): needs 'robot' (the scene has " + std::to_string(s.robots.size()) + " robots)");
    };
    if (kind == "attach") {
      st.kind = SceneStep::Kind::Attach;
      keys(body, what + " (attach)", {"object", "to"});
      if (!body["object"] || !body["to"]) fail(body, what + " (attach): needs 'object' and 'to' (the robot whose TCP holds it)");
      st.object = str(body["object"], "attach object");
      const std::string r = str(body["to"], "attach to");
      if (!s.find_robot(r)) fail(body["to"], what + " (attach): no robot named '" + r + "' in the scene");
      st.robot = r;
      object_exists(s, body["object"], st.object, what + " (attach)");
      return st;
    }
    if (kind == "detach") {
      st.kind = SceneStep::Kind::Detach;
      if (body.IsMap()) {
        keys(body, what + " (detach)", {"object"});
        if (!body["object"]) fail(body, what + " (detach): needs 'object'");
        st.object = str(body["object"], "detach object");
        object_exists(s, body["object"], st.object, what + " (detach)");
      } else {
        st.object = str(body, "detach object");
        object_exists(s, body, st.object, what + " (detach)");
      }
      return st;
    }
    if (kind == "step") {
      st.kind = SceneStep::Kind::Step;
      keys(body, what + " (step)", {"robot", "to", "hold"});
      st.robot = robot_of(body);
      if (!body["to"]) fail(body, what + " (step): needs 'to' (joint values, a list or {JOINT: VALUE})");
      joint_values(body["to"], what + " (step) 'to'", st.spec.joints, st.spec.in_order);
      st.spec.joints_where = where(body["to"]);
      st.spec.motion.kind = Motion::Kind::Ptp;
      st.spec.motion.label = st.label;
      st.spec.motion.wait = body["hold"] ? positive(body["hold"], "step hold") : 1.0;
      return st;
    }
    if (kind != "ptp" && kind != "lin" && kind != "circ" && kind != "grip" && kind != "wait")
      fail(entry, what + ": unknown entry '" + kind + "' (expected ptp, lin, circ, grip, wait, step, attach or detach)");
    st.kind = SceneStep::Kind::Motion;
    st.spec = detail::read_motion_spec(entry, index, source_, {"robot"}, "program entry");
    if (kind != "wait") st.robot = robot_of(body);
    return st;
  }

  // parallel: [MOTION, MOTION, ...]: motions of different robots that start together; the entry
  // after the block starts when the longest has ended.
  void parallel(const YAML::Node& list, int& index, Scene& s) const {
    if (!list.IsSequence() || list.size() < 2)
      fail(list, "parallel: a list of at least two motions (ptp, lin, circ, grip) of different robots");
    std::set<std::string> robots;
    bool first = true;
    for (const YAML::Node& e : list) {
      SceneStep st = step(e, ++index, s);
      const std::string kind = e.begin()->first.Scalar();
      if (st.kind != SceneStep::Kind::Motion || kind == "wait")
        fail(e, st.label.substr(st.label.find("program entry")) + ": a parallel block holds ptp, lin, circ and grip motions only");
      if (!robots.insert(st.robot).second)
        fail(e, st.label.substr(st.label.find("program entry")) + ": robot '" + st.robot +
                    "' has a motion already in this parallel block (one motion per robot)");
      st.with_previous = !first;
      st.label += " (parallel)";
      first = false;
      s.program.push_back(std::move(st));
    }
  }

  void object_exists(const Scene& s, const YAML::Node& n, const std::string& name, const std::string& what) const {
    const int i = s.object_index(name);
    if (i < 0) fail(n, what + ": no object named '" + name + "' in the scene");
    if (s.objects[i].spec.mass == 0) fail(n, what + ": object '" + name + "' is static (mass 0); only free objects can be held");
  }

  void check_robots(const Scene& s, const YAML::Node& list) const {
    std::set<std::string> names;
    int roots = 0;
    size_t k = 0;
    for (const YAML::Node& n : list) {
      const SceneRobot& r = s.robots[k++];
      if (!names.insert(r.name).second) fail(n, "robot '" + r.name + "': a second robot with this name");
      if (r.mount_on.empty()) ++roots;  // several on the ground: a work cell
    }
    if (roots == 0) fail(list, "every robot is mounted on another: one must stand on the ground (give it 'base', not 'mount')");
    // Hosts exist; no mount cycles (every chain of hosts ends at the root).
    k = 0;
    for (const YAML::Node& n : list) {
      const SceneRobot& r = s.robots[k++];
      if (r.mount_on.empty()) continue;
      if (r.mount_on == r.name) fail(n["mount"]["on"], "robot '" + r.name + "': mounted on itself");
      if (!s.find_robot(r.mount_on)) fail(n["mount"]["on"], "robot '" + r.name + "': mounted on '" + r.mount_on + "', which is not a robot of the scene");
      std::set<std::string> seen{r.name};
      for (const SceneRobot* h = s.find_robot(r.mount_on); h && !h->mount_on.empty(); h = s.find_robot(h->mount_on))
        if (!seen.insert(h->name).second) fail(n["mount"], "robot '" + r.name + "': the mounts form a cycle");
    }
  }

  void check_objects(const Scene& s, const YAML::Node& list) const {
    std::set<std::string> names;
    size_t k = 0;
    for (const YAML::Node& n : list) {
      const SceneObject& o = s.objects[k++];
      if (!names.insert(o.spec.name).second) fail(n, "object '" + o.spec.name + "': a second object with this name");
      if (!o.relative_to.empty() && !s.find_robot(o.relative_to))
        fail(n["pose"]["relative_to"], "object '" + o.spec.name + "': pose relative to '" + o.relative_to + "', which is not a robot of the scene");
    }
  }

  void check_program(const Scene& s) const {
    bool steps = false, motions = false;
    for (const SceneStep& st : s.program) {
      steps = steps || st.kind == SceneStep::Kind::Step;
      motions = motions || (st.kind == SceneStep::Kind::Motion && st.spec.motion.kind != Motion::Kind::Wait);
    }
    if (steps && motions)
      for (const SceneStep& st : s.program)
        if (st.kind == SceneStep::Kind::Motion && st.spec.motion.kind != Motion::Kind::Wait)
          throw Error(st.label + ": a program with steps holds only step, wait, attach and detach entries (set the "
                                 "start pose with the robot's 'initial:')");
  }

  void check_gains(const Scene& s) const {
    for (const SceneSimulation::Gain& g : s.simulation.gains) {
      if (!g.robot.empty() && !s.find_robot(g.robot)) throw Error(g.where + ": gain: no robot named '" + g.robot + "' in the scene");
      if (g.robot.empty() && s.robots.size() > 1)
        throw Error(g.where + ": gain: needs 'robot' (the scene has " + std::to_string(s.robots.size()) + " robots)");
    }
  }
};

}  // namespace

Scene read_scene_text(const std::string& text, const std::string& source) { return SceneReader(source).read(text); }

Scene read_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot be read (no such scene file?)");
  std::stringstream s;
  s << in.rdbuf();
  return read_scene_text(s.str(), path);
}

}  // namespace klimt
