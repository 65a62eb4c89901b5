// `klimt response` end to end: the outputs of a run and of a sweep, and every bad input as exit 1
// with one message line that names the value.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
  int code = -1;
  std::string out, err;
};

CliRun klimt_cli(const klimt::test::TempDir& dir, const std::string& args) {
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = "timeout 120 " + std::string(KLIMT_CLI) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::string& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

std::string src(const std::string& rel) { return klimt::test::source_path(rel); }

// A one-joint robot file in the test's folder: a disk about z with a tip, elastic if asked.
std::string disk_file(const klimt::test::TempDir& dir, const std::string& name, const std::string& elastic = "") {
  const std::string path = (dir / name).string();
  std::ofstream(path) << "name: disk\nlinks:\n  - {name: disk, joint: {type: revolute, axis: [0, 0, 1]" << elastic
                      << "}, inertial: {mass: 1, com: [0, 0, 0], inertia: [0.3, 0.3, 0.4, 0, 0, 0]},"
                         " successors: [{name: tip, origin: {xyz: [0.5, 0, 0]}}]}\n"
                         "  - {name: follower, joint: {type: revolute, axis: [0, 0, 1]}, depends: {on: disk, multiplier: 1},"
                         " inertial: {mass: 0.1, inertia: [0.001, 0.001, 0.001, 0, 0, 0]}}\n"
                         "bases: [{name: disk}, {name: follower, origin: {xyz: [0, 0, 0.5]}}]\n"
                         "end_effectors: [{name: tip, kind: RTCP}]\n";
  return path;
}

TEST(ResponseCli, StepRunWritesReportCsvAndPlots) {
  klimt::test::TempDir dir("klimt_response");
  const std::string model = disk_file(dir, "disk.yaml");
  const CliRun r = klimt_cli(dir, "response " + model + " --joint disk --kp 40 --kd 1.6 --excite step:0.1 --duration 2 -o " +
                                      (dir / "out").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["loop"]["controller"], "pd");
  EXPECT_NEAR(j["modes"][0]["f_hz"].get<double>(), std::sqrt(40 / 0.401) / (2 * M_PI), 1e-9);  // the follower turns with it
  EXPECT_TRUE(j["time_domain"]["step"]["overshoot"].is_number());
  EXPECT_TRUE(j["frequency_response"].is_array());
  for (const char* f : {"response.json", "response.csv", "frequency_response.csv", "bode.png", "time_response.png"})
    EXPECT_TRUE(fs::exists(dir / "out" / f)) << f;
}

TEST(ResponseCli, ModesSweepOverPayloadsAndPoses) {
  klimt::test::TempDir dir("klimt_response");
  const std::string out = (dir / "out").string();
  CliRun r = klimt_cli(dir, "response " + src("assets/robots/industrial6.yaml") + " --joint a2 --modes --payload 0,5,10 -o " + out +
                                " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  ASSERT_EQ(j["sweep"].size(), 3u);
  // A heavier payload lowers the first mode.
  EXPECT_GT(j["sweep"][0]["modes"][0]["f_hz"].get<double>(), j["sweep"][2]["modes"][0]["f_hz"].get<double>());
  EXPECT_TRUE(fs::exists(dir / "out" / "modes_sweep.png"));
  r = klimt_cli(dir, "response " + src("assets/robots/industrial6.yaml") +
                         " --joint a2 --modes --q0 'a2=0,a3=0;a2=0.5,a3=0.5;a2=1,a3=-0.5' -o " + out + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  j = json::parse(r.out);
  EXPECT_EQ(j["sweep"].size(), 3u);
  EXPECT_EQ(j["modes"].size(), 6u);
}

TEST(ResponseCli, TheResponseSceneRunsAndCarriesItsPayload) {
  // `klimt run` holds the arm still with the block; `klimt response` carries the block as a payload.
  klimt::test::TempDir dir("klimt_response");
  const std::string scene = src("scenes/response_industrial.yaml");
  CliRun r = klimt_cli(dir, "run " + scene + " --no-video --no-plots --quiet -o " + (dir / "run").string());
  ASSERT_EQ(r.code, 0) << r.err;
  r = klimt_cli(dir, "response " + scene + " --modes --json -o " + (dir / "modes").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json loaded = json::parse(r.out);
  EXPECT_EQ(loaded["loop"]["controller"], "pd");
  EXPECT_EQ(loaded["modes"].size(), 7u);  // six arm joints and the gripper's
  // The same without the block: the payload lowers the first mode.
  const std::string bare = (dir / "bare.yaml").string();
  {
    std::ifstream in(scene);
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    s.replace(s.find("  - attach: {object: block, to: hand}\n"), std::string("  - attach: {object: block, to: hand}\n").size(), "");
    for (size_t p; (p = s.find("../assets/")) != std::string::npos;) s.replace(p, 10, src("assets/"));
    std::ofstream(bare) << s;
  }
  r = klimt_cli(dir, "response " + bare + " --modes --json -o " + (dir / "bare").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json unloaded = json::parse(r.out);
  EXPECT_LT(loaded["modes"][0]["f_hz"].get<double>(), unloaded["modes"][0]["f_hz"].get<double>());
  // Gearbox compliance from the command line: one motor mode more per elastic joint.
  r = klimt_cli(dir, "response " + scene + " --modes --json --elastic a2=3e5:100:3,a3=1.5e5:50:1.5 -o " + (dir / "elastic").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["modes"].size(), 9u);
}

TEST(ResponseCli, BadInputIsExit1WithOneLineNamingTheValue) {
  klimt::test::TempDir dir("klimt_response");
  const std::string model = disk_file(dir, "disk.yaml");
  const std::string out = " -o " + (dir / "out").string();
  struct Case {
    std::string args;
    std::vector<std::string> says;
  };
  const std::vector<Case> cases = {
      {"--joint disk --excite chirp:1:600:0.01 --duration 20", {"600 Hz", "Nyquist frequency 500 Hz"}},
      {"--joint disk --excite sine:800:0.01 --duration 20", {"800 Hz", "Nyquist"}},
      {"--joint follower --excite step:0.1", {"joint 'follower' depends on others"}},
      {"--joint dsk --excite step:0.1", {"no joint named 'dsk'", "nearest: disk"}},
      {"--joint disk --excite chirp:0.5:10:0.01 --duration 4", {"--duration 4 s is too short for 0.5 Hz", "16 s"}},
      {"--joint disk --excite sine:0.2:0.01 --duration 10", {"too short for 0.2 Hz"}},
      {"--joint disk --kp -5 --excite step:0.1", {"--kp", "-5"}},
      {"--tcp nowhere --excite step:0.1", {"--tcp", "nowhere"}},
      {"--joint disk --excite wobble:1", {"unknown excitation 'wobble'"}},
      {"--tcp tip --direction q --excite step:0.1", {"unknown direction 'q'"}},
      {"--joint disk --input push --excite step:0.1", {"unknown input 'push'"}},
      {"--joint disk --excite step:0.1 --gravity sideways", {"--gravity", "sideways"}},
      {"--joint disk --modes --elastic disk=0:1:0.1", {"--elastic disk", "stiffness 0 (must be positive)"}},
      {"--joint disk --excite step:0.1 --dt -0.001", {"--dt", "-0.001"}},
      {"--joint disk --excite step:0.1 --duration -2", {"--duration", "-2"}},
      {"--joint disk --modes --omega -5", {"--omega", "-5"}},
      {"--joint disk --excite step:0.1 --shape-freq 3", {"--shape-freq and --shape-zeta need --shape"}},
      {"--joint disk --modes --elastic disk=100:1:-0.1", {"motor inertia -0.1 (must be positive)"}},
      {"--joint disk --modes --elastic follower=100:1:0.1", {"follower", "depends on others"}},
      {"--joint disk --modes --q0 'disk=0;disk=1' --payload 0,1", {"sweep one of them at a time"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const CliRun r = klimt_cli(dir, "response " + model + " " + c.args + out);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const std::string& s : c.says) EXPECT_NE(r.err.find(s), std::string::npos) << "'" << s << "' not in " << r.err;
  }
  // A scene whose robot has loop closures: the linear model would be of the open tree.
  {
    const std::string scene = (dir / "closed.yaml").string();
    std::ofstream(scene) << "robots:\n  - {name: arm, model: " << src("assets/robots/industrial6.yaml")
                         << ",\n     closures: [{a: link1, a_pivot: [0.15, 0, 0.25], b: link2, b_pivot: [0, 0, 0]}]}\n";
    const CliRun r = klimt_cli(dir, "response " + scene + " --modes" + out);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("closed.yaml:3: robot 'arm': closure 1: klimt response does not take a scene's loop closures"),
              std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  // A non-positive stiffness or motor inertia in the file.
  for (const auto& [elastic, says] : std::vector<std::pair<std::string, std::string>>{
           {", elastic: {stiffness: 0, motor_inertia: 0.1}", "stiffness is 0 (must be positive)"},
           {", elastic: {stiffness: -3, motor_inertia: 0.1}", "stiffness is -3 (must be positive)"},
           {", elastic: {stiffness: 100, motor_inertia: 0}", "motor_inertia is 0 (must be positive)"}}) {
    const std::string bad = disk_file(dir, "bad.yaml", elastic);
    const CliRun r = klimt_cli(dir, "response " + bad + " --joint disk --modes" + out);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("bad.yaml:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

}  // namespace
