// Programs: a YAML list of motions, read strictly (unknown keys are errors with their line).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <initializer_list>

#include "io/yaml_util.hpp"
#include "klimt/error.hpp"
#include "klimt/trajectory.hpp"

namespace klimt {
namespace {

class ProgramReader {
 public:
  ProgramReader(const std::string& source, const Model& model) : source_(source), model_(model) {}

  std::vector<Motion> read(const std::string& text) {
    const YAML::Node root = detail::load_yaml(text, source_);
    if (!root.IsSequence()) fail(root, "a program is a list of motions (ptp, lin, circ, grip, wait)");
    std::vector<Motion> motions;
    int index = 0;
    for (const YAML::Node& entry : root) {
      ++index;
      if (!entry.IsMap() || entry.size() != 1 || !entry.begin()->first.IsScalar())
        fail(entry, "motion " + std::to_string(index) + ": expected one of ptp:, lin:, circ:, grip:, wait:");
      const std::string kind = entry.begin()->first.Scalar();
      const YAML::Node body = entry.begin()->second;
      Motion m;
      m.label = where(entry) + ": motion " + std::to_string(index) + " (" + kind + ")";
      if (kind == "ptp") read_ptp(body, m);
      else if (kind == "lin" || kind == "circ") read_cartesian(body, m, kind == "circ");
      else if (kind == "grip") read_grip(body, m);
      else if (kind == "wait") read_wait(body, m);
      else fail(entry, "motion " + std::to_string(index) + ": unknown motion '" + kind + "' (expected ptp, lin, circ, grip or wait)");
      motions.push_back(std::move(m));
    }
    return motions;
  }

 private:
  const std::string& source_;
  const Model& model_;

  std::string where(const YAML::Node& n) const { return detail::yaml_where(source_, n); }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& what) const { throw Error(where(n) + ": " + what); }

  void keys(const YAML::Node& n, const Motion& m, std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) throw Error(m.label + ": expected a map of settings");
    if (const auto unknown = detail::unknown_key(n, allowed)) fail(unknown->first, unknown->second);
  }

  double num(const YAML::Node& n, const std::string& what) const {
    if (!n.IsScalar()) fail(n, what + " must be a number");
    char* end = nullptr;
    const double v = std::strtod(n.Scalar().c_str(), &end);
    if (n.Scalar().empty() || *end != '\0' || !std::isfinite(v)) fail(n, what + " is '" + n.Scalar() + "' (expected a finite number)");
    return v;
  }

  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& what) const {
    if (!n.IsSequence() || n.size() != 3) fail(n, what + " must be a list of 3 numbers");
    return {num(n[0], what), num(n[1], what), num(n[2], what)};
  }

  CartesianGoal pose(const YAML::Node& n, const Motion& m, const std::string& what) const {
    keys(n, m, {"xyz", "rpy", "quat_wxyz"});
    if (!n["xyz"]) fail(n, what + " needs 'xyz'");
    CartesianGoal g;
    g.xyz = vec3(n["xyz"], what + " xyz");
    if (n["rpy"] && n["quat_wxyz"]) fail(n, what + ": give rpy or quat_wxyz, not both");
    if (n["rpy"]) {
      const Eigen::Vector3d rpy = vec3(n["rpy"], what + " rpy");
      g.rotation = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
      g.has_orientation = true;
    }
    if (n["quat_wxyz"]) {
      const YAML::Node& q = n["quat_wxyz"];
      if (!q.IsSequence() || q.size() != 4) fail(q, what + " quat_wxyz must be 4 numbers");
      g.rotation = Eigen::Quaterniond(num(q[0], "qw"), num(q[1], "qx"), num(q[2], "qy"), num(q[3], "qz"));
      if (std::abs(g.rotation.norm() - 1) > 1e-6) fail(q, what + ": quat_wxyz is not a unit quaternion");
      g.rotation.normalize();
      g.has_orientation = true;
    }
    return g;
  }

  int joint(const YAML::Node& n, const std::string& name) const {
    const int j = model_.joint_index(name);
    if (j < 0) fail(n, "no joint named '" + name + "'");
    if (model_.joints[j].iq < 0) fail(n, "joint '" + name + "' depends on others; command the joints it follows");
    if (model_.joints[j].nq != 1) fail(n, "joint '" + name + "' is floating; it cannot be commanded here");
    return model_.joints[j].iq;
  }

  // Joint values: a list in `info` order (all independent scalar joints) or a map by name.
  void joint_values(const YAML::Node& n, Motion& m) const {
    if (n.IsMap()) {
      for (const auto& kv : n) m.joints.emplace_back(joint(kv.first, kv.first.Scalar()), num(kv.second, "value of '" + kv.first.Scalar() + "'"));
      return;
    }
    std::vector<int> iq;
    for (int ji : model_.independent)
      if (model_.joints[ji].nq == 1) iq.push_back(model_.joints[ji].iq);
    if (!n.IsSequence() || n.size() != iq.size())
      fail(n, "a joint target needs " + std::to_string(iq.size()) + " values (the independent joints in order) or a map by name");
    for (size_t k = 0; k < iq.size(); ++k) m.joints.emplace_back(iq[k], num(n[k], "joint value"));
  }

  void common(const YAML::Node& n, Motion& m) const {
    if (n["speed"]) m.speed = num(n["speed"], "speed");
    if (n["accel"]) m.accel = num(n["accel"], "accel");
    if (n["blend"]) m.blend = num(n["blend"], "blend");
    if (m.speed <= 0 || m.accel <= 0 || m.blend < 0) fail(n, "speed and accel must be positive and blend not negative");
  }

  void read_ptp(const YAML::Node& n, Motion& m) const {
    m.kind = Motion::Kind::Ptp;
    keys(n, m, {"to", "speed", "accel", "blend"});
    if (!n["to"]) fail(n, "ptp needs 'to' (joint values, or {xyz, rpy})");
    const YAML::Node& to = n["to"];
    if (to.IsMap() && to["xyz"]) m.goal = pose(to, m, "ptp 'to'");
    else joint_values(to, m);
    common(n, m);
    if (m.speed > 1 || m.accel > 1) fail(n, "ptp speed and accel are fractions of the joint limits, in (0, 1]");
  }

  void read_cartesian(const YAML::Node& n, Motion& m, bool circ) const {
    m.kind = circ ? Motion::Kind::Circ : Motion::Kind::Lin;
    if (circ) keys(n, m, {"via", "to", "speed", "accel", "blend"});
    else keys(n, m, {"to", "speed", "accel", "blend"});
    if (!n["to"]) fail(n, std::string(circ ? "circ" : "lin") + " needs 'to' ({xyz, rpy})");
    m.goal = pose(n["to"], m, "'to'");
    if (circ) {
      if (!n["via"]) fail(n, "circ needs 'via' ({xyz})");
      m.via = pose(n["via"], m, "'via'").xyz;
    }
    m.speed = 0.25;  // m/s
    m.accel = 1.0;   // m/s^2
    common(n, m);
  }

  void read_grip(const YAML::Node& n, Motion& m) const {
    m.kind = Motion::Kind::Grip;
    keys(n, m, {"joint", "to", "close", "open", "speed", "accel"});
    int iq = -1;
    if (n["joint"]) {
      iq = joint(n["joint"], n["joint"].Scalar());
    } else {
      int count = 0;
      for (int ji : model_.independent)
        if (model_.joints[ji].nq == 1) {
          iq = model_.joints[ji].iq;
          ++count;
        }
      if (count != 1) fail(n, "grip needs 'joint' (the model has " + std::to_string(count) + " independent joints)");
    }
    const int given = (n["to"] ? 1 : 0) + (n["close"] ? 1 : 0) + (n["open"] ? 1 : 0);
    if (given != 1) fail(n, "grip needs one of 'to: VALUE', 'close: VALUE' or 'open: true'");
    double value = 0;
    if (n["to"]) value = num(n["to"], "grip 'to'");
    if (n["close"]) value = num(n["close"], "grip 'close'");
    if (n["open"]) {
      // Open is the joint's initial value in the robot file (j_value).
      for (int ji : model_.independent)
        if (model_.joints[ji].iq == iq) value = model_.joints[ji].initial;
    }
    m.joints.emplace_back(iq, value);
    common(n, m);
  }

  void read_wait(const YAML::Node& n, Motion& m) const {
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

std::vector<Motion> read_program(const std::string& text, const std::string& source, const Model& model) {
  return ProgramReader(source, model).read(text);
}

}  // namespace klimt
