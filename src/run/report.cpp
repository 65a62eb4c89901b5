// report.json: per program entry and overall, the tracking errors and torques per joint against
// their limits, limit and saturation events, contacts; grasps and where their objects ended;
// step-response figures; the video; wall time and real-time factor.
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "klimt/response.hpp"
#include "run/internal.hpp"
#include "run/stages.hpp"

namespace klimt::run {
namespace {

using nlohmann::json;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json xyz(const Eigen::Vector3d& p) { return json::array({p.x(), p.y(), p.z()}); }

// Samples [first, last) of the recording that lie in [t0, t1].
std::pair<size_t, size_t> samples_in(const sim::Recording& r, double t0, double t1) {
  const double eps = 1e-9;
  const size_t first = std::lower_bound(r.t.begin(), r.t.end(), t0 - eps) - r.t.begin();
  const size_t last = std::upper_bound(r.t.begin(), r.t.end(), t1 + eps) - r.t.begin();
  return {first, std::max(first, last)};
}

struct LimitEvent {
  double t;
  std::string joint, kind;
  double value, limit;
};

// Position limits reached (within 1 mrad or 1 mm) and velocity limits exceeded (by 5 %), one
// event per joint and kind while it lasts.
std::vector<LimitEvent> limit_events(const Model& m, const sim::Recording& r) {
  std::vector<LimitEvent> events;
  const size_t n = m.joints.size();
  std::vector<int> in_position(n, 0), in_velocity(n, 0);
  for (size_t k = 0; k < r.t.size(); ++k)
    for (size_t j = 0; j < n; ++j) {
      const JointInfo& ji = m.joints[j];
      const double q = r.q[k][j], qd = r.qd[k][j];
      const bool low = std::isfinite(ji.lower) && q <= ji.lower + 1e-3, high = std::isfinite(ji.upper) && q >= ji.upper - 1e-3;
      if ((low || high) && !in_position[j]) events.push_back({r.t[k], r.joints[j], "position", q, low ? ji.lower : ji.upper});
      in_position[j] = low || high;
      const bool fast = std::isfinite(ji.velocity) && std::abs(qd) > 1.05 * ji.velocity;
      if (fast && !in_velocity[j]) events.push_back({r.t[k], r.joints[j], "velocity", qd, ji.velocity});
      in_velocity[j] = fast;
    }
  return events;
}

bool is_robot(const std::string& body) { return body.rfind("link ", 0) == 0; }

// How far above its start (m) a grasped object must go for the grasp to count as held.
constexpr double kHeldLift = 0.005;

// The figures of one stretch of the run.
// Joints without a controller (PD with kp and kd 0 from the scene's gains: a passive knee that a
// loop closure moves): their error against the plan is the linkage's motion, not a tracking
// error. By Model::joints index.
std::vector<bool> passive_joints(const RunData& d) {
  const Model& m = d.assembly->model;
  std::vector<bool> passive(m.joints.size(), false);
  const sim::ControllerOptions c = controller_options(*d.scene, *d.assembly);
  if (c.kind != sim::ControllerKind::Pd) return passive;
  const sim::Gains g = sim::default_gains(m, c, c.q_gains);
  for (size_t j = 0; j < m.joints.size(); ++j) {
    const JointInfo& ji = m.joints[j];
    if (ji.iv < 0 || ji.type == JointType::Floating) continue;
    passive[j] = g.kp[ji.iv] == 0 && g.kd[ji.iv] == 0;
  }
  return passive;
}

json interval(const RunData& d, double t0, double t1, double wall, const std::vector<LimitEvent>& limits) {
  const Model& m = d.assembly->model;
  const std::vector<bool> passive = passive_joints(d);
  const sim::Recording& r = d.recording;
  const auto [first, last] = samples_in(r, t0, t1);
  const size_t n = m.joints.size();
  std::vector<double> max_err(n, 0), max_tau(n, 0), sum_tau2(n, 0);
  for (size_t k = first; k < last; ++k)
    for (size_t j = 0; j < n; ++j) {
      max_err[j] = std::max(max_err[j], std::abs(r.q[k][j] - r.qref[k][j]));
      max_tau[j] = std::max(max_tau[j], std::abs(r.tau[k][j]));
      sum_tau2[j] += r.tau[k][j] * r.tau[k][j];
    }
  const double count = static_cast<double>(last - first);
  json joints = json::array();
  double worst_error = 0, worst_ratio = 0;
  bool within = true;
  for (size_t j = 0; j < n; ++j) {
    const JointInfo& ji = m.joints[j];
    json jj = {{"name", r.joints[j]}, {"max_tracking_error", max_err[j]}};
    if (passive[j]) jj["passive"] = true;  // its error is left out of the interval's worst
    else worst_error = std::max(worst_error, max_err[j]);
    if (ji.iv >= 0) {
      jj["max_torque"] = max_tau[j];
      jj["rms_torque"] = count > 0 ? std::sqrt(sum_tau2[j] / count) : 0.0;
      jj["effort_limit"] = number(ji.effort);
      if (std::isfinite(ji.effort) && ji.effort > 0) {
        jj["torque_ratio"] = max_tau[j] / ji.effort;
        worst_ratio = std::max(worst_ratio, max_tau[j] / ji.effort);
        within = within && max_tau[j] <= ji.effort * (1 + 1e-9);
      }
    } else {
      jj["dependent"] = true;  // moved by its coupling; its force comes from the joint it follows
    }
    joints.push_back(jj);
  }
  json lim = json::array();
  for (const LimitEvent& e : limits)
    if (e.t >= t0 - 1e-9 && e.t <= t1 + 1e-9)
      lim.push_back({{"t", e.t}, {"joint", e.joint}, {"kind", e.kind}, {"value", e.value}, {"limit", e.limit}});
  json sat = json::array();
  for (const sim::Recording::Saturation& s : r.saturations)
    if (s.t >= t0 - 1e-9 && s.t <= t1 + 1e-9)
      sat.push_back({{"t", s.t}, {"joint", s.joint}, {"tau_wanted", s.tau_wanted}, {"limit", s.limit}});
  // Contacts by pair of bodies.
  struct Pair {
    long samples = 0;
    double max_force = 0;
  };
  std::map<std::pair<std::string, std::string>, Pair> pairs;
  long contact_samples = 0;
  double max_force = 0;
  for (size_t k = first; k < last && k < r.contacts.size(); ++k) {
    if (!r.contacts[k].empty()) ++contact_samples;
    std::map<std::pair<std::string, std::string>, double> here;
    for (const sim::Contact& c : r.contacts[k]) {
      auto key = std::minmax(c.body_a, c.body_b);
      here[{key.first, key.second}] = std::max(here[{key.first, key.second}], c.normal_force);
    }
    for (const auto& [key, f] : here) {
      Pair& p = pairs[key];
      ++p.samples;
      p.max_force = std::max(p.max_force, f);
      max_force = std::max(max_force, f);
    }
  }
  json pj = json::array();
  for (const auto& [key, p] : pairs)
    pj.push_back({{"a", key.first}, {"b", key.second}, {"samples", p.samples}, {"max_normal_force", p.max_force}});
  const double duration = t1 - t0;
  return {{"duration", duration},
          {"wall_time", wall},
          {"real_time_factor", wall > 0 ? json(duration / wall) : json(nullptr)},
          {"max_tracking_error", worst_error},
          {"max_torque_ratio", worst_ratio},
          {"torque_within_limits", within},
          {"joints", joints},
          {"limit_events", lim},
          {"saturation_events", sat},
          {"contacts", {{"samples", contact_samples}, {"max_normal_force", max_force}, {"pairs", pj}}}};
}

// The textbook figures of a step of y at t0 (the response runs until t1) against its final value:
// response::step_metrics, the one computation of them.
json response(const std::vector<double>& t, const std::vector<double>& y, double t0, double t1, double target) {
  const klimt::response::StepMetrics m = klimt::response::step_metrics(t, y, t0, t1, target);
  auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  return {{"from", m.from},          {"to", m.to},
          {"final", m.final},        {"steady_state_error", m.steady_state_error},
          {"rise_time", opt(m.rise_time)}, {"peak_time", opt(m.peak_time)},
          {"overshoot", std::abs(m.final - m.from) < 1e-12 ? json(nullptr) : opt(m.overshoot)},
          {"settling_time", opt(m.settling_time)}};
}

json step_responses(const RunData& d) {
  const Model& m = d.assembly->model;
  const ScenePlan& plan = *d.plan;
  const sim::Recording& r = d.recording;
  json out = json::array();
  auto column = [&](int joint, bool error) {
    std::vector<double> y;
    for (size_t k = 0; k < r.t.size(); ++k) y.push_back(error ? r.q[k][joint] - r.qref[k][joint] : r.q[k][joint]);
    return y;
  };
  auto joint_of_iq = [&](int iq) {
    for (size_t j = 0; j < m.joints.size(); ++j)
      if (m.joints[j].iq == iq && m.joints[j].nq == 1) return static_cast<int>(j);
    return -1;
  };
  // The end of the stretch that starts at t: the next step or detach, else the end of the run.
  auto until = [&](double t) {
    double end = d.duration;
    for (const ScenePlan::Step& s : plan.steps)
      if (s.t > t + 1e-9) end = std::min(end, s.t);
    for (const ScenePlan::Event& e : plan.events)
      if (e.t > t + 1e-9) end = std::min(end, e.t);
    return end;
  };
  for (const ScenePlan::Step& s : plan.steps) {
    json joints = json::array();
    const double t1 = until(s.t);
    for (size_t k = 0; k < s.iq.size(); ++k) {
      if (std::abs(s.to[k] - s.from[k]) < 1e-12) continue;
      const int j = joint_of_iq(s.iq[k]);
      json jr = response(r.t, column(j, false), s.t, t1, s.to[k]);
      jr["joint"] = r.joints[j];
      joints.push_back(jr);
    }
    out.push_back({{"entry", plan.entries[s.entry].label}, {"kind", "step"}, {"t", s.t}, {"joints", joints}});
  }
  // A payload dropped (detached) during a program of steps: the response of the tracking error.
  if (!plan.steps.empty() || !plan.has_trajectory)
    for (const ScenePlan::Event& e : plan.events) {
      if (e.attach) continue;
      const double t1 = until(e.t);
      json joints = json::array();
      for (int ji : m.independent) {
        if (m.joints[ji].nq != 1) continue;
        // The tracking error responds; its target is zero.
        json jr = response(r.t, column(ji, true), e.t, t1, 0.0);
        if (std::abs(jr["from"].get<double>() - jr["final"].get<double>()) < 1e-5) continue;  // it did not feel the payload
        jr["joint"] = r.joints[ji];
        joints.push_back(jr);
      }
      out.push_back({{"entry", plan.entries[e.entry].label}, {"kind", "payload_drop"}, {"t", e.t}, {"joints", joints}});
    }
  return out;
}

// Grasps and objects: where each object ended against where the program put it.
void objects(const RunData& d, json& report) {
  const Scene& scene = *d.scene;
  const ScenePlan& plan = *d.plan;
  const sim::Recording& r = d.recording;
  auto lift = [&](int o, double t0, double t1) {
    double z = -kInf;
    for (size_t k = 0; k < r.t.size() && k < d.object_positions.size(); ++k)
      if (r.t[k] >= t0 - 1e-9 && r.t[k] <= t1 + 1e-9) z = std::max(z, d.object_positions[k][o].z());
    return std::isfinite(z) ? z - d.object_start[o].translation().z() : 0.0;
  };
  // The robot links that touched object o between t0 and t1 (sorted, each once).
  auto touching_links = [&](int o, double t0, double t1) {
    // sim.hpp names bodies "object NAME"; the simulation writes "object 'NAME'": both count.
    const std::string name = "object " + scene.objects[o].spec.name, quoted = "object '" + scene.objects[o].spec.name + "'";
    std::vector<std::string> links;
    for (size_t k = 0; k < r.t.size() && k < r.contacts.size(); ++k) {
      if (r.t[k] < t0 - 1e-9 || r.t[k] > t1 + 1e-9) continue;
      for (const sim::Contact& c : r.contacts[k]) {
        if ((c.body_a == name || c.body_a == quoted) && is_robot(c.body_b)) links.push_back(c.body_b);
        if ((c.body_b == name || c.body_b == quoted) && is_robot(c.body_a)) links.push_back(c.body_a);
      }
    }
    std::sort(links.begin(), links.end());
    links.erase(std::unique(links.begin(), links.end()), links.end());
    return links;
  };
  json grasps = json::array();
  bool all = true;
  int checked = 0;
  std::vector<bool> placed(scene.objects.size(), false);
  for (const ScenePlan::Grasp& g : plan.grasps) {
    const SceneObject& o = scene.objects[g.object];
    const double t_open = g.t_open >= 0 ? g.t_open : d.duration;
    const Eigen::Vector3d expected = o.place ? *o.place : g.expected;
    const Eigen::Vector3d final_p = d.object_end[g.object].translation();
    const double err = (final_p - expected).norm();
    const bool attach = g.entry_close >= 0 && scene.program[g.entry_close].kind == SceneStep::Kind::Attach;
    // Held: the object went up with the gripper (at least kHeldLift above where it started),
    // gripped by two robot links or more (fingers, or a finger and the palm) or by suction. One
    // link pushing it, or a grip that never lifts it, is not a hold.
    const double lifted = lift(g.object, g.t_close, t_open);
    const std::vector<std::string> links = touching_links(g.object, g.t_close - 0.05, t_open);
    const bool gripped = attach || links.size() >= 2;
    const bool held = gripped && lifted >= kHeldLift;
    const bool ok = held && err <= o.place_tolerance;
    grasps.push_back({{"object", o.spec.name},
                      {"robot", g.robot},
                      {"close_entry", plan.entries[g.entry_close].label},
                      {"open_entry", g.entry_open >= 0 ? json(plan.entries[g.entry_open].label) : json(nullptr)},
                      {"t_close", g.t_close},
                      {"t_open", g.t_open >= 0 ? json(g.t_open) : json(nullptr)},
                      {"mechanism", attach ? "suction" : "fingers"},
                      {"held", held},
                      {"gripped_by", links},
                      {"max_lift", lifted},
                      {"expected_xyz", xyz(expected)},
                      {"expected_from", o.place ? "place" : "program"},
                      {"final_xyz", xyz(final_p)},
                      {"place_error", err},
                      {"tolerance", o.place_tolerance},
                      {"success", ok}});
    all = all && ok;
    ++checked;
    placed[g.object] = true;
  }
  json objs = json::array();
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& o = scene.objects[i];
    const Eigen::Vector3d p0 = d.object_start[i].translation(), p1 = d.object_end[i].translation();
    json oj = {{"name", o.spec.name},
               {"static", o.spec.mass == 0},
               {"start_xyz", xyz(p0)},
               {"final_xyz", xyz(p1)},
               {"displacement", (p1 - p0).norm()},
               {"max_lift", lift(static_cast<int>(i), 0, d.duration)},
               {"touched_by_robot", !touching_links(static_cast<int>(i), 0, d.duration).empty()}};
    if (o.place) {
      const double err = (p1 - *o.place).norm();
      oj["place_xyz"] = xyz(*o.place);
      oj["place_error"] = err;
      oj["place_success"] = err <= o.place_tolerance;
      if (!placed[i]) {
        all = all && err <= o.place_tolerance;
        ++checked;
      }
    }
    objs.push_back(oj);
  }
  report["grasps"] = grasps;
  report["objects"] = objs;
  report["grasp_success"] = checked ? json(all) : json(nullptr);
}

// A free robot's base over the run: where it started and ended (world xyz) and its lowest and
// highest z; null for a fixed robot.
json free_base(const sim::Recording& rec, int joint) {
  for (const sim::Recording::Base& b : rec.bases) {
    if (b.joint != joint || b.pose.empty()) continue;
    double lo = b.pose.front()[2], hi = lo;
    for (const auto& x : b.pose) lo = std::min(lo, x[2]), hi = std::max(hi, x[2]);
    const auto xyz = [](const Eigen::Matrix<double, 7, 1>& x) { return json{x[0], x[1], x[2]}; };
    return {{"start", xyz(b.pose.front())}, {"end", xyz(b.pose.back())}, {"lowest_z", lo}, {"highest_z", hi}};
  }
  return nullptr;
}

}  // namespace

std::string report_json(const RunData& d) {
  const Scene& scene = *d.scene;
  const Assembly& a = *d.assembly;
  const Model& m = a.model;
  const ScenePlan& plan = *d.plan;
  json report;
  report["scene"] = scene.name;
  report["source"] = scene.source;
  report["duration"] = d.duration;
  report["wall_time"] = d.wall_time;
  report["real_time_factor"] = d.wall_time > 0 ? json(d.duration / d.wall_time) : json(nullptr);
  report["program_duration"] = plan.duration;
  report["settle"] = d.duration - plan.duration;
  report["dt"] = d.dt;
  report["steps"] = d.steps;
  report["controller"] = sim::to_string(scene.simulation.controller);

  json robots = json::array();
  for (const AssembledRobot& r : a.robots) {
    json names = json::array();
    for (int j : r.joints) names.push_back(a.joint_labels[j]);
    robots.push_back({{"name", r.name},
                      {"model", scene.find_robot(r.name)->model},
                      {"mounted_on", r.host.empty() ? json(nullptr) : json(r.host)},
                      {"tcp", r.tcp.valid() ? json(r.tcp_name) : json(nullptr)},
                      {"joints", names},
                      {"free_base", free_base(d.recording, r.floating)}});
  }
  report["robots"] = robots;
  json joints = json::array();
  for (const JointInfo& j : m.joints)
    joints.push_back({{"name", a.joint_labels[&j - m.joints.data()]},
                      {"type", to_string(j.type)},
                      {"dependent", j.iq < 0},
                      {"lower", number(j.lower)},
                      {"upper", number(j.upper)},
                      {"velocity_limit", number(j.velocity)},
                      {"effort_limit", number(j.effort)}});
  report["joints"] = joints;

  const std::vector<LimitEvent> limits = limit_events(m, d.recording);
  report["overall"] = interval(d, 0, d.duration, d.wall_time, limits);
  json motions = json::array();
  for (size_t i = 0; i < plan.entries.size(); ++i) {
    const ScenePlan::Entry& e = plan.entries[i];
    json mj = interval(d, e.start, e.start + e.duration, d.entry_wall[i], limits);
    mj["label"] = e.label;
    mj["kind"] = e.kind;
    mj["robot"] = e.robot.empty() ? json(nullptr) : json(e.robot);
    mj["start"] = e.start;
    motions.push_back(mj);
  }
  report["motions"] = motions;
  report["settling"] = interval(d, plan.duration, d.duration, d.settle_wall, limits);
  objects(d, report);
  if (!plan.steps.empty()) report["step_response"] = step_responses(d);
  report["video"] = d.video ? json{{"file", d.files.empty() ? json(nullptr) : json(d.files.front())},
                                   {"frames", d.frames},
                                   {"fps", d.fps},
                                   {"duration", d.frames / d.fps},
                                   {"width", d.width},
                                   {"height", d.height}}
                            : json(nullptr);
  const sim::Summary& s = d.summary;
  report["residuals"] = {{"coupling", s.max_coupling_residual}, {"closure", s.max_closure_residual}};
  // The actuators' work, sum over joints of |tau q'| integrated over the recorded samples: what a
  // sweep compares as "energy".
  double work = 0;
  const sim::Recording& rec = d.recording;
  for (size_t k = 0; k + 1 < rec.t.size(); ++k)
    work += rec.tau[k].cwiseProduct(rec.qd[k]).cwiseAbs().sum() * (rec.t[k + 1] - rec.t[k]);
  report["energy"] = {{"start", s.energy_start}, {"end", s.energy_end}, {"actuator", work}};
  report["files"] = d.files;
  return report.dump(1) + "\n";
}

}  // namespace klimt::run
