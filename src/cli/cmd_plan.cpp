// klimt plan MODEL PROGRAM.yaml [--frame F] [--rate HZ] [--profile P] [--json|--csv] [-o FILE]
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/trajectory.hpp"

namespace klimt::cli {
namespace {

// ROS's trajectory_msgs/JointTrajectory as JSON (time_from_start as builtin_interfaces/Duration).
nlohmann::json to_json(const JointTrajectory& jt) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : jt.points) {
    const double sec = std::floor(p.time_from_start);
    points.push_back({{"positions", p.positions},
                      {"velocities", p.velocities},
                      {"accelerations", p.accelerations},
                      {"time_from_start", {{"sec", static_cast<long>(sec)}, {"nanosec", std::lround((p.time_from_start - sec) * 1e9)}}}});
  }
  return {{"joint_names", jt.joint_names}, {"points", points}};
}

std::string to_csv(const JointTrajectory& jt) {
  std::ostringstream out;
  out.precision(17);
  out << "time";
  for (const char* kind : {"q", "qd", "qdd"})
    for (const auto& n : jt.joint_names) out << ',' << kind << ':' << n;
  out << '\n';
  for (const auto& p : jt.points) {
    out << p.time_from_start;
    for (const auto* v : {&p.positions, &p.velocities, &p.accelerations})
      for (double x : *v) out << ',' << x;
    out << '\n';
  }
  return out.str();
}

struct PlanArgs {
  Globals globals;
  std::string model, program, frame, profile = "trapezoidal", output;
  double rate = 100;
  bool json = false, csv = false;
};

int run_plan(const PlanArgs& a) {
  const Model m = compile(load_chain(a.model, a.globals));
  const std::vector<Motion> motions = read_program(read_text_file(a.program), a.program, m);
  PlanOptions opt;
  opt.frame = a.frame;
  opt.rate = std::max(a.rate, 250.0);  // IK of Cartesian motions at least at 250 Hz
  opt.profile = a.profile == "double-s"  ? ProfileKind::DoubleS
                : a.profile == "quintic" ? ProfileKind::Quintic
                                         : ProfileKind::Trapezoidal;
  const Trajectory tr = plan(m, motions, m.q_initial, opt);
  const JointTrajectory jt = sample_joint_trajectory(m, tr, a.rate);
  std::string text;
  if (a.json) {
    text = to_json(jt).dump(1) + "\n";
  } else if (a.csv) {
    text = to_csv(jt);
  } else {
    std::ostringstream s;
    s << "planned " << motions.size() << " motions, " << tr.duration() << " s, " << jt.points.size() << " samples at "
      << a.rate << " Hz\n";
    for (const auto& span : tr.spans())
      s << "  " << span.label << ": start " << span.start << " s, duration " << span.duration << " s\n";
    text = s.str();
  }
  if (a.output.empty()) {
    std::cout << text;
  } else {
    write_file_atomically(a.output, text);
  }
  return 0;
}

}  // namespace

void add_plan(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("plan", "Plan a program of motions into a joint trajectory");
  auto a = std::make_shared<PlanArgs>();
  sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
  sub->add_option("PROGRAM", a->program, "Program: a YAML list of ptp, lin, circ, grip and wait motions")->required();
  sub->add_option("--frame", a->frame, "TCP of Cartesian motions (default: the first RTCP)");
  sub->add_option("--rate", a->rate, "Samples per second of the output (default 100)")->check(CLI::PositiveNumber);
  sub->add_option("--profile", a->profile, "trapezoidal, double-s or quintic")
      ->check(CLI::IsMember({"trapezoidal", "double-s", "quintic"}));
  auto* j = sub->add_flag("--json", a->json, "Write the trajectory as JointTrajectory JSON");
  auto* c = sub->add_flag("--csv", a->csv, "Write the trajectory as CSV");
  j->excludes(c);
  sub->add_option("-o,--output", a->output, "Write to FILE instead of standard output");
  bind_run(sub, action, a, run_plan);
}

}  // namespace klimt::cli
