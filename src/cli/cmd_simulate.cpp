// klimt simulate MODEL [--program P.yaml [--frame TCP]] [--duration T] [--dt 0.001] [--passive] [--q0 ...]
//                [--controller computed-torque|pd] [--torque-input F.csv | --position-input F.csv]
//                [--integrator euler|rk4] [--csv OUT] [--json]
//                [--floating-base [--base-xyz X,Y,Z]] [--gravity GX,GY,GZ] [--qd0 NAME=V,...] [--ground]
#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli/common.hpp"
#include "klimt/configuration.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "klimt/trajectory.hpp"

namespace klimt::cli {
namespace {

struct SimulateArgs {
  Globals globals;
  std::string model, program, frame, q0, controller = "computed-torque", integrator, csv, torque_input, position_input;
  std::string base_xyz, gravity, qd0;
  double duration = -1, dt = 1e-3, rate = 100;
  bool passive = false, json = false, ground = false, floating_base = false;
};

Eigen::Vector3d parse_vector3(const std::string& text, const char* option) {
  const std::vector<double> v = parse_numbers(text, option);
  if (v.size() != 3) throw Error(std::string(option) + ": expected three numbers X,Y,Z, got " + std::to_string(v.size()));
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// --qd0 NAME=V,...: initial velocities of one-coordinate joints; the rest start at rest.
Eigen::VectorXd parse_qd0(const Model& m, const std::string& spec) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(m.nv);
  if (spec.empty()) return v;
  for (const std::string& item : split(spec, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw Error("--qd0: '" + item + "' is not NAME=VALUE");
    const std::string name = item.substr(0, eq);
    const JointInfo& j = m.joints[require_joint(m, name, "--qd0")];
    if (j.iv < 0) throw Error("--qd0: joint '" + name + "' is dependent; give the joints it depends on");
    if (j.nv != 1) throw Error("--qd0: joint '" + name + "' is floating; its velocity starts at zero");
    v[j.iv] = parse_finite(item.substr(eq + 1), "--qd0 " + name);
  }
  return v;
}

nlohmann::json summary_json(const sim::Summary& s, const sim::World& world, const std::string& controller) {
  nlohmann::json joints = nlohmann::json::object();
  for (size_t i = 0; i < s.joints.size(); ++i) {
    nlohmann::json j = {{"max_tracking_error", s.max_tracking_error[i]},
                        {"max_torque", s.max_torque[i]},
                        {"rms_torque", s.rms_torque[i]}};
    if (std::isfinite(s.effort_limit[i])) j["effort_limit"] = s.effort_limit[i];
    joints[s.joints[i]] = j;
  }
  const sim::World::Stats st = world.stats();
  nlohmann::json out = {{"duration", s.duration},
          {"steps", s.steps},
          {"wall_time", s.wall_time},
          {"real_time_factor", s.wall_time > 0 ? s.duration / s.wall_time : 0.0},
          {"controller", controller},
          {"integrator", to_string(world.options().integrator)},
          {"joints", joints},
          {"saturations", s.saturations},
          {"max_coupling_residual", s.max_coupling_residual},
          {"max_closure_residual", s.max_closure_residual},
          {"contact_samples", s.contact_samples},
          {"energy", {{"start", s.energy_start}, {"end", s.energy_end}, {"max_relative_drift", s.max_energy_drift}}},
          {"multibody",
           {{"links", st.links},
            {"colliders", st.colliders},
            {"gear_constraints", st.gear_constraints},
            {"coupling_constraints", st.coupling_constraints},
            {"closure_constraints", st.closure_constraints},
            {"limit_constraints", st.limit_constraints}}}};
  // A floating robot: where its root ended, and its centre of mass and momentum there.
  for (const JointInfo& j : world.model().joints)
    if (j.type == JointType::Floating) {
      const Eigen::VectorXd b = world.q_all().segment<7>(j.iq_all);
      const sim::World::Momentum mo = world.momentum();
      auto vec = [](const Eigen::Vector3d& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); };
      out["base"] = {{"link", world.model().bodies[j.body].name},
                     {"xyz", {b[0], b[1], b[2]}},
                     {"quat_wxyz", {b[3], b[4], b[5], b[6]}}};
      out["com"] = vec(mo.com);
      out["momentum"] = {{"linear", vec(mo.p)}, {"angular", vec(mo.L)}};
    }
  return out;
}

int run_simulate(const SimulateArgs& a) {
  if (!a.base_xyz.empty() && !a.floating_base) throw Error("--base-xyz: goes with --floating-base");
  Chain chain = load_chain(a.model, a.globals);
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();
  if (a.floating_base) base_pose = free_root(chain);
  if (!a.base_xyz.empty()) base_pose.translation() = parse_vector3(a.base_xyz, "--base-xyz");
  const Model m = compile(chain);
  if (!(a.dt > 0) || a.dt > 0.1) throw Error("--dt: expected a step in (0, 0.1] s, got " + format_number(a.dt));
  sim::WorldOptions wo;
  wo.dt = a.dt;
  if (!a.gravity.empty()) wo.gravity = parse_vector3(a.gravity, "--gravity");
  wo.ground = a.ground;
  wo.ground_touches_robot = a.ground;  // there are no objects here: the ground is for the robot
  // A passive run is about free dynamics: RK4 keeps its energy (see sim.hpp).
  wo.integrator = !a.integrator.empty() ? sim::parse_integrator(a.integrator)
                                        : (a.passive ? sim::Integrator::Rk4 : sim::Integrator::Euler);
  sim::SimulationOptions so;
  so.record_rate = a.rate;
  so.controller.kind = a.passive ? sim::ControllerKind::Passive : sim::parse_controller(a.controller);

  Eigen::VectorXd q0 = a.q0.empty() ? m.q_initial : parse_q(m, a.q0);
  const Eigen::VectorXd qd0 = parse_qd0(m, a.qd0);
  // The freed root starts where its base stood (or at --base-xyz).
  for (int ji : m.independent)
    if (a.floating_base && m.joints[ji].type == JointType::Floating) {
      const JointInfo& j = m.joints[ji];
      const Eigen::Quaterniond r(base_pose.linear());
      q0.segment<3>(j.iq) = base_pose.translation();
      q0.segment<4>(j.iq + 3) << r.w(), r.x(), r.y(), r.z();
    }
  std::optional<Trajectory> trajectory;
  std::optional<sim::JointInput> input;
  double duration = a.duration;
  if (!a.program.empty()) {
    if (a.passive) throw Error("--program and --passive: a passive run follows no program");
    PlanOptions po;
    po.frame = a.frame;
    po.rate = 1.0 / a.dt;
    trajectory = plan(m, read_program(read_text_file(a.program), a.program, m), q0, po);
    if (duration < 0) duration = trajectory->duration() + 0.5;
  }
  if (!a.torque_input.empty() || !a.position_input.empty()) {
    const bool torque = !a.torque_input.empty();
    const std::string& path = torque ? a.torque_input : a.position_input;
    input = sim::read_joint_input(read_text_file(path), path, m,
                                  torque ? sim::JointInput::Kind::Torque : sim::JointInput::Kind::Position);
    if (duration < 0) duration = input->t.back();
  }
  if (duration < 0) duration = 1.0;
  if (!std::isfinite(duration) || duration > 3600)
    throw Error("--duration: expected at most 3600 s, got " + format_number(duration));

  sim::World world(m, wo);
  world.set_state(q0, qd0);
  sim::Simulation s(world, so);
  if (trajectory) s.follow(&*trajectory);
  if (input) s.follow(&*input);
  int code = 0;
  try {
    s.run_until(duration);
  } catch (const sim::DivergenceError& e) {
    std::cerr << "error: " << a.model << ": " << e.what() << "\n";
    code = 1;
  }
  if (!a.csv.empty()) write_file_atomically(a.csv, s.recording().csv());
  const sim::Summary summary = s.summary();
  if (a.json) {
    std::cout << summary_json(summary, world, to_string(so.controller.kind)).dump(1) << "\n";
  } else {
    std::cout << "simulated " << summary.duration << " s in " << summary.steps << " steps (" << summary.wall_time
              << " s wall, " << to_string(so.controller.kind) << ", " << to_string(wo.integrator) << ")\n";
    for (size_t i = 0; i < summary.joints.size(); ++i)
      std::cout << "  " << summary.joints[i] << ": max tracking error " << summary.max_tracking_error[i]
                << ", max torque " << summary.max_torque[i] << "\n";
    std::cout << "  saturations " << summary.saturations << ", max coupling residual "
              << summary.max_coupling_residual << ", energy " << summary.energy_start << " -> "
              << summary.energy_end << " J\n";
  }
  return code;
}

}  // namespace

void add_simulate(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("simulate", "Simulate a robot physically (Bullet) along a program, or passively");
  auto a = std::make_shared<SimulateArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
  sub->add_option("--program", a->program, "Program to follow: a YAML list of motions (as for `klimt plan`)");
  sub->add_option("--frame", a->frame, "TCP of the program's Cartesian motions (default: the first RTCP)");
  sub->add_option("--duration", a->duration, "Simulated seconds (default: the program's length + 0.5 s, else 1 s)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--dt", a->dt, "Step in seconds (default 0.001)");
  sub->add_flag("--passive", a->passive, "No control: the robot swings freely (RK4 unless --integrator)");
  sub->add_option("--q0", a->q0, "Initial joint values: V1,V2,... or NAME=V,...");
  sub->add_option("--controller", a->controller, "computed-torque (default) or pd")
      ->check(CLI::IsMember({"computed-torque", "pd"}));
  sub->add_option("--integrator", a->integrator, "euler (default) or rk4")->check(CLI::IsMember({"euler", "rk4"}));
  auto* ti = sub->add_option("--torque-input", a->torque_input, "CSV of joint torques over time (header t,NAME,...)");
  auto* pi = sub->add_option("--position-input", a->position_input,
                             "CSV of joint positions over time to follow (header t,NAME,...)");
  ti->excludes(pi);
  sub->add_option("--rate", a->rate, "Recorded samples per second (default 100; 0: every step)")
      ->check(CLI::NonNegativeNumber);
  sub->add_flag("--ground", a->ground, "Add a ground plane at z = 0 that the robot's links collide with");
  sub->add_flag("--floating-base", a->floating_base,
                "Free the robot from its base (legged and mobile robots): its root link gets a floating joint");
  sub->add_option("--base-xyz", a->base_xyz, "With --floating-base: the root link's initial position X,Y,Z (m)");
  sub->add_option("--gravity", a->gravity, "Gravity GX,GY,GZ in m/s^2 (default 0,0,-9.80665)");
  sub->add_option("--qd0", a->qd0, "Initial joint velocities NAME=V,... (the others start at rest)");
  sub->add_option("--csv", a->csv, "Write the recording as CSV");
  sub->add_flag("--json", a->json, "Print a JSON summary");
  bind_run(sub, action, a, run_simulate);
}

}  // namespace klimt::cli
