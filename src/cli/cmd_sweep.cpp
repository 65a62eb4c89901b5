// klimt sweep SWEEP.yaml [-j N] [-o DIR] [--no-video] [--no-plots] [--resume] [--timeout S] [--max-memory MB] [--json | --quiet]
// klimt compare SCENE --robots A.yaml,B.yaml [--robot NAME] [--grippers X.yaml,...] [--gripper NAME] [same options]
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/sweep.hpp"

namespace klimt::cli {
namespace {

struct SweepArgs {
  Globals globals;
  std::string file, output;
  int jobs = 0;
  double timeout = 0, max_memory = 0;
  bool no_video = false, no_plots = false, resume = false, json = false, quiet = false;
  // compare
  std::string robots, robot, grippers, gripper;
};

// Under mpirun every rank runs this; only rank 0 speaks.
bool speaking_rank() {
  for (const char* var : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* v = std::getenv(var)) return std::atoi(v) == 0;
  return true;
}

int run_it(const sweep::Sweep& s, const SweepArgs& a) {
  sweep::SweepOptions o;
  o.output_dir = a.output;
  o.jobs = a.jobs;
  o.resume = a.resume;
  o.video = !a.no_video;
  o.plots = !a.no_plots;
  o.timeout_s = a.timeout;
  o.max_memory_mb = a.max_memory;
  o.load.package_path = a.globals.package_path;
  // Each variant in a forked child of this process, without starting klimt again.
  o.in_process = run_command_line;
  const bool talk = speaking_rank() && !a.quiet && !a.json;
  if (talk) {
    std::fprintf(stderr, "%s: %zu variants of %s\n", s.name.c_str(), s.variants.size(), s.scene.c_str());
    o.progress = [](const sweep::Progress& p) {
      std::fprintf(stderr, "[%d/%d] %s\n", p.done, p.total, p.last.c_str());
    };
  }
  const sweep::SweepResult r = sweep::run_sweep(s, o);
  if (!speaking_rank()) return 0;
  if (a.json) std::cout << r.results_json;
  else if (!a.quiet) {
    const nlohmann::json j = nlohmann::json::parse(r.results_json);
    std::printf("%s: %d variants, %d ok, %d failed", s.name.c_str(), r.total, r.ok, r.failed);
    if (r.skipped) std::printf(" (%d kept from before)", r.skipped);
    std::printf(", %.1f s\n", j["wall_time"].get<double>());
    for (const auto& v : j["variants"])
      if (v["rank"] == 1) {
        std::string values;
        for (const auto& [k, x] : v["values"].items()) values += (values.empty() ? "" : ", ") + k + " = " + (x.is_string() ? x.get<std::string>() : x.dump());
        std::printf("best: %s (%s), %s = %s\n", v["id"].get<std::string>().c_str(), values.c_str(), s.rank.by.c_str(),
                    v["metrics"][s.rank.by].dump().c_str());
      }
    std::printf("%s/: results.csv, results.json, report.html, variants/\n", r.output_dir.c_str());
  }
  if (r.interrupted) {
    std::fprintf(stderr, "interrupted: %d of %d variants done (finished ones kept; --resume runs the rest)\n", r.ok + r.failed, r.total);
    return 130;
  }
  return 0;
}

int run_sweep_cmd(const SweepArgs& a) {
  LoadOptions load;
  load.package_path = a.globals.package_path;
  sweep::Sweep s;
  try {
    s = sweep::read_sweep(a.file, load);
  } catch (const Error&) {
    if (!speaking_rank()) return 1;
    throw;
  }
  return run_it(s, a);
}

int run_compare(const SweepArgs& a) {
  LoadOptions load;
  load.package_path = a.globals.package_path;
  auto files = [](const std::string& list) {
    std::vector<std::string> out;
    if (list.empty()) return out;
    for (const std::string& f : split(list, ','))
      if (!f.empty()) out.push_back(f);
    return out;
  };
  sweep::Sweep s;
  try {
    s = sweep::compare_sweep(a.file, a.robot, files(a.robots), a.gripper, files(a.grippers), load);
  } catch (const Error&) {
    if (!speaking_rank()) return 1;
    throw;
  }
  return run_it(s, a);
}

void common_options(CLI::App* sub, SweepArgs& a) {
  sub->add_option("-j,--jobs", a.jobs, "Worker processes (default: the cores; 1 per rank under mpirun)")->check(CLI::Range(1, 4096));
  sub->add_option("-o,--output", a.output, "Output folder (default: out/NAME)");
  sub->add_flag("--no-video", a.no_video, "Render no video in any variant");
  sub->add_flag("--no-plots", a.no_plots, "Write no plots in any variant");
  sub->add_flag("--resume", a.resume, "Keep the variants an earlier run of the same sweep finished; run only the others");
  auto* q = sub->add_flag("--quiet", a.quiet, "Print nothing but errors and warnings");
  auto* j = sub->add_flag("--json", a.json, "Print results.json to standard output");
  q->excludes(j);
  sub->add_option("--timeout", a.timeout, "Stop any variant's run after this many seconds of wall-clock time (that variant fails)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-memory", a.max_memory, "Stop any variant's run that holds more than this many MB (that variant fails)")
      ->check(CLI::PositiveNumber);
}

}  // namespace

void add_sweep(CLI::App& app, Action& action) {
  {
    auto* sub = app.add_subcommand("sweep", "Run variants of a scene (grid, zip or random over scene keys, robot-file keys and models) "
                                            "in parallel; write results.csv, results.json and report.html");
    auto a = std::make_shared<SweepArgs>();
    sub->add_option("SWEEP", a->file, "Sweep file (YAML)")->required();
    common_options(sub, *a);
    bind_run(sub, action, a, run_sweep_cmd);
  }
  {
    auto* sub = app.add_subcommand("compare", "Run one scene with several robots (or grippers) and rank them: a sweep over models");
    auto a = std::make_shared<SweepArgs>();
    sub->add_option("SCENE", a->file, "Scene file")->required();
    sub->add_option("--robots", a->robots, "Robot files to put in place of the robot on the ground (comma separated)");
    sub->add_option("--robot", a->robot, "The scene's robot that --robots replace (default: the one on the ground)");
    sub->add_option("--grippers", a->grippers, "Gripper files to put in place of the robot mounted on it (comma separated)");
    sub->add_option("--gripper", a->gripper, "The scene's robot that --grippers replace (default: the one mounted on the robot on the ground)");
    common_options(sub, *a);
    bind_run(sub, action, a, run_compare);
  }
}

}  // namespace klimt::cli
