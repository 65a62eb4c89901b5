// Programs: a YAML list of motions, read strictly (unknown keys are errors with their line).
// Reading is in two steps: each entry into a MotionSpec (names as written), then the names
// resolved against a model (read_program: the whole model; scenes: one robot of an assembly;
// the resolution lives with the planner, src/trajectory/resolve.cpp).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>

#include "io/motion_yaml.hpp"
#include "io/yaml_util.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/trajectory.hpp"

namespace klimt {
namespace detail {

CartesianGoal yaml_pose(const YAML::Node& n, const std::string& source, const std::string& what, bool need_xyz) {
  if (!n.IsMap()) throw Error(yaml_where(source, n) + ": " + what + " must be a map {xyz, rpy} or {xyz, quat_wxyz}");
  if (const auto unknown = unknown_key(n, {"xyz", "rpy", "quat_wxyz"}))
    throw Error(yaml_where(source, unknown->first) + ": " + unknown->second);
  if (need_xyz && !n["xyz"]) throw Error(yaml_where(source, n) + ": " + what + " needs 'xyz'");
  CartesianGoal g;
  if (n["xyz"]) g.xyz = yaml_vec3(n["xyz"], source, what + " xyz");
  if (n["rpy"] && n["quat_wxyz"]) throw Error(yaml_where(source, n) + ": " + what + ": give rpy or quat_wxyz, not both");
  if (n["rpy"]) {
    const Eigen::Vector3d rpy = yaml_vec3(n["rpy"], source, what + " rpy");
    g.rotation = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                 Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
    g.has_orientation = true;
  }
  if (n["quat_wxyz"]) {
    const YAML::Node& q = n["quat_wxyz"];
    if (!q.IsSequence() || q.size() != 4) throw Error(yaml_where(source, q) + ": " + what + " quat_wxyz must be 4 numbers");
    g.rotation = Eigen::Quaterniond(yaml_number(q[0], source, "qw"), yaml_number(q[1], source, "qx"),
                                    yaml_number(q[2], source, "qy"), yaml_number(q[3], source, "qz"));
    if (std::abs(g.rotation.norm() - 1) > 1e-6) throw Error(yaml_where(source, q) + ": " + what + ": quat_wxyz is not a unit quaternion");
    g.rotation.normalize();
    g.has_orientation = true;
  }
  return g;
}

namespace {

class MotionReader {
 public:
  MotionReader(const std::string& source, const std::vector<std::string>& extra) : source_(source), extra_(extra) {}

  MotionSpec read(const YAML::Node& entry, int index, const std::string& noun) const {
    const std::string what = noun + " " + std::to_string(index);
    if (!entry.IsMap() || entry.size() != 1 || !entry.begin()->first.IsScalar())
      fail(entry, what + ": expected one of ptp:, lin:, circ:, grip:, wait:");
    const std::string kind = entry.begin()->first.Scalar();
    const YAML::Node body = entry.begin()->second;
    MotionSpec s;
    s.motion.label = where(entry) + ": " + what + " (" + kind + ")";
    if (kind == "ptp") read_ptp(body, s);
    else if (kind == "lin" || kind == "circ") read_cartesian(body, s, kind == "circ");
    else if (kind == "grip") read_grip(body, s);
    else if (kind == "wait") read_wait(body, s);
    else fail(entry, what + ": unknown motion '" + kind + "' (expected ptp, lin, circ, grip or wait)");
    return s;
  }

 private:
  const std::string& source_;
  const std::vector<std::string>& extra_;

  std::string where(const YAML::Node& n) const { return yaml_where(source_, n); }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const { throw Error(where(n) + ": " + what); }

  void keys(const YAML::Node& n, const Motion& m, std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) throw Error(m.label + ": expected a map of settings");
    for (const auto& kv : n) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "";
      if (std::find(extra_.begin(), extra_.end(), k) != extra_.end()) continue;
      bool ok = false;
      std::string list;
      for (const char* a : allowed) {
        ok = ok || k == a;
        list += (list.empty() ? "" : ", ") + std::string(a);
      }
      for (const std::string& a : extra_) list += ", " + a;
      if (!ok) fail(kv.first, "unknown key '" + (kv.first.IsScalar() ? k : "<not a text>") + "' (expected one of: " + list + ")");
    }
  }

  double num(const YAML::Node& n, const std::string& what) const { return yaml_number(n, source_, what); }

  // Joint values: a list (all independent scalar joints in order) or a map by name.
  void joint_values(const YAML::Node& n, MotionSpec& s) const {
    s.joints_where = where(n);
    if (n.IsMap()) {
      for (const auto& kv : n) {
        if (!kv.first.IsScalar()) fail(kv.first, "a joint name must be a text");
        s.joints.push_back({kv.first.Scalar(), num(kv.second, "value of '" + kv.first.Scalar() + "'"), where(kv.first)});
      }
      return;
    }
    if (!n.IsSequence()) fail(n, "a joint target is a list of values (the independent joints in order) or a map by name");
    s.in_order = true;
    for (const YAML::Node& v : n) s.joints.push_back({"", num(v, "joint value"), where(v)});
  }

  void common(const YAML::Node& n, Motion& m) const {
    if (n["speed"]) m.speed = num(n["speed"], "speed");
    if (n["accel"]) m.accel = num(n["accel"], "accel");
    if (n["blend"]) m.blend = num(n["blend"], "blend");
    if (m.speed <= 0 || m.accel <= 0 || m.blend < 0) fail(n, "speed and accel must be positive and blend not negative");
  }

  void read_ptp(const YAML::Node& n, MotionSpec& s) const {
    Motion& m = s.motion;
    m.kind = Motion::Kind::Ptp;
    keys(n, m, {"to", "speed", "accel", "blend"});
    if (!n["to"]) fail(n, "ptp needs 'to' (joint values, or {xyz, rpy})");
    const YAML::Node& to = n["to"];
    if (to.IsMap() && to["xyz"]) m.goal = yaml_pose(to, source_, "ptp 'to'");
    else joint_values(to, s);
    common(n, m);
    if (m.speed > 1 || m.accel > 1) fail(n, "ptp speed and accel are fractions of the joint limits, in (0, 1]");
  }

  void read_cartesian(const YAML::Node& n, MotionSpec& s, bool circ) const {
    Motion& m = s.motion;
    m.kind = circ ? Motion::Kind::Circ : Motion::Kind::Lin;
    if (circ) keys(n, m, {"via", "to", "speed", "accel", "blend"});
    else keys(n, m, {"to", "speed", "accel", "blend"});
    if (!n["to"]) fail(n, std::string(circ ? "circ" : "lin") + " needs 'to' ({xyz, rpy})");
    m.goal = yaml_pose(n["to"], source_, "'to'");
    if (circ) {
      if (!n["via"]) fail(n, "circ needs 'via' ({xyz})");
      m.via = yaml_pose(n["via"], source_, "'via'").xyz;
    }
    m.speed = 0.25;  // m/s
    m.accel = 1.0;   // m/s^2
    common(n, m);
  }

  void read_grip(const YAML::Node& n, MotionSpec& s) const {
    Motion& m = s.motion;
    m.kind = Motion::Kind::Grip;
    keys(n, m, {"joint", "to", "close", "open", "effort", "speed", "accel"});
    s.grip_joint_where = where(n);
    if (n["joint"]) {
      if (!n["joint"].IsScalar()) fail(n["joint"], "grip 'joint' must be a joint name");
      s.grip_joint = n["joint"].Scalar();
      s.grip_joint_where = where(n["joint"]);
    }
    const int given = (n["to"] ? 1 : 0) + (n["close"] ? 1 : 0) + (n["open"] ? 1 : 0);
    if (given != 1) fail(n, "grip needs one of 'to: VALUE', 'close: VALUE' or 'open: true'");
    if (n["to"]) s.grip_value = num(n["to"], "grip 'to'");
    if (n["close"]) {
      s.grip = MotionSpec::Grip::Close;
      s.grip_value = num(n["close"], "grip 'close'");
    }
    if (n["open"]) {
      if (!n["open"].IsScalar() || n["open"].Scalar() != "true") fail(n["open"], "grip 'open' must be 'true'");
      s.grip = MotionSpec::Grip::Open;
    }
    if (n["effort"]) {
      const double effort = num(n["effort"], "grip 'effort'");
      if (!(effort > 0) || !std::isfinite(effort)) fail(n["effort"], "grip 'effort' must be positive (N m, or N for a prismatic joint)");
      s.grip_effort = effort;
      s.grip_effort_where = where(n["effort"]);
    }
    common(n, m);
  }

  void read_wait(const YAML::Node& n, MotionSpec& s) const {
    Motion& m = s.motion;
    m.kind = Motion::Kind::Wait;
    if (n.IsMap()) {
      keys(n, m, {"time"});
      if (!n["time"]) fail(n, "wait needs 'time'");
      m.wait = num(n["time"], "wait time");
    } else {
      m.wait = num(n, "wait");
    }
    if (m.wait < 0) fail(n, "wait must not be negative");
  }
};

}  // namespace

MotionSpec read_motion_spec(const YAML::Node& entry, int index, const std::string& source,
                            const std::vector<std::string>& extra, const std::string& noun) {
  return MotionReader(source, extra).read(entry, index, noun);
}

}  // namespace detail


std::vector<Motion> read_program(const std::string& text, const std::string& source, const Model& model) {
  const YAML::Node root = detail::load_yaml(text, source);
  if (!root.IsSequence())
    throw Error(detail::yaml_where(source, root) + ": a program is a list of motions (ptp, lin, circ, grip, wait)");
  const JointScope scope = whole_model_scope(model);
  std::vector<Motion> motions;
  int index = 0;
  for (const YAML::Node& entry : root) motions.push_back(resolve_motion(detail::read_motion_spec(entry, ++index, source), model, scope));
  return motions;
}

}  // namespace klimt
