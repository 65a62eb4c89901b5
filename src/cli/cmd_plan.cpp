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

}  // namespace

void add_plan(CLI::App& app, Globals& globals, Action& action) {
  auto* sub = app.add_subcommand("plan", "Plan a program of motions into a joint trajectory");
  auto model = std::make_shared<std::string>();
  auto program = std::make_shared<std::string>();
  auto frame = std::make_shared<std::string>();
  auto rate = std::make_shared<double>(100);
  auto profile = std::make_shared<std::string>("trapezoidal");
  auto json = std::make_shared<bool>(false);
  auto csv = std::make_shared<bool>(false);
  auto output = std::make_shared<std::string>();
  sub->add_option("MODEL", *model, "Robot file (.urdf or .yaml)")->required();
  sub->add_option("PROGRAM", *program, "Program: a YAML list of ptp, lin, circ, grip and wait motions")->required();
  sub->add_option("--frame", *frame, "TCP of Cartesian motions (default: the first RTCP)");
  sub->add_option("--rate", *rate, "Samples per second of the output (default 100)")->check(CLI::PositiveNumber);
  sub->add_option("--profile", *profile, "trapezoidal, double-s or quintic")->check(CLI::IsMember({"trapezoidal", "double-s", "quintic"}));
  auto* j = sub->add_flag("--json", *json, "Write the trajectory as JointTrajectory JSON");
  auto* c = sub->add_flag("--csv", *csv, "Write the trajectory as CSV");
  j->excludes(c);
  sub->add_option("-o,--output", *output, "Write to FILE instead of standard output");
  add_package_path(sub, globals);
  sub->callback([=, &globals, &action] {
    action = [=, &globals] {
      const Model m = compile(load_chain(*model, globals));
      const std::vector<Motion> motions = read_program(read_text_file(*program), *program, m);
      PlanOptions opt;
      opt.frame = *frame;
      opt.rate = std::max(*rate, 250.0);  // IK of Cartesian motions at least at 250 Hz
      opt.profile = *profile == "double-s" ? ProfileKind::DoubleS : *profile == "quintic" ? ProfileKind::Quintic
                                                                                         : ProfileKind::Trapezoidal;
      const Trajectory tr = plan(m, motions, m.q_initial, opt);
      const JointTrajectory jt = sample_joint_trajectory(m, tr, *rate);
      std::string text;
      if (*json) {
        text = to_json(jt).dump(1) + "\n";
      } else if (*csv) {
        text = to_csv(jt);
      } else {
        std::ostringstream s;
        s << "planned " << motions.size() << " motions, " << tr.duration() << " s, " << jt.points.size() << " samples at "
          << *rate << " Hz\n";
        for (const auto& span : tr.spans())
          s << "  " << span.label << ": start " << span.start << " s, duration " << span.duration << " s\n";
        text = s.str();
      }
      if (output->empty()) {
        std::cout << text;
      } else {
        write_file_atomically(*output, text);
      }
      return 0;
    };
  });
}

}  // namespace klimt::cli
