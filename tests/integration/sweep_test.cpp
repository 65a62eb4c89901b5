// Sweeps (issue 14): the sweep file's errors, the expansion, and `klimt sweep` / `klimt compare`
// end to end on a short scene (tests/data/sweep/lift.yaml, about 2 s simulated): the same bytes
// whatever the worker count or MPI, a failing and a crashing variant among good ones, --resume
// after kill -9, Ctrl-C, an arm length changed in the robot file.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <set>
#include <thread>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/sweep.hpp"
#include "test_support.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using klimt::test::TempDir;
using nlohmann::json;

std::string src(const std::string& rel) { return klimt::test::source_path(rel); }

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

struct CliResult {
  int code = -1;
  std::string out, err;
};

CliResult sh(const std::string& cmd, const fs::path& dir) {
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const int status = std::system(("timeout 300 " + cmd + " >" + out + " 2>" + err).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

CliResult klimt(const std::string& args, const fs::path& dir) { return sh(std::string(KLIMT_CLI) + " " + args, dir); }

// A sweep file in `dir` over the test scene.
std::string sweep_file(const TempDir& dir, const std::string& body, const std::string& name = "sweep.yaml") {
  const fs::path p = dir / name;
  std::ofstream(p) << "scene: " << src("tests/data/sweep/lift.yaml") << "\n" << body;
  return p.string();
}

json results(const fs::path& out) { return json::parse(slurp(out / "results.json")); }

// ---- The sweep file ---------------------------------------------------------------------------

struct BadCase {
  std::string body;
  std::vector<std::string> parts;  // besides "sweep.yaml:LINE"
  int line;
};

TEST(SweepFile, EveryErrorIsOneLocatedMessage) {
  TempDir dir("klimt_sweep");
  const std::vector<BadCase> cases = {
      {"vary: [{path: simulation.omega, values: [40]}]\nmetric: [energy]\n", {"unknown key 'metric'"}, 3},
      {"vary:\n  - {path: simulation.omega, valuez: [40]}\n", {"unknown key 'valuez'"}, 3},
      {"vary:\n  - {path: \"objects[name=bx].mass\", values: [0.1]}\n",
       {"objects[name=bx].mass", "matches nothing", "name = bx", "table, box"}, 3},
      {"vary:\n  - {path: \"program[9].ptp\", values: [1]}\n", {"program[9].ptp", "matches nothing", "4 entries"}, 3},
      {"vary:\n  - {robot: arm, path: \"links[name=link9].joint\", values: [1]}\n", {"link9", "matches nothing", "link2"}, 3},
      {"vary:\n  - {path: \"objects[name=box].mass\",\n     values: [0.1,\n              heavy]}\n", {"heavy", "mass", "number"}, 5},
      {"vary:\n  - {robot: arm, path: \"links[name=link2].successors[0].origin.xyz[2]\", values: [0.6, long]}\n",
       {"long", "robot file", "number"}, 3},
      {"vary:\n  - {path: simulation.omgea, values: [40]}\n", {"unknown key 'omgea'"}, 3},
      {"vary:\n  - {path: simulation.omega, values: []}\n", {"empty", "no variants"}, 3},
      {"vary: []\n", {"non-empty list"}, 2},
      {"mode: zip\nvary:\n  - {path: simulation.omega, values: [40, 60]}\n  - {path: simulation.zeta, values: [1]}\n",
       {"mode zip", "1 values", "2 values"}, 5},
      {"vary: [{path: simulation.omega, values: [40]}]\nmetrics: [energy, speed]\n", {"unknown metric 'speed'"}, 3},
      {"vary: [{path: simulation.omega, values: [40]}]\nmetrics: [energy]\nrank: {by: cycle_time}\n", {"not one of the sweep's metrics"}, 4},
      {"vary: [{path: simulation.omega, values: [40]}]\nmetrics: [energy]\nrank: {by: energy, where: \"energy <> 3\"}\n",
       {"rank where"}, 4},
      {"mode: random\nvary: [{path: simulation.omega, values: [40]}]\n", {"needs 'samples'"}, 2},
      {"vary:\n  - {robot: elbow, path: links, values: [1]}\n", {"no robot named 'elbow'", "arm, hand"}, 3},
      {"vary:\n  - {path: \"a..b\", values: [1]}\n", {"path 'a..b'", "empty key"}, 3},
      {"vary:\n  - {robot: hand, model: [nowhere.yaml]}\n", {"nowhere.yaml", "does not exist"}, 3},
      {"vary:\n  - {path: simulation.omega, range: [40, 60]}\n", {"needs 'steps'"}, 3},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.body);
    const std::string path = sweep_file(dir, c.body);
    std::vector<std::string> parts = c.parts;
    parts.push_back(path + ":" + std::to_string(c.line) + ": ");
    klimt::test::expect_error([&] { klimt::sweep::read_sweep(path); }, parts);
  }
  // A scene that does not exist is named where the sweep file names it.
  const fs::path p = dir / "noscene.yaml";
  std::ofstream(p) << "scene: missing.yaml\nvary: [{path: a, values: [1]}]\n";
  klimt::test::expect_error([&] { klimt::sweep::read_sweep(p.string()); }, {p.string() + ":1: ", "missing.yaml", "does not exist"});
}

TEST(SweepFile, ACommandLineErrorWritesNothing) {
  TempDir dir("klimt_sweep");
  const std::string path = sweep_file(dir, "vary:\n  - {path: \"objects[name=box].mas\", values: [x]}\n");
  const CliResult r = klimt("sweep " + path + " -o " + (dir / "out").string(), dir.path());
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("error: " + path + ":3: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(SweepFile, GridZipAndRandomExpansions) {
  TempDir dir("klimt_sweep");
  const klimt::sweep::Sweep grid = klimt::sweep::read_sweep(sweep_file(
      dir, "vary:\n  - {path: simulation.omega, values: [40, 60, 80]}\n  - {path: simulation.zeta, range: [0.5, 1], steps: 2}\n"));
  ASSERT_EQ(grid.variants.size(), 6u);
  EXPECT_EQ(grid.variants[1].values, (std::vector<std::string>{"40", "1"}));  // the last entry varies fastest
  EXPECT_EQ(grid.variants[5].id, "005");
  const klimt::sweep::Sweep zip = klimt::sweep::read_sweep(sweep_file(
      dir, "mode: zip\nvary:\n  - {path: simulation.omega, values: [40, 60]}\n  - {path: simulation.zeta, values: [0.7, 1]}\n"));
  ASSERT_EQ(zip.variants.size(), 2u);
  EXPECT_EQ(zip.variants[1].values, (std::vector<std::string>{"60", "1"}));
  auto random = [&](int seed) {
    return klimt::sweep::read_sweep(sweep_file(dir, "mode: random\nsamples: 5\nseed: " + std::to_string(seed) +
                                                        "\nvary:\n  - {path: simulation.omega, range: [40, 80]}\n"
                                                        "  - {path: \"objects[name=box].mass\", values: [0.1, 0.2, 0.3]}\n"));
  };
  const auto a = random(3), b = random(3), c = random(4);
  ASSERT_EQ(a.variants.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(a.variants[i].values, b.variants[i].values);
    const double omega = std::stod(a.variants[i].values[0]);
    EXPECT_GE(omega, 40);
    EXPECT_LE(omega, 80);
  }
  EXPECT_NE(a.variants[0].values, c.variants[0].values);
}

TEST(SweepFile, TheShippedSweepsAreValid) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(src("scenes/sweeps"))) {
    SCOPED_TRACE(e.path().string());
    const klimt::sweep::Sweep s = klimt::sweep::read_sweep(e.path().string());
    EXPECT_FALSE(s.variants.empty());
    ++n;
  }
  EXPECT_GE(n, 3);
}

// ---- Running -----------------------------------------------------------------------------

// The metrics of every variant (everything but the wall time) and each trajectory.csv.
void expect_same_runs(const fs::path& a, const fs::path& b) {
  const json ra = results(a), rb = results(b);
  ASSERT_EQ(ra["variants"].size(), rb["variants"].size());
  for (size_t i = 0; i < ra["variants"].size(); ++i) {
    json va = ra["variants"][i], vb = rb["variants"][i];
    const std::string id = va["id"];
    SCOPED_TRACE(id);
    EXPECT_EQ(va["status"], "ok");
    for (json* v : {&va, &vb}) {
      (*v)["metrics"].erase("wall_time");
      v->erase("wall_time");
      v->erase("worker");
    }
    EXPECT_EQ(va, vb);
    const std::string ta = slurp(a / "variants" / id / "trajectory.csv"), tb = slurp(b / "variants" / id / "trajectory.csv");
    EXPECT_GT(ta.size(), 1000u);
    EXPECT_TRUE(ta == tb) << "trajectory.csv of variant " << id << " differs";
  }
}

TEST(Sweep, SameResultsWithOneTwoWorkersAndMpi) {
  TempDir dir("klimt_sweep");
  const std::string sweep = src("tests/data/sweep/grid.yaml");
  const CliResult one = klimt("sweep " + sweep + " -j 1 --no-video -o " + (dir / "j1").string(), dir.path());
  ASSERT_EQ(one.code, 0) << one.err;
  const CliResult two = klimt("sweep " + sweep + " -j 2 --no-video -o " + (dir / "j2").string(), dir.path());
  ASSERT_EQ(two.code, 0) << two.err;
  const json r = results(dir / "j1");
  EXPECT_EQ(r["total"], 4);
  EXPECT_EQ(r["ok"], 4);
  EXPECT_TRUE(r["finished"].get<bool>());
  expect_same_runs(dir / "j1", dir / "j2");
  // The ranking: by energy among the grasps that succeeded, best first.
  std::vector<std::pair<double, int>> ranked;
  for (const json& v : r["variants"]) {
    ASSERT_TRUE(v["metrics"]["grasp_success"].get<bool>());
    ranked.emplace_back(v["metrics"]["energy"].get<double>(), v["rank"].get<int>());
  }
  std::sort(ranked.begin(), ranked.end());
  for (size_t k = 0; k < ranked.size(); ++k) EXPECT_EQ(ranked[k].second, static_cast<int>(k) + 1);
  // results.csv: a header and one row per variant.
  const std::string csv = slurp(dir / "j1" / "results.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(csv.rfind("id,status,rank,objects[name=box].mass,simulation.omega,grasp_success,", 0), 0u) << csv;
#ifdef KLIMT_TEST_MPIEXEC
  const CliResult mpi = sh(std::string("env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ") + KLIMT_TEST_MPIEXEC +
                         " -n 2 --oversubscribe " + KLIMT_CLI + " sweep " + sweep + " --no-video -o " + (dir / "mpi").string(),
                     dir.path());
  ASSERT_EQ(mpi.code, 0) << mpi.err;
  // Rank 0 ran some, rank 1 the others, and the bytes are the same.
  const json rm = results(dir / "mpi");
  int remote = 0;
  for (const json& v : rm["variants"]) remote += v.contains("worker");
  EXPECT_GE(remote, 1);
  expect_same_runs(dir / "j1", dir / "mpi");
#else
  GTEST_SKIP() << "built without MPI: the mpirun part of this test did not run";
#endif
}

TEST(Sweep, AFailingVariantIsRecordedAndTheOthersComplete) {
  TempDir dir("klimt_sweep");
  const CliResult r = klimt("sweep " + src("tests/data/sweep/failing.yaml") + " -j 2 -o " + (dir / "out").string(), dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json res = results(dir / "out");
  ASSERT_EQ(res["variants"].size(), 3u);
  EXPECT_EQ(res["variants"][0]["status"], "ok");
  EXPECT_EQ(res["variants"][2]["status"], "ok");
  const json& bad = res["variants"][1];
  EXPECT_EQ(bad["status"], "failed");
  EXPECT_NE(bad["error"].get<std::string>().find("001.yaml:"), std::string::npos) << bad;
  EXPECT_NE(bad["error"].get<std::string>().find("out of reach"), std::string::npos) << bad;
  EXPECT_TRUE(bad["metrics"]["grasp_success"].is_null());
  EXPECT_TRUE(fs::exists(dir / "out" / "variants" / "000" / "report.json"));
  EXPECT_FALSE(fs::exists(dir / "out" / "variants" / "001"));  // a failed run leaves no folder
  EXPECT_TRUE(fs::exists(dir / "out" / "variants" / "001.log"));
  const std::string csv = slurp(dir / "out" / "results.csv");
  EXPECT_NE(csv.find("001,failed,"), std::string::npos) << csv;
}

// The run guards pass through to every variant: each one stopped is a failed variant with the
// guard's message and leaves no folder; the sweep itself completes.
TEST(Sweep, TimeoutAndMaxMemoryStopVariantsNotTheSweep) {
  TempDir dir("klimt_sweep");
  const std::string f = sweep_file(dir, "vary: [{path: simulation.omega, values: [40, 60]}]\nmetrics: [energy]\n");
  const CliResult r = klimt("sweep " + f + " -j 2 --no-video --timeout 0.3 -o " + (dir / "t").string(), dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const json& v : results(dir / "t")["variants"]) {
    EXPECT_EQ(v["status"], "failed") << v;
    EXPECT_NE(v["error"].get<std::string>().find("stopped by --timeout 0.3 s"), std::string::npos) << v;
    EXPECT_FALSE(fs::exists(dir / "t" / "variants" / v["id"].get<std::string>()));
  }
  const CliResult m = klimt("sweep " + f + " -j 2 --no-video --max-memory 20 -o " + (dir / "m").string(), dir.path());
  ASSERT_EQ(m.code, 0) << m.err;
  for (const json& v : results(dir / "m")["variants"])
    EXPECT_NE(v["error"].get<std::string>().find("stopped by --max-memory 20 MB"), std::string::npos) << v;
  EXPECT_EQ(klimt("sweep " + f + " --timeout 0", dir.path()).code, 2);
}

// SweepOptions::in_process: each variant's child calls the function with klimt's arguments
// (`klimt run SCENE -o DIR ...`) instead of starting the executable; here it leaves a mark and
// then runs the real CLI, so the results are as always.
TEST(Sweep, VariantsRunInForkedChildrenThatCallTheCommandLine) {
  TempDir dir("klimt_sweep");
  const klimt::sweep::Sweep s = klimt::sweep::read_sweep(src("tests/data/sweep/failing.yaml"));
  klimt::sweep::SweepOptions o;
  o.output_dir = (dir / "out").string();
  o.jobs = 2;
  const std::string marks = (dir / "marks").string();
  fs::create_directories(marks);
  o.in_process = [marks](int argc, char** argv) {
    EXPECT_GE(argc, 5);
    std::ofstream(marks + "/" + fs::path(argv[2]).stem().string()) << argv[1] << " " << argv[4];
    execv(KLIMT_CLI, argv);
    return 127;
  };
  const klimt::sweep::SweepResult r = klimt::sweep::run_sweep(s, o);
  EXPECT_EQ(r.ok, 2);
  EXPECT_EQ(r.failed, 1);
  for (const char* id : {"000", "001", "002"}) {
    const std::string mark = slurp(fs::path(marks) / id);
    EXPECT_EQ(mark.rfind("run ", 0), 0u) << id << ": " << mark;
    EXPECT_NE(mark.find((dir / "out" / "variants" / id).string()), std::string::npos) << mark;
  }
  EXPECT_NE(json::parse(r.results_json)["variants"][1]["error"].get<std::string>().find("out of reach"), std::string::npos);
}

TEST(Sweep, ACrashingWorkerIsRecordedAndTheOthersComplete) {
  TempDir dir("klimt_sweep");
  // A klimt that dies of SIGSEGV on variant 001 and runs the others.
  const fs::path fake = dir / "klimt-crash.sh";
  std::ofstream(fake) << "#!/bin/sh\ncase \"$2\" in *001.yaml) kill -SEGV $$ ;; esac\nexec " << KLIMT_CLI << " \"$@\"\n";
  fs::permissions(fake, fs::perms::owner_all);
  const klimt::sweep::Sweep s = klimt::sweep::read_sweep(src("tests/data/sweep/failing.yaml"));
  klimt::sweep::SweepOptions o;
  o.output_dir = (dir / "out").string();
  o.jobs = 2;
  o.klimt = fake.string();
  const klimt::sweep::SweepResult r = klimt::sweep::run_sweep(s, o);
  EXPECT_EQ(r.ok, 2);
  EXPECT_EQ(r.failed, 1);
  const json res = json::parse(r.results_json);
  EXPECT_EQ(res["variants"][1]["status"], "crashed");
  EXPECT_NE(res["variants"][1]["error"].get<std::string>().find("signal 11"), std::string::npos) << res["variants"][1];
  EXPECT_TRUE(fs::exists(dir / "out" / "report.html"));
}

// Starts `klimt sweep ARGS` in the background; returns its pid.
pid_t start_sweep(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> all = {KLIMT_CLI, "sweep"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, KLIMT_CLI, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Waits until results.json holds at least n variants; returns how many it holds.
int wait_for_done(const fs::path& out, int n) {
  for (int k = 0; k < 1200; ++k) {
    try {
      if (fs::exists(out / "results.json")) {
        const int done = results(out)["done"].get<int>();
        if (done >= n) return done;
      }
    } catch (const std::exception&) {
      ADD_FAILURE() << "results.json was not whole: it must be written atomically";
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return -1;
}

void expect_no_partial_outputs(const fs::path& out) {
  for (const auto& e : fs::directory_iterator(out / "variants")) {
    const std::string n = e.path().filename().string();
    EXPECT_EQ(n.find(".tmp-"), std::string::npos) << n;
    EXPECT_EQ(n.find(".old-"), std::string::npos) << n;
  }
}

TEST(Sweep, ResumeAfterKillRunsOnlyTheMissingVariants) {
  TempDir dir("klimt_sweep");
  const fs::path out = dir / "out";
  const std::string sweep = src("tests/data/sweep/grid.yaml");
  const pid_t pid = start_sweep({sweep, "-j", "1", "--no-video", "-o", out.string()}, dir / "log");
  const int done = wait_for_done(out, 1);
  ASSERT_GE(done, 1);
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  const json before = results(out);
  const int kept = before["done"].get<int>();
  ASSERT_LT(kept, 4) << "the sweep finished before it was killed";
  // Its run in flight dies with it (PR_SET_PDEATHSIG), and leaves a temporary folder at most.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const CliResult r = klimt("sweep " + sweep + " -j 2 --no-video --resume -o " + out.string(), dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(" + std::to_string(kept) + " kept from before)"), std::string::npos) << r.out;
  // Exactly the missing ones ran again: the progress lines name only them.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '['), 4 - kept) << r.err;
  const json after = results(out);
  EXPECT_EQ(after["done"], 4);
  EXPECT_EQ(after["ok"], 4);
  for (const json& v : before["variants"]) EXPECT_EQ(v["wall_time"], after["variants"][v["index"].get<size_t>()]["wall_time"]);
  expect_no_partial_outputs(out);
  // A resume of a finished sweep runs nothing.
  const CliResult again = klimt("sweep " + sweep + " --resume -o " + out.string(), dir.path());
  EXPECT_NE(again.out.find("(4 kept from before)"), std::string::npos) << again.out;
}

TEST(Sweep, CtrlCKeepsFinishedVariantsAndRemovesHalfWrittenOnes) {
  TempDir dir("klimt_sweep");
  const fs::path out = dir / "out";
  const pid_t pid = start_sweep({src("tests/data/sweep/grid.yaml"), "-j", "1", "--no-video", "-o", out.string()}, dir / "log");
  ASSERT_GE(wait_for_done(out, 1), 1);
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const json r = results(out);
  if (r["done"] == 4) GTEST_SKIP() << "the sweep finished before the interrupt";
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(dir / "log");
  EXPECT_FALSE(r["finished"].get<bool>());
  EXPECT_NE(slurp(dir / "log").find("interrupted"), std::string::npos);
  expect_no_partial_outputs(out);
  // Every folder of a variant belongs to a recorded one.
  std::set<std::string> recorded;
  for (const json& v : r["variants"]) recorded.insert(v["id"].get<std::string>());
  for (const auto& e : fs::directory_iterator(out / "variants")) {
    if (e.is_directory()) {
      EXPECT_TRUE(recorded.count(e.path().filename().string())) << e.path();
    }
  }
  EXPECT_TRUE(fs::exists(out / "report.html"));
}

TEST(Sweep, AnArmLengthInTheRobotFileChangesTheReachAsFkSays) {
  TempDir dir("klimt_sweep");
  const fs::path out = dir / "out";
  const CliResult r = klimt("sweep " + src("tests/data/sweep/arm_length.yaml") + " -j 2 -o " + out.string(), dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json res = results(out);
  std::vector<Eigen::Vector3d> flange;
  for (const char* id : {"000", "001"}) {
    const fs::path file = out / "variants" / (std::string(id) + ".arm.yaml");
    ASSERT_TRUE(fs::exists(file));
    const klimt::Model m = klimt::compile(klimt::load_robot(file.string()));
    klimt::Data d(m);
    klimt::fk(m, d, Eigen::VectorXd::Zero(m.nq));
    flange.push_back(klimt::frame_pose(d, klimt::require_frame(m, "flange")).translation());
  }
  // At q = 0 the upper arm stands vertical: 0.1 m more of it lifts the flange by 0.1 m.
  EXPECT_NEAR(flange[1].z() - flange[0].z(), 0.1, 1e-12);
  EXPECT_NEAR(flange[1].x() - flange[0].x(), 0.0, 1e-12);
  // The original's FK is variant 000's.
  const klimt::Model base = klimt::compile(klimt::load_robot(src("assets/robots/industrial6.yaml")));
  klimt::Data d(base);
  klimt::fk(base, d, Eigen::VectorXd::Zero(base.nq));
  EXPECT_NEAR((klimt::frame_pose(d, klimt::require_frame(base, "flange")).translation() - flange[0]).norm(), 0, 1e-12);
  // Both reach the box (IK finds other joint angles), and the runs differ.
  for (const json& v : res["variants"]) EXPECT_EQ(v["metrics"]["grasp_success"], true) << v;
  EXPECT_NE(slurp(out / "variants" / "000" / "trajectory.csv"), slurp(out / "variants" / "001" / "trajectory.csv"));
  EXPECT_NE(slurp(out / "variants" / "001.yaml").find("model: 001.arm.yaml"), std::string::npos);
}

TEST(Compare, RanksRobotsOnOneScene) {
  TempDir dir("klimt_sweep");
  const fs::path out = dir / "out";
  const CliResult r = klimt("compare " + src("tests/data/sweep/lift.yaml") + " --grippers " + src("assets/grippers/four_finger.yaml") +
                          " --robots " + src("assets/robots/industrial6.yaml") + "," + src("assets/robots/ur5_dh.yaml") +
                          " --no-video -o " + out.string(),
                      dir.path());
  ASSERT_EQ(r.code, 0) << r.err;
  const json res = results(out);
  ASSERT_EQ(res["variants"].size(), 2u);
  EXPECT_EQ(res["axes"][0]["label"], "arm:model");
  EXPECT_EQ(res["axes"][1]["label"], "hand:model");
  EXPECT_EQ(res["variants"][0]["status"], "ok") << res["variants"][0];
  EXPECT_EQ(res["rank"]["by"], "cycle_time");
  EXPECT_TRUE(fs::exists(out / "report.html"));
  const CliResult none = klimt("compare " + src("tests/data/sweep/lift.yaml") + " -o " + out.string(), dir.path());
  EXPECT_EQ(none.code, 1);
  EXPECT_NE(none.err.find("--robots"), std::string::npos) << none.err;
}

}  // namespace
