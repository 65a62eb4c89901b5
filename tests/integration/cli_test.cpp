// The command-line tool end to end: exit codes, messages, JSON.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "klimt/render.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int code = -1;
  bool signaled = false;
  std::string out, err;
};

// Runs the CLI with a time limit; stdout and stderr are captured separately.
CliRun klimt_cli(const std::string& args) {
  // This test process's own folder (mkdtemp), removed when the process ends.
  static const klimt::test::TempDir dir("klimt_cli");
  const std::string out = (dir / "out").string(), err = (dir / "err").string();
  const std::string cmd = "timeout 60 " + std::string(KLIMT_CLI) + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.signaled = WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) >= 124);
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

// A refused input: exit 1 and exactly one line on stderr, "error: ...", nothing on stdout.
void expect_one_message(const CliRun& r) {
  EXPECT_FALSE(r.signaled);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "not one line: " << r.err;
  EXPECT_EQ(r.err.back(), '\n') << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(Cli, EveryMalformedFileGivesExit1AndOneMessageNamingTheFile) {
  int files = 0;
  for (const auto& entry : fs::directory_iterator(src("tests/data/bad"))) {
    const std::string path = entry.path().string();
    SCOPED_TRACE(path);
    const CliRun r = klimt_cli("check " + path);
    expect_one_message(r);
    EXPECT_NE(r.err.find(entry.path().filename().string()), std::string::npos) << r.err;
    ++files;
  }
  EXPECT_GE(files, 15);
}

TEST(Cli, InfoOfTheM1OnM2Assembly) {
  const klimt::test::TempDir tmp("klimt_cli_mount");
  const fs::path dir = tmp.path();
  fs::create_directories(dir);
  const std::string k = (dir / "m1_on_m2.yaml").string();
  CliRun r = klimt_cli("mount " + src("assets/paper/m2.yaml") + " RTCP " + src("assets/paper/m1.yaml") + " -o " + k);
  ASSERT_EQ(r.code, 0) << r.err;
  r = klimt_cli("info " + k + " --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "m2");
  EXPECT_EQ(j["dof"], 2);
  EXPECT_EQ(j["links"], 3);
  EXPECT_EQ(j["bases"], nlohmann::json::array({"bottom"}));
  ASSERT_EQ(j["joints"].size(), 3u);
  EXPECT_EQ(j["joints"][2]["name"], "left");
  EXPECT_EQ(j["joints"][2]["dependent"], true);
  EXPECT_EQ(j["joints"][2]["depends_on"], nlohmann::json::array({"right"}));
  EXPECT_EQ(j["end_effectors"][0]["name"], "VTCP");
  EXPECT_EQ(j["end_effectors"][0]["kind"], "VTCP");
  EXPECT_EQ(j["class"]["open"], true);
  EXPECT_EQ(j["class"]["simple"], false);
  EXPECT_EQ(j["open_chains"][2]["path"], nlohmann::json::array({"bottom", "bottom", "left"}));

  r = klimt_cli("separate " + k + " m1 -o " + (dir / "parts").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "parts" / "m1.yaml"));
  EXPECT_TRUE(fs::exists(dir / "parts" / "m2.yaml"));
  r = klimt_cli("mount " + src("assets/paper/m1.yaml") + " VTCP " + src("assets/paper/m2.yaml") + " -o " +
                (dir / "never.yaml").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("VTCP"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "never.yaml"));
  fs::remove_all(dir);
}

TEST(Cli, FkByNameAndByOrder) {
  const std::string m2 = src("assets/paper/m2.yaml");
  CliRun a = klimt_cli("fk " + m2 + " --q 0.5 --frame RTCP --json");
  CliRun b = klimt_cli("fk " + m2 + " --q bottom=0.5 --frame RTCP --json");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  const nlohmann::json ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  EXPECT_EQ(ja, jb);
  EXPECT_EQ(ja["frame"], "RTCP");
  EXPECT_NEAR(ja["xyz"][2].get<double>(), 0.1, 1e-15);
  EXPECT_NEAR(ja["quat_wxyz"][0].get<double>(), std::cos(0.25), 1e-15);
  EXPECT_NEAR(ja["quat_wxyz"][3].get<double>(), std::sin(0.25), 1e-15);
  EXPECT_EQ(ja["matrix"].size(), 16u);

  CliRun all = klimt_cli("fk " + m2 + " --json");
  ASSERT_EQ(all.code, 0);
  EXPECT_EQ(nlohmann::json::parse(all.out).size(), 2u);  // link bottom and the RTCP

  for (const char* bad : {"--q 1,2", "--q nope=1", "--q abc", "--q bottom=nan", "--frame nothing"}) {
    SCOPED_TRACE(bad);
    const CliRun r = klimt_cli("fk " + m2 + " " + bad);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u);
  }
}

TEST(Cli, QReadsNumbersAsFilesDo) {
  // --q takes the files' number grammar: expressions such as pi/2, but only finite values.
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  const CliRun a = klimt_cli("fk " + ur5 + " --q 0,pi/2,0,0,0,-pi/4 --frame tool0 --json");
  const CliRun b =
      klimt_cli("fk " + ur5 + " --q 0,1.5707963267948966,0,0,0,-0.78539816339744828 --frame tool0 --json");
  const CliRun c =
      klimt_cli("fk " + ur5 + " --q 'shoulder_lift_joint=pi/2, wrist_3_joint=-pi/4' --frame tool0 --json");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  ASSERT_EQ(c.code, 0) << c.err;
  const auto ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out), jc = nlohmann::json::parse(c.out);
  for (int i = 0; i < 16; ++i) {
    EXPECT_NEAR(ja["matrix"][i].get<double>(), jb["matrix"][i].get<double>(), 1e-12) << i;
    EXPECT_NEAR(ja["matrix"][i].get<double>(), jc["matrix"][i].get<double>(), 1e-12) << i;
  }
  const std::string m2 = src("assets/paper/m2.yaml");
  for (const char* bad : {"--q 1/0", "--q bottom=1/0", "--q bottom=pi/"}) {
    SCOPED_TRACE(bad);
    const CliRun r = klimt_cli("fk " + m2 + " " + bad);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("is not a finite number"), std::string::npos) << r.err;
  }
}

TEST(Cli, AnUnknownNameIsReportedWithTheNearestOnes) {
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  for (const std::string& cmd : {"fk " + ur5 + " --frame tool_0",  //
                                 "ik " + ur5 + " --frame tool_0 --target 0.3,0,0.3,1,0,0,0",
                                 "ik-bench " + ur5 + " --frame tool_0 --samples 1"}) {
    SCOPED_TRACE(cmd);
    const CliRun r = klimt_cli(cmd);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: " + ur5 + ": no link or end effector named 'tool_0' (nearest: tool0", 0), 0u)
        << r.err;
  }
  const CliRun q = klimt_cli("fk " + ur5 + " --q elbow_jiont=1");
  EXPECT_EQ(q.code, 1) << q.err;
  EXPECT_EQ(q.err.rfind("error: --q: no joint named 'elbow_jiont' (nearest: elbow_joint", 0), 0u) << q.err;
}

TEST(Cli, UsageErrorsExitWith2) {
  EXPECT_EQ(klimt_cli("").code, 2);
  EXPECT_EQ(klimt_cli("frobnicate").code, 2);
  EXPECT_EQ(klimt_cli("fk").code, 2);
  EXPECT_EQ(klimt_cli("info --help").code, 0);
  EXPECT_EQ(klimt_cli("check " + src("assets/paper/m1.yaml") + " --strict").code, 0);
}

TEST(Cli, ConvertRoundTripKeepsFk) {
  const klimt::test::TempDir tmp("klimt_cli_convert");
  const fs::path dir = tmp.path();
  fs::create_directories(dir);
  const std::string urdf = (dir / "m2.urdf").string(), yaml = (dir / "m2.yaml").string();
  ASSERT_EQ(klimt_cli("convert " + src("assets/paper/m2.yaml") + " " + urdf).code, 0);
  ASSERT_EQ(klimt_cli("convert " + urdf + " " + yaml).code, 0);
  const CliRun a = klimt_cli("fk " + src("assets/paper/m2.yaml") + " --q 0.3 --frame RTCP --json");
  const CliRun b = klimt_cli("fk " + yaml + " --q 0.3 --frame RTCP --json");
  ASSERT_EQ(a.code, 0);
  ASSERT_EQ(b.code, 0) << b.err;
  const auto ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(ja["xyz"][i].get<double>(), jb["xyz"][i].get<double>(), 1e-12);
  fs::remove_all(dir);
}

TEST(Cli, IkSolvesABatchThatFkConfirms) {
  const klimt::test::TempDir tmp("klimt_cli_ik");
  const fs::path dir = tmp.path();
  fs::create_directories(dir);
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  // Targets from FK at known configurations.
  nlohmann::json targets = nlohmann::json::array();
  for (const char* q : {"0.1,-1.0,1.2,-0.3,0.8,0.2", "-0.8,-1.6,0.4,0.9,-1.1,2.0", "1.5,-0.5,-1.0,0.0,0.5,-0.7"}) {
    const CliRun f = klimt_cli("fk " + ur5 + " --q " + q + " --frame tool0 --json");
    ASSERT_EQ(f.code, 0) << f.err;
    const auto j = nlohmann::json::parse(f.out);
    targets.push_back({{"xyz", j["xyz"]}, {"quat_wxyz", j["quat_wxyz"]}});
  }
  targets.push_back({{"xyz", {2.0, 0, 0.3}}, {"quat_wxyz", {1, 0, 0, 0}}});  // out of reach
  const std::string file = (dir / "targets.json").string();
  std::ofstream(file) << targets.dump();
  const CliRun r = klimt_cli("ik " + ur5 + " --frame tool0 --targets " + file + " --json");
  EXPECT_EQ(r.code, 1);  // not every target was reached
  const auto results = nlohmann::json::parse(r.out);
  ASSERT_EQ(results.size(), 4u);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(results[i]["success"].get<bool>()) << results[i].dump();
    std::string q;
    for (const char* name : {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
                             "wrist_2_joint", "wrist_3_joint"})
      q += (q.empty() ? "" : ",") + std::string(name) + "=" + std::to_string(results[i]["q"][name].get<double>());
    const CliRun f = klimt_cli("fk " + ur5 + " --q " + q + " --frame tool0 --json");
    const auto j = nlohmann::json::parse(f.out);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(j["xyz"][k].get<double>(), targets[i]["xyz"][k].get<double>(), 1e-5);
  }
  EXPECT_FALSE(results[3]["success"].get<bool>());
  EXPECT_TRUE(results[3].contains("reason"));
  // The status beside success and reason: solved, or why not.
  for (int i = 0; i < 3; ++i) EXPECT_EQ(results[i]["status"], "solved");
  EXPECT_TRUE(results[3]["status"] == "out-of-time" || results[3]["status"] == "iteration-limit") << results[3].dump();

  std::ofstream(file) << "[{\"xyz\": [1, 2]}]";
  const CliRun bad = klimt_cli("ik " + ur5 + " --frame tool0 --targets " + file);
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.err.find("targets.json: entry 0: 'xyz'"), std::string::npos) << bad.err;
  const CliRun nonunit = klimt_cli("ik " + ur5 + " --frame tool0 --target 0.3,0,0.3,2,0,0,0");
  EXPECT_EQ(nonunit.code, 1);
  EXPECT_NE(nonunit.err.find("unit quaternion"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Cli, PlanWritesAJointTrajectory) {
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  const CliRun r = klimt_cli("plan " + ur5 + " " + src("scenes/programs/ur5_demo.yaml") + " --frame tool0 --rate 50 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["joint_names"].size(), 6u);
  EXPECT_EQ(j["joint_names"][0], "shoulder_pan_joint");
  const auto& pts = j["points"];
  ASSERT_GT(pts.size(), 100u);
  double last = -1;
  for (const auto& p : pts) {
    const double t = p["time_from_start"]["sec"].get<double>() + 1e-9 * p["time_from_start"]["nanosec"].get<double>();
    EXPECT_GT(t, last);
    last = t;
    EXPECT_EQ(p["positions"].size(), 6u);
    EXPECT_EQ(p["velocities"].size(), 6u);
    EXPECT_EQ(p["accelerations"].size(), 6u);
  }
  const std::vector<double> home{0, -1.5708, 0, -1.5708, 0, 0};
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(pts.back()["positions"][i].get<double>(), home[i], 1e-9);
    EXPECT_NEAR(pts.back()["velocities"][i].get<double>(), 0, 1e-9);
  }
  const CliRun csv = klimt_cli("plan " + ur5 + " " + src("scenes/programs/ur5_demo.yaml") + " --frame tool0 --rate 10 --csv");
  ASSERT_EQ(csv.code, 0);
  EXPECT_EQ(csv.out.rfind("time,q:shoulder_pan_joint,", 0), 0u);
  const klimt::test::TempDir tmp("klimt_cli_plan");
  const fs::path bad = tmp / "klimt_bad_program.yaml";
  std::ofstream(bad) << "- ptp: {to: [0, 0, 0, 0, 0, 0]}\n- lin: {to: {xyz: [3, 0, 0]}}\n";
  const CliRun e = klimt_cli("plan " + ur5 + " " + bad.string() + " --frame tool0 --json -o " + (tmp / "never.json").string());
  EXPECT_EQ(e.code, 1);
  EXPECT_NE(e.err.find("klimt_bad_program.yaml:2: motion 2 (lin)"), std::string::npos) << e.err;
  EXPECT_FALSE(fs::exists(tmp / "never.json"));
  fs::remove(bad);
}

TEST(Cli, SimulateFollowsAProgramAndWritesTheRecording) {
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  const klimt::test::TempDir tmp("klimt_cli_simulate");
  const fs::path csv = tmp / "klimt_simulate.csv";
  const CliRun r = klimt_cli("simulate " + ur5 + " --program " + src("scenes/programs/ur5_demo.yaml") +
                             " --frame tool0 --q0 0,-1.5708,0,-1.5708,0,0 --json --rate 50 --csv " + csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["duration"].get<double>(), 1.0);
  EXPECT_EQ(j["steps"].get<long>(), std::lround(j["duration"].get<double>() / 0.001));
  ASSERT_EQ(j["joints"].size(), 6u);
  for (const auto& [name, joint] : j["joints"].items()) {
    EXPECT_LT(joint["max_tracking_error"].get<double>(), 1e-3) << name;
    EXPECT_LE(joint["max_torque"].get<double>(), joint["effort_limit"].get<double>()) << name;
  }
  EXPECT_EQ(j["multibody"]["colliders"].get<int>(), j["multibody"]["links"].get<int>());
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("t,q.shoulder_pan_joint,", 0), 0u) << header;
  EXPECT_NE(header.find(",tau.wrist_3_joint,"), std::string::npos);
  EXPECT_NE(header.find(",qref.shoulder_pan_joint,"), std::string::npos);
  EXPECT_EQ(header.substr(header.size() - 7), ",energy");
  fs::remove(csv);
}

TEST(Cli, SimulateRejectsBadInputWithOneMessage) {
  const CliRun dt = klimt_cli("simulate " + src("assets/robots/industrial6.yaml") + " --dt -1");
  expect_one_message(dt);
  EXPECT_NE(dt.err.find("--dt"), std::string::npos) << dt.err;
  const klimt::test::TempDir tmp("klimt_cli_simulate_bad");
  const fs::path bad = tmp / "klimt_bad_torque.csv";
  std::ofstream(bad) << "t,a1\n0,1\n0.5,abc\n";
  const CliRun input = klimt_cli("simulate " + src("assets/robots/industrial6.yaml") + " --torque-input " + bad.string());
  expect_one_message(input);
  EXPECT_NE(input.err.find("klimt_bad_torque.csv:3: column 2: 'abc'"), std::string::npos) << input.err;
  fs::remove(bad);
}

TEST(Cli, IkBenchReportsTheProtocolFigures) {
  const CliRun r = klimt_cli("ik-bench " + src("assets/robots/puma560.yaml") + " --frame tool0 --samples 200 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["samples"], 200);
  EXPECT_GE(j["solve_rate"].get<double>(), 0.98);
  EXPECT_LE(j["median_us"].get<double>(), j["p99_us"].get<double>());
  EXPECT_GT(j["mean_us"].get<double>(), 0);
}

TEST(Cli, RenderWritesAPictureAndAnOrbitVideo) {
  const klimt::test::TempDir dir("klimt_cli_render");
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  const std::string png = (dir / "ur5.png").string();
  CliRun r = klimt_cli("render " + ur5 +
                       " --q shoulder_lift_joint=-1.2,elbow_joint=1.3 --size 320x240 --overlay frames,trail,labels"
                       " --camera 'azimuth=60;elevation=25' -o " + png);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("ur5.png"), std::string::npos) << r.out;
  const klimt::render::Image image = klimt::render::read_png(png);
  EXPECT_EQ(image.width, 320);
  EXPECT_EQ(image.height, 240);
  // The UR5's dark joints against the light ground and sky.
  int dark = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) dark += image.at(x, y)[0] < 60 && image.at(x, y)[2] < 60;
  EXPECT_GT(dark, 500);
  // The same with a look-at camera, and an orbit GIF of a robot without visuals.
  r = klimt_cli("render " + ur5 + " --size 200x150 --camera 'position=1.5,-1.5,1;target=0,0,0.4' --fov 50 -o " +
                (dir / "look.png").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string gif = (dir / "orbit.gif").string();
  r = klimt_cli("render " + src("assets/robots/puma560.yaml") + " --size 120x90 --orbit 1 --fps 10 -o " + gif);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("10 frames"), std::string::npos) << r.out;
  std::ifstream f(gif, std::ios::binary);
  std::string head(6, '\0');
  f.read(head.data(), 6);
  EXPECT_EQ(head, "GIF89a");
}

TEST(Cli, RenderRejectsBadInputWithOneMessage) {
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  const klimt::test::TempDir tmp("klimt_cli_render_bad");
  const fs::path out = tmp / "klimt_cli_render_bad.png";
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"render " + ur5 + " --size 12x -o " + out.string(), "'12x'"},
      {"render " + ur5 + " --q 1,2 -o " + out.string(), "--q"},
      {"render " + ur5 + " --q elbow_joint=abc -o " + out.string(), "'abc'"},
      {"render " + ur5 + " --overlay frames,sparkles -o " + out.string(), "'sparkles'"},
      {"render " + ur5 + " --camera 'position=1,2' -o " + out.string(), "'1,2'"},
      {"render " + ur5 + " --camera 'follow=nowhere' -o " + out.string(), "'nowhere'"},
      {"render " + ur5 + " -o " + (tmp / "klimt.bmp").string(), "klimt.bmp"},
      {"render " + src("tests/data/bad/missing_mesh.urdf") + " -o " + out.string(), "missing_mesh.urdf"},
      {"render /no/such/robot.urdf -o " + out.string(), "/no/such/robot.urdf"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const CliRun r = klimt_cli(c.args);
    expect_one_message(r);
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(klimt_cli("render " + ur5).code, 2);  // no -o: usage
}

// A passive double pendulum: no torque, RK4 by default, its energy kept.
const char* const kPendulum = R"(
name: double_pendulum
links:
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, successors: [{name: lower, origin: {xyz: [0.5, 0, 0]}}],
     inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.021, 0.021, 0, 0, 0]}}
  - {name: lower, joint: {type: revolute, axis: [0, 1, 0]},
     inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.021, 0.021, 0, 0, 0]}}
bases: [{name: upper, origin: {xyz: [0, 0, 2]}}]
)";

TEST(Cli, SimulatePassiveSwingsFreelyAndKeepsItsEnergy) {
  const klimt::test::TempDir tmp("klimt_cli_passive");
  const fs::path model = tmp / "pendulum.yaml";
  std::ofstream(model) << kPendulum;
  const CliRun r = klimt_cli("simulate " + model.string() + " --passive --q0 0.3,0.8 --duration 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["controller"], "passive");
  EXPECT_EQ(j["integrator"], "rk4");
  EXPECT_EQ(j["steps"].get<long>(), 2000);
  for (const char* joint : {"upper", "lower"}) {
    EXPECT_EQ(j["joints"][joint]["max_torque"].get<double>(), 0.0) << joint;
    EXPECT_GT(j["joints"][joint]["max_tracking_error"].get<double>(), 1.0) << joint;  // it swung away from q0
  }
  EXPECT_LT(j["energy"]["max_relative_drift"].get<double>(), 1e-9);  // measured 4e-11
}

// --floating-base frees a robot's root (issue 11): the quadruped stands on the ground under PD,
// falls ballistically without it, and keeps its momentum with no gravity while a leg swings.
TEST(Cli, SimulateFloatingBase) {
  const klimt::test::TempDir tmp("klimt_cli_floating");
  const std::string robot = src("assets/robots/quadruped.yaml"), csv = (tmp / "stand.csv").string();
  const CliRun stand = klimt_cli("simulate " + robot + " --floating-base --base-xyz 0,0,0.42 --ground --controller pd "
                                 "--duration 2 --json --csv " + csv);
  ASSERT_EQ(stand.code, 0) << stand.err;
  const auto j = nlohmann::json::parse(stand.out);
  EXPECT_EQ(j["base"]["link"], "torso");
  // Standing, not lying on the ground: with the default PD gains (diag(M) omega^2) the knees give
  // 0.15 rad and the landing sets it back 7.6 cm (measured); it stands at 0.373 m.
  EXPECT_GT(j["base"]["xyz"][2].get<double>(), 0.33);
  EXPECT_LT(std::abs(j["base"]["xyz"][0].get<double>()), 0.15);
  EXPECT_LT(std::abs(j["momentum"]["linear"][2].get<double>()), 0.1);
  EXPECT_FALSE(j["joints"].contains("torso"));  // the root is no joint of the table
  EXPECT_TRUE(j["joints"].contains("fl_knee"));
  std::ifstream f(csv);
  std::string header;
  std::getline(f, header);
  EXPECT_NE(header.find(",base.x,base.y,base.z,base.qw,base.qx,base.qy,base.qz,com.x,com.y,com.z,p.x,p.y,p.z,L.x,L.y,L.z"),
            std::string::npos) << header;
  // Free fall: the centre of mass drops by g t^2 / 2 whatever the legs do.
  const CliRun fall = klimt_cli("simulate " + robot + " --floating-base --base-xyz 0,0,5 --passive --duration 0.5 --json");
  ASSERT_EQ(fall.code, 0) << fall.err;
  const auto jf = nlohmann::json::parse(fall.out);
  // (its momentum: M g t, M = 11.6 kg, t = 0.5 s)
  EXPECT_NEAR(jf["momentum"]["linear"][2].get<double>(), -11.6 * 9.80665 * 0.5, 1e-6);
  EXPECT_NEAR(jf["momentum"]["linear"][0].get<double>(), 0, 1e-9);
  EXPECT_LT(jf["base"]["xyz"][2].get<double>(), 5 - 1.2);
  // No gravity, a hip set swinging: the momentum of the whole stays what it was (to Bullet's
  // first-order integration of a free base: 0.4 % of it in 1 s, see floating_sim_test.cpp).
  const std::string csv2 = (tmp / "swing.csv").string();
  const CliRun swing = klimt_cli("simulate " + robot + " --floating-base --base-xyz 0,0,1 --passive --gravity 0,0,0 "
                                 "--qd0 fl_hip=3,hr_knee=-2 --duration 1 --rate 0 --csv " + csv2);
  ASSERT_EQ(swing.code, 0) << swing.err;
  std::ifstream g(csv2);
  std::string line, first, last;
  std::getline(g, header);
  std::getline(g, first);
  while (std::getline(g, line)) last = line;
  auto tail6 = [](const std::string& row) {
    std::vector<double> v;
    std::stringstream ss(row);
    for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
    return std::vector<double>(v.end() - 6, v.end());  // p.x .. L.z
  };
  const std::vector<double> a = tail6(first), b = tail6(last);
  double moving = 0;
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(a[k], b[k], 1e-2 * std::max(std::abs(a[k]), 0.1)) << k;
    moving += std::abs(a[k]);
  }
  EXPECT_GT(moving, 0.1);
  // Refused: a root that already moves, options that do not go together, values of the wrong shape.
  const fs::path pendulum = tmp / "pendulum.yaml";
  std::ofstream(pendulum) << kPendulum;
  for (const std::string& args : {"simulate " + pendulum.string() + " --floating-base",
                                  "simulate " + robot + " --base-xyz 0,0,1",
                                  "simulate " + robot + " --floating-base --gravity 0,-9.8",
                                  "simulate " + robot + " --floating-base --qd0 elbow=1"}) {
    SCOPED_TRACE(args);
    expect_one_message(klimt_cli(args));
  }
}

TEST(Cli, SimulateFollowsAPositionInput) {
  const klimt::test::TempDir tmp("klimt_cli_position");
  const fs::path model = tmp / "pendulum.yaml", input = tmp / "positions.csv", csv = tmp / "out.csv";
  std::ofstream(model) << kPendulum;
  std::ofstream(input) << "t,upper,lower\n0,0.3,0.8\n1,0.6,0.2\n";
  const CliRun r = klimt_cli("simulate " + model.string() + " --position-input " + input.string() +
                             " --q0 0.3,0.8 --duration 2 --json --csv " + csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_LT(j["joints"]["upper"]["max_tracking_error"].get<double>(), 0.02);  // measured 1.9e-3
  EXPECT_LT(j["joints"]["lower"]["max_tracking_error"].get<double>(), 0.04);  // measured 3.7e-3
  // The last sample (t = 2) stands at the input's last row, held after its end.
  std::ifstream in(csv);
  std::string line, last;
  while (std::getline(in, line)) last = line;
  double t = 0, q1 = 0, q2 = 0;
  ASSERT_EQ(std::sscanf(last.c_str(), "%lf,%lf,%lf", &t, &q1, &q2), 3) << last;
  EXPECT_DOUBLE_EQ(t, 2.0);
  EXPECT_NEAR(q1, 0.6, 1e-6);
  EXPECT_NEAR(q2, 0.2, 1e-6);
}

TEST(Cli, CheckStrictFailsOnAWarningWithOneMessage) {
  const klimt::test::TempDir tmp("klimt_cli_strict");
  const fs::path urdf = tmp / "no_inertial.urdf";
  std::ofstream(urdf) << "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" type=\"revolute\">"
                         "<parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 0 1\"/>"
                         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
  const CliRun plain = klimt_cli("check " + urdf.string());
  EXPECT_EQ(plain.code, 0) << plain.err;
  EXPECT_EQ(plain.err.rfind("warning: ", 0), 0u) << plain.err;
  EXPECT_NE(plain.err.find("no <inertial>"), std::string::npos) << plain.err;
  const CliRun strict = klimt_cli("check --strict " + urdf.string());
  expect_one_message(strict);
  EXPECT_NE(strict.err.find("no_inertial.urdf"), std::string::npos) << strict.err;
  EXPECT_NE(strict.err.find("(--strict)"), std::string::npos) << strict.err;
}

TEST(Cli, RunWritesAGifAndEveryFrame) {
  const klimt::test::TempDir tmp("klimt_cli_run_frames");
  const fs::path dir = tmp / "out";
  const CliRun r = klimt_cli("run " + src("scenes/paper_m1_on_m2.yaml") + " --size 64x48 --fps 5 --gif --frames --no-plots --quiet -o " +
                             dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(std::ifstream(dir / "report.json"));
  const int frames = report["video"]["frames"].get<int>();
  EXPECT_GT(frames, 20);
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(dir / "frames")) pngs += e.path().extension() == ".png";
  EXPECT_EQ(pngs, frames);
  const klimt::render::Image first = klimt::render::read_png((dir / "frames" / "frame_00000.png").string());
  EXPECT_EQ(first.width, 64);
  EXPECT_EQ(first.height, 48);
  std::ifstream gif(dir / "video.gif", std::ios::binary);
  std::string head(6, '\0');
  gif.read(head.data(), 6);
  EXPECT_EQ(head, "GIF89a");
  EXPECT_GT(fs::file_size(dir / "video.gif"), 1000u);
}

// fk --json of `q` at `frame`: "X,Y,Z,QW,QX,QY,QZ" for --target.
std::string fk_target(const std::string& model, const std::string& q, const std::string& frame) {
  const CliRun f = klimt_cli("fk " + model + " --q " + q + " --frame " + frame + " --json");
  EXPECT_EQ(f.code, 0) << f.err;
  const auto j = nlohmann::json::parse(f.out);
  std::ostringstream t;
  t.precision(17);
  for (const auto& v : j["xyz"]) t << v.get<double>() << ",";
  for (int i = 0; i < 4; ++i) t << j["quat_wxyz"][i].get<double>() << (i < 3 ? "," : "");
  return t.str();
}

TEST(Cli, IkOptionsSeedTolerancesBudgetPositionOnlyAndNullSpace) {
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  const std::string target = fk_target(ur5, "0.1,-1.0,1.2,-0.3,0.8,0.2", "tool0");
  // A seed next to the configuration that made the target lands on it (the same branch), to the
  // tolerances asked.
  CliRun r = klimt_cli("ik " + ur5 + " --frame tool0 --target " + target +
                       " --seed 0.12,-0.98,1.18,-0.32,0.82,0.18 --tol-pos 1e-9 --tol-rot 1e-8 --budget-ms 200 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_LT(j["pos_error"].get<double>(), 1e-9);
  EXPECT_LT(j["rot_error"].get<double>(), 1e-8);
  const double expected[6] = {0.1, -1.0, 1.2, -0.3, 0.8, 0.2};
  int k = 0;
  for (const char* name : {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"})
    EXPECT_NEAR(j["q"][name].get<double>(), expected[k++], 1e-6) << name;
  // Position only: an orientation no pose of the arm has there is ignored.
  r = klimt_cli("ik " + ur5 + " --frame tool0 --target 0.3,0.2,0.4,1,0,0,0 --position-only --json");
  ASSERT_EQ(r.code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_LT(j["pos_error"].get<double>(), 1e-6);
  // Every redundancy resolution of the 7-DoF arm reaches the target.
  const std::string seven = src("assets/robots/seven_dof.yaml");
  const std::string t7 = fk_target(seven, "0.3,0.4,-0.5,0.9,0.2,0.6,0.1", "tool0");
  for (const char* ns : {"none", "seed", "mid-range"}) {
    SCOPED_TRACE(ns);
    r = klimt_cli("ik " + seven + " --frame tool0 --target " + t7 + " --null-space " + ns + " --json");
    ASSERT_EQ(r.code, 0) << r.err;
    j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["status"], "solved");
    EXPECT_LT(j["pos_error"].get<double>(), 1e-5);
  }
  r = klimt_cli("ik-bench " + src("assets/robots/puma560.yaml") + " --frame tool0 --samples 50 --seed 3 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["samples"], 50);
}

// The planned duration of a JointTrajectory JSON.
double duration_of(const nlohmann::json& trajectory) {
  const auto& t = trajectory["points"].back()["time_from_start"];
  return t["sec"].get<double>() + 1e-9 * t["nanosec"].get<double>();
}

TEST(Cli, PlanProfilesEndAtTheSamePoseInTheirOwnTime) {
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  std::vector<double> durations;
  nlohmann::json first_end;
  for (const char* profile : {"trapezoidal", "double-s", "quintic"}) {
    SCOPED_TRACE(profile);
    const CliRun r = klimt_cli("plan " + ur5 + " " + src("scenes/programs/ur5_demo.yaml") + " --frame tool0 --rate 10 --json --profile " + profile);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    durations.push_back(duration_of(j));
    const auto& end = j["points"].back()["positions"];
    if (first_end.is_null()) first_end = end;
    for (size_t i = 0; i < end.size(); ++i) EXPECT_NEAR(end[i].get<double>(), first_end[i].get<double>(), 1e-9);
  }
  // A jerk-limited profile takes longer than the trapezoid under the same limits, and the
  // quintic (no constant-velocity phase) longer still: measured 10.6, 11.1, 17.0 s.
  EXPECT_LT(durations[0], durations[1]);
  EXPECT_LT(durations[1], durations[2]);
}

TEST(Cli, SimulateControllerIntegratorAndGround) {
  const klimt::test::TempDir tmp("klimt_cli_sim_options");
  // The pendulum hung 0.6 m above the ground, with colliders along its links: 1 m of arm
  // reaches below z = 0.
  const fs::path model = tmp / "pendulum.yaml";
  std::ofstream(model) << R"(
name: low_pendulum
links:
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, successors: [{name: lower, origin: {xyz: [0.5, 0, 0]}}],
     inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.021, 0.021, 0, 0, 0]},
     collision: [{box: [0.5, 0.04, 0.04], origin: {xyz: [0.25, 0, 0]}}]}
  - {name: lower, joint: {type: revolute, axis: [0, 1, 0]},
     inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.021, 0.021, 0, 0, 0]},
     collision: [{box: [0.5, 0.04, 0.04], origin: {xyz: [0.25, 0, 0]}}]}
bases: [{name: upper, origin: {xyz: [0, 0, 0.6]}}]
)";
  auto run = [&](const std::string& options) {
    const CliRun r = klimt_cli("simulate " + model.string() + " --q0 0.3,0.8 --duration 1.5 --json " + options);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json::object();
  };
  const auto pd = run("--controller pd --integrator rk4");
  EXPECT_EQ(pd["controller"], "pd");
  EXPECT_EQ(pd["integrator"], "rk4");
  EXPECT_LT(pd["joints"]["upper"]["max_tracking_error"].get<double>(), 0.1);  // PD holds q0 near
  const auto euler = run("--passive --integrator euler");
  EXPECT_EQ(euler["integrator"], "euler");
  EXPECT_GT(euler["energy"]["max_relative_drift"].get<double>(), 1e-6);  // Euler drifts, RK4 does not
  // Swinging down, the arm meets the ground only when there is one.
  EXPECT_EQ(run("--passive")["contact_samples"].get<int>(), 0);
  EXPECT_GT(run("--passive --ground")["contact_samples"].get<int>(), 0);
}

TEST(Cli, RenderGeometryKinds) {
  const klimt::test::TempDir tmp("klimt_cli_geometry");
  const std::string ur5 = klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf");
  std::map<std::string, klimt::render::Image> pictures;
  for (const char* kind : {"visual", "collision", "generated"}) {
    const std::string png = (tmp / (std::string(kind) + ".png")).string();
    const CliRun r = klimt_cli("render " + ur5 + " --q shoulder_lift_joint=-1.2,elbow_joint=1.3 --size 160x120 --geometry " + kind + " -o " + png);
    ASSERT_EQ(r.code, 0) << kind << ": " << r.err;
    pictures[kind] = klimt::render::read_png(png);
  }
  // Three different pictures of the same pose: the visual meshes, the collision meshes, and the
  // paper's generated geometry from the kinematics.
  EXPECT_GT(klimt::render::compare_images(pictures["visual"], pictures["collision"]).fraction_over, 0.001);
  EXPECT_GT(klimt::render::compare_images(pictures["visual"], pictures["generated"]).fraction_over, 0.001);
  EXPECT_GT(klimt::render::compare_images(pictures["collision"], pictures["generated"]).fraction_over, 0.001);
}

TEST(Cli, PackagePathResolvesPackageUris) {
  const klimt::test::TempDir tmp("klimt_cli_package");
  fs::create_directories(tmp / "root" / "mypkg" / "meshes");
  std::ofstream(tmp / "root" / "mypkg" / "meshes" / "tri.stl")
      << "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\nendsolid t\n";
  const fs::path urdf = tmp / "robot" / "r.urdf";
  fs::create_directories(urdf.parent_path());
  std::ofstream(urdf) << "<robot name=\"r\"><link name=\"a\"><visual><geometry><mesh filename=\"package://mypkg/meshes/tri.stl\"/>"
                         "</geometry></visual></link></robot>";
  const CliRun missing = klimt_cli("check " + urdf.string());
  expect_one_message(missing);
  EXPECT_NE(missing.err.find("package://mypkg/meshes/tri.stl' not found"), std::string::npos) << missing.err;
  const std::string root = (tmp / "root").string();
  for (const char* command : {"check", "info", "fk"}) {
    SCOPED_TRACE(command);
    const CliRun r = klimt_cli(std::string(command) + " " + urdf.string() + " --package-path " + root);
    EXPECT_EQ(r.code, 0) << r.err;
  }
  // The same folder from the environment.
  ::setenv("KLIMT_PACKAGE_PATH", root.c_str(), 1);
  const CliRun env = klimt_cli("check " + urdf.string());
  ::unsetenv("KLIMT_PACKAGE_PATH");
  EXPECT_EQ(env.code, 0) << env.err;
}

}  // namespace

// CAD files (issue 12): an OpenHRP robot wherever a robot file is asked for, klimt import with and
// without a map, a refused file in one located line.
namespace {
std::string shared_cad(const std::string& rel) { return std::string(KLIMT_SHARED_ROBOTS) + "/../cad/" + rel; }
}  // namespace

TEST(Cli, CadRobotsAndImport) {
  const CliRun info = klimt_cli("info --json " + shared_cad("openhrp3_PA10/pa10.main.wrl"));
  ASSERT_EQ(info.code, 0) << info.err;
  EXPECT_EQ(nlohmann::json::parse(info.out)["dof"], 9);
  const CliRun fk = klimt_cli("fk --json --frame J1 " + shared_cad("openhrp3_PA10/pa10.main.wrl"));
  ASSERT_EQ(fk.code, 0) << fk.err;
  EXPECT_NEAR(nlohmann::json::parse(fk.out)["xyz"][2].get<double>(), 0.2, 1e-12) << fk.out;
  const CliRun list = klimt_cli("import " + shared_cad("openhrp3_PA10/j2.wrl"));
  ASSERT_EQ(list.code, 0) << list.err;
  EXPECT_NE(list.out.find("J2 (VRMLTransform), 96 triangles"), std::string::npos) << list.out;

  klimt::test::TempDir dir("klimt_cli_cad");
  {
    std::ofstream map(dir / "map.yaml");
    map << "links:\n  - {name: base, nodes: [BASE]}\n  - name: link1\n    nodes: [J1]\n"
           "    joint: {type: revolute, axis: [0, 0, 1], point: [0, 0, 0.2]}\n";
  }
  const std::string out = (dir / "pa10.yaml").string();
  const CliRun imp = klimt_cli("import " + shared_cad("openhrp3_PA10/pa10.main.wrl") + " --map " + (dir / "map.yaml").string() +
                               " -o " + out);
  ASSERT_EQ(imp.code, 0) << imp.err;
  EXPECT_TRUE(fs::exists(dir / "pa10_link1.stl"));
  const CliRun back = klimt_cli("info --json " + out);
  ASSERT_EQ(back.code, 0) << back.err;
  EXPECT_EQ(nlohmann::json::parse(back.out)["dof"], 1);
  // --map without -o is a usage error of the command: one line, exit 1.
  expect_one_message(klimt_cli("import " + shared_cad("openhrp3_PA10/j2.wrl") + " --map " + (dir / "map.yaml").string()));
  // A Joint under a Transform that is not the identity: one located line.
  {
    std::ofstream bad(dir / "bad.wrl");
    bad << "#VRML V2.0 utf8\nPROTO Joint [ exposedField MFNode children [] exposedField SFString jointType \"\" ]\n"
           "{ Transform { children IS children } }\nPROTO Humanoid [ exposedField MFNode humanoidBody [] ]\n"
           "{ Group { children IS humanoidBody } }\nDEF R Humanoid { humanoidBody [ DEF A Joint { jointType \"fixed\"\n"
           "children [ Transform { translation 0 0 1 children [ DEF B Joint { jointType \"rotate\" } ] } ] } ] }\n";
  }
  const CliRun refused = klimt_cli("info " + (dir / "bad.wrl").string());
  expect_one_message(refused);
  EXPECT_NE(refused.err.find("bad.wrl:7: Joint 'B' is not in a correct place"), std::string::npos) << refused.err;
}
