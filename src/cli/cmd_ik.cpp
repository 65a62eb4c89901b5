// klimt ik MODEL --frame F (--target X,Y,Z,QW,QX,QY,QZ | --targets FILE.json) [--seed ...] [--json]
// klimt ik-bench MODEL --frame F [--samples N] [--seed S] [--json]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>

#include "cli/common.hpp"
#include "klimt/error.hpp"
#include "klimt/ik.hpp"

namespace klimt::cli {
namespace {

Eigen::Isometry3d pose_from(const std::vector<double>& xyz, const std::vector<double>& quat, const std::string& what) {
  const Eigen::Quaterniond q(quat[0], quat[1], quat[2], quat[3]);
  if (std::abs(q.norm() - 1) > 1e-6)
    throw Error(what + ": quat_wxyz has norm " + format_number(q.norm()) + " (expected a unit quaternion)");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  return X;
}

nlohmann::json result_json(const Model& m, const IkResult& r) {
  nlohmann::json q = nlohmann::json::object();
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.nq == 1) q[j.name] = r.q[j.iq];
  }
  nlohmann::json out = {{"q", q},           {"success", r.success},       {"pos_error", r.pos_error},
                        {"rot_error", r.rot_error}, {"iterations", r.iterations}, {"restarts", r.restarts},
                        {"time_us", r.time_us}, {"status", to_string(r.status)}};
  if (!r.success) out["reason"] = r.reason;
  return out;
}

struct IkArgs {
  Globals globals;
  std::string model, frame, target, targets, seed, null_space = "none";
  bool json = false, position_only = false;
  double tol_pos = 1e-6, tol_rot = 1e-5, budget_ms = 50;
};

struct IkBenchArgs {
  Globals globals;
  std::string model, frame;
  int samples = 10000;
  unsigned seed = 42;
  bool json = false;
};

// The targets of a --targets file, each with its seed (default_seed where it gives none).
std::vector<std::pair<Eigen::Isometry3d, Eigen::VectorXd>> read_targets(const std::string& path, const Model& m,
                                                                       const Eigen::VectorXd& default_seed) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot be read");
  nlohmann::json list;
  try {
    list = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": invalid JSON: " + e.what());
  }
  if (!list.is_array()) throw Error(path + ": expected a list of {xyz, quat_wxyz, seed?}");
  std::vector<std::pair<Eigen::Isometry3d, Eigen::VectorXd>> jobs;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string what = path + ": entry " + std::to_string(i);
    const auto& e = list[i];
    auto numbers = [&](const char* key, size_t n) {
      if (!e.is_object() || !e.contains(key) || !e[key].is_array() || e[key].size() != n)
        throw Error(what + ": '" + key + "' must be a list of " + std::to_string(n) + " numbers");
      std::vector<double> v;
      for (const auto& x : e[key]) {
        if (!x.is_number() || !std::isfinite(x.get<double>())) throw Error(what + ": '" + key + "' holds a non-number");
        v.push_back(x.get<double>());
      }
      return v;
    };
    Eigen::VectorXd s = default_seed;
    if (e.is_object() && e.contains("seed")) {
      const std::vector<double> sv = numbers("seed", static_cast<size_t>(m.nq));
      s = Eigen::Map<const Eigen::VectorXd>(sv.data(), m.nq);
    }
    const std::vector<double> xyz = numbers("xyz", 3);  // in this order, for the message
    const std::vector<double> quat = numbers("quat_wxyz", 4);
    jobs.emplace_back(pose_from(xyz, quat, what), s);
  }
  return jobs;
}

void print_results(const nlohmann::json& results) {
  for (const auto& r : results) {
    std::cout << (r["success"].get<bool>() ? "solved" : "not solved") << ": pos_error " << r["pos_error"]
              << " m, rot_error " << r["rot_error"] << " rad, " << r["iterations"] << " iterations, " << r["restarts"]
              << " restarts, " << r["time_us"] << " us\n  q:";
    for (const auto& [k, v] : r["q"].items()) std::cout << ' ' << k << '=' << v;
    std::cout << "\n";
    if (r.contains("reason")) std::cout << "  reason: " << r["reason"].get<std::string>() << "\n";
  }
}

int run_ik(const IkArgs& a) {
  if (a.target.empty() && a.targets.empty()) throw Error("ik: give --target or --targets");
  const Model m = compile(load_chain(a.model, a.globals));
  const FrameId f = require_frame(m, a.frame, a.model);
  IkOptions opt;
  opt.tolerance_position = a.tol_pos;
  opt.tolerance_orientation = a.tol_rot;
  opt.time_budget = a.budget_ms * 1e-3;
  opt.null_space = a.null_space == "seed"        ? NullSpace::Seed
                   : a.null_space == "mid-range" ? NullSpace::MidRange
                                                 : NullSpace::None;
  const Eigen::VectorXd default_seed = parse_q(m, a.seed);
  IkSolver solver(m);
  std::vector<std::pair<Eigen::Isometry3d, Eigen::VectorXd>> jobs;
  if (!a.target.empty()) {
    const std::vector<double> v = parse_numbers(a.target, "--target");
    if (v.size() != 7) throw Error("--target: expected 7 numbers X,Y,Z,QW,QX,QY,QZ, got " + std::to_string(v.size()));
    jobs.emplace_back(pose_from({v[0], v[1], v[2]}, {v[3], v[4], v[5], v[6]}, "--target"), default_seed);
  } else {
    jobs = read_targets(a.targets, m, default_seed);
  }
  nlohmann::json out = nlohmann::json::array();
  bool all_ok = true;
  for (const auto& [X, s] : jobs) {
    IkTarget t;
    t.frame = f;
    t.X_WT = X;
    t.position_only = a.position_only;
    const IkResult r = solver.solve({t}, s, opt);
    all_ok = all_ok && r.success;
    out.push_back(result_json(m, r));
  }
  if (a.json) std::cout << (a.target.empty() ? out : out[0]).dump(2) << "\n";
  else print_results(out);
  return all_ok ? 0 : 1;
}

int run_ik_bench(const IkBenchArgs& a) {
  const Model m = compile(load_chain(a.model, a.globals));
  const FrameId f = require_frame(m, a.frame, a.model);
  IkSolver solver(m);
  Data d(m);
  // TRAC-IK's protocol: random configurations inside the limits, their FK poses as targets,
  // the mid-range configuration as seed, tolerance 1e-5, timeout 5 ms.
  IkOptions opt;
  opt.tolerance_position = 1e-5;
  opt.tolerance_orientation = 1e-5;
  opt.time_budget = 0.005;
  const Eigen::VectorXd& mid = solver.mid_range();
  std::mt19937_64 rng(a.seed);
  auto range = [&](int iq, double& lo, double& hi) {
    lo = std::isfinite(solver.lower()[iq]) ? solver.lower()[iq] : -M_PI;
    hi = std::isfinite(solver.upper()[iq]) ? solver.upper()[iq] : M_PI;
  };
  std::vector<double> times;
  int solved = 0;
  double worst_pos = 0;
  for (int s = 0; s < a.samples; ++s) {
    Eigen::VectorXd q = mid;
    for (int ji : m.independent)
      if (m.joints[ji].nq == 1) {
        double lo, hi;
        range(m.joints[ji].iq, lo, hi);
        q[m.joints[ji].iq] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
    fk(m, d, q);
    IkTarget t;
    t.frame = f;
    t.X_WT = frame_pose(d, f);
    opt.seed = static_cast<unsigned>(s);
    const IkResult r = solver.solve({t}, mid, opt);
    times.push_back(r.time_us);
    if (r.success) {
      ++solved;
      worst_pos = std::max(worst_pos, r.pos_error);
    }
  }
  std::vector<double> sorted = times;
  std::sort(sorted.begin(), sorted.end());
  double mean = 0;
  for (double t : times) mean += t;
  mean /= static_cast<double>(times.size());
  const double median = sorted[sorted.size() / 2];
  const size_t i99 = static_cast<size_t>(0.99 * static_cast<double>(sorted.size()));
  const double p99 = sorted[std::min(sorted.size() - 1, i99)];
  const double rate = static_cast<double>(solved) / a.samples;
  if (a.json) {
    std::cout << nlohmann::json{{"model", a.model},   {"frame", a.frame},  {"samples", a.samples},
                                {"solve_rate", rate}, {"mean_us", mean},   {"median_us", median},
                                {"p99_us", p99},      {"tolerance", 1e-5}, {"timeout_ms", 5}}
                     .dump(2)
              << "\n";
  } else {
    std::printf("%s %s: %d samples, solve rate %.2f%%, mean %.1f us, median %.1f us, p99 %.1f us\n", a.model.c_str(),
                a.frame.c_str(), a.samples, 100 * rate, mean, median, p99);
  }
  return 0;
}

}  // namespace

void add_ik(CLI::App& app, Action& action) {
  {
    auto* sub = app.add_subcommand("ik", "Inverse kinematics of one frame (one target or a batch)");
    auto a = std::make_shared<IkArgs>();
    sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
    sub->add_option("--frame", a->frame, "Link or end effector to place")->required();
    auto* t1 = sub->add_option("--target", a->target, "X,Y,Z,QW,QX,QY,QZ (world)");
    auto* t2 = sub->add_option("--targets", a->targets, "JSON file: a list of {xyz, quat_wxyz, seed?}");
    t1->excludes(t2);
    sub->add_option("--seed", a->seed, "Start values V1,V2,... of the independent joints (default: initial values)");
    sub->add_flag("--position-only", a->position_only, "Ignore the target orientation");
    sub->add_option("--tol-pos", a->tol_pos, "Position tolerance in m (default 1e-6)");
    sub->add_option("--tol-rot", a->tol_rot, "Orientation tolerance in rad (default 1e-5)");
    sub->add_option("--budget-ms", a->budget_ms, "Time budget per target in ms (default 50)");
    sub->add_option("--null-space", a->null_space, "Redundancy: none, seed or mid-range")
        ->check(CLI::IsMember({"none", "seed", "mid-range"}));
    sub->add_flag("--json", a->json, "Print JSON");
    bind_run(sub, action, a, run_ik);
  }
  {
    auto* sub = app.add_subcommand("ik-bench", "IK solve rate and time by TRAC-IK's protocol");
    auto a = std::make_shared<IkBenchArgs>();
    sub->add_option("MODEL", a->model, "Robot file (.urdf or .yaml)")->required();
    sub->add_option("--frame", a->frame, "Link or end effector")->required();
    sub->add_option("--samples", a->samples, "Number of random configurations (default 10000)")
        ->check(CLI::Range(1, 100000000));
    sub->add_option("--seed", a->seed, "Random seed (default 42)");
    sub->add_flag("--json", a->json, "Print JSON");
    bind_run(sub, action, a, run_ik_bench);
  }
}

}  // namespace klimt::cli
