// klimt simulate MODEL [--program P.yaml [--frame TCP]] [--duration T] [--dt 0.001] [--passive] [--q0 ...]
//                [--controller computed-torque|pd] [--torque-input F.csv | --position-input F.csv]
//                [--integrator euler|rk4] [--csv OUT] [--json]
#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "klimt/trajectory.hpp"

namespace klimt::cli {
namespace {

struct SimulateArgs {
  Globals globals;
  std::string model, program, frame, q0, controller = "computed-torque", integrator, csv, torque_input, position_input;
  double duration = -1, dt = 1e-3, rate = 100;
  bool passive = false, json = false, ground = false;
};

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
  return {{"duration", s.duration},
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
}

int run_simulate(const SimulateArgs& a) {
  const Model m = compile(load_chain(a.model, a.globals));
  if (!(a.dt > 0) || a.dt > 0.1) throw Error("--dt: expected a step in (0, 0.1] s, got " + format_number(a.dt));
  sim::WorldOptions wo;
  wo.dt = a.dt;
  wo.ground = a.ground;
  wo.ground_touches_robot = a.ground;  // there are no objects here: the ground is for the robot
  // A passive run is about free dynamics: RK4 keeps its energy (see sim.hpp).
  wo.integrator = !a.integrator.empty() ? sim::parse_integrator(a.integrator)
                                        : (a.passive ? sim::Integrator::Rk4 : sim::Integrator::Euler);
  sim::SimulationOptions so;
  so.record_rate = a.rate;
  so.controller.kind = a.passive ? sim::ControllerKind::Passive : sim::parse_controller(a.controller);

  Eigen::VectorXd q0 = a.q0.empty() ? m.q_initial : parse_q(m, a.q0);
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
  world.set_state(q0, Eigen::VectorXd::Zero(m.nv));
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
  sub->add_option("--csv", a->csv, "Write the recording as CSV");
  sub->add_flag("--json", a->json, "Print a JSON summary");
  bind_run(sub, action, a, run_simulate);
}

}  // namespace klimt::cli
