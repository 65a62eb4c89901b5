// `klimt run` end to end: every shipped scene at low resolution, the facts of its report (the box
// ends at its place, tracking errors and torques within limits, the video's frame count and
// duration read back from the MP4), and the errors that must stop a run before any output.
extern "C" {
#include <libavformat/avformat.h>
}
#include <gtest/gtest.h>

#include <algorithm>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/scene.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CliRun {
  int code = -1;
  std::string out, err;
};

// This test process's own folder (mkdtemp), removed with everything in it when the process ends.
fs::path scratch() {
  static const klimt::test::TempDir dir("klimt_run_test");
  return dir.path();
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Runs the CLI in the source folder (so that `klimt run` finds scenes/demo.yaml) with a limit.
CliRun klimt_cli(const std::string& args, int limit_s = 120) {
  const std::string out = (scratch() / "stdout").string(), err = (scratch() / "stderr").string();
  const std::string cmd = "cd " + klimt::test::source_path("") + " && KLIMT_SHARED_ROBOTS=" + KLIMT_SHARED_ROBOTS + " timeout " +
                          std::to_string(limit_s) + " " + KLIMT_CLI + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

// Runs a scene into a fresh folder and returns its report.
json run_scene(const std::string& scene, const std::string& options, fs::path& dir) {
  dir = scratch() / fs::path(scene).stem();
  fs::remove_all(dir);
  const CliRun r = klimt_cli("run " + scene + " -o " + dir.string() + " --quiet " + options);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  if (r.code != 0) return json::object();
  return json::parse(slurp(dir / "report.json"));
}

// Video packets and duration of an MP4, read back with libavformat.
struct VideoFacts {
  int frames = 0, width = 0, height = 0;
  double duration = 0, fps = 0;
};
VideoFacts read_video(const fs::path& path) {
  VideoFacts v;
  AVFormatContext* ctx = nullptr;
  if (avformat_open_input(&ctx, path.c_str(), nullptr, nullptr) != 0) {
    ADD_FAILURE() << "cannot open " << path;
    return v;
  }
  avformat_find_stream_info(ctx, nullptr);
  const int s = av_find_best_stream(ctx, AVMEDIA_TYPE_VIDEO, -1, -1, nullptr, 0);
  if (s >= 0) {
    const AVStream* st = ctx->streams[s];
    v.width = st->codecpar->width;
    v.height = st->codecpar->height;
    v.fps = av_q2d(st->avg_frame_rate);
    AVPacket* pkt = av_packet_alloc();
    while (av_read_frame(ctx, pkt) >= 0) {
      if (pkt->stream_index == s) ++v.frames;
      av_packet_unref(pkt);
    }
    av_packet_free(&pkt);
    if (st->duration != AV_NOPTS_VALUE) v.duration = st->duration * av_q2d(st->time_base);
  }
  avformat_close_input(&ctx);
  return v;
}

const json& joint(const json& interval, const std::string& name) {
  for (const json& j : interval["joints"])
    if (j["name"] == name) return j;
  static const json none;
  ADD_FAILURE() << "no joint " << name;
  return none;
}

// Tracking errors of the named joints and every torque within the effort limits.
void expect_tracking(const json& report, const std::vector<std::string>& joints, double max_error) {
  const json& all = report["overall"];
  EXPECT_TRUE(all["torque_within_limits"].get<bool>());
  for (const std::string& n : joints) {
    const json& j = joint(all, n);
    EXPECT_LT(j["max_tracking_error"].get<double>(), max_error) << n;
    if (j.contains("effort_limit") && j["effort_limit"].is_number()) {
      EXPECT_LE(j["max_torque"].get<double>(), j["effort_limit"].get<double>() * (1 + 1e-9)) << n;
    }
  }
}

TEST(Run, DemoGraspsCarriesAndPlacesTheBox) {
  fs::path dir;
  const json r = run_scene("scenes/demo.yaml", "--size 160x120 --fps 10", dir);
  ASSERT_FALSE(r.empty());
  EXPECT_GT(r["duration"].get<double>(), 8);
  EXPECT_GT(r["wall_time"].get<double>(), 0);
  // The grasp: held by the fingers, lifted, and put down within 1 cm of its place.
  ASSERT_EQ(r["grasps"].size(), 1u);
  const json& g = r["grasps"][0];
  EXPECT_EQ(g["mechanism"], "fingers");
  EXPECT_TRUE(g["held"].get<bool>());
  EXPECT_EQ(g["gripped_by"].size(), 4u);  // the four distal links
  EXPECT_GT(g["max_lift"].get<double>(), 0.1);
  EXPECT_LT(g["place_error"].get<double>(), 0.01);  // measured 9e-4
  EXPECT_TRUE(r["grasp_success"].get<bool>());
  // The arm tracks its plan; the fingers stop at the box (their error is the squeeze).
  expect_tracking(r, {"arm.a1", "arm.a2", "arm.a3", "arm.a4", "arm.a5", "arm.a6"}, 0.01);
  // Contacts between the fingers and the box while it is carried (program entry 6).
  bool fingers = false;
  for (const json& p : r["motions"][5]["contacts"]["pairs"])
    fingers = fingers || (p["a"].get<std::string>().find("distal") != std::string::npos &&
                          p["b"].get<std::string>().find("box") != std::string::npos);
  EXPECT_TRUE(fingers);
  // The video: one frame every 1/fps of simulated time, read back from the file.
  const int frames = static_cast<int>(std::floor(r["duration"].get<double>() * 10 + 1e-9)) + 1;
  EXPECT_EQ(r["video"]["frames"].get<int>(), frames);
  const VideoFacts v = read_video(dir / "video.mp4");
  EXPECT_EQ(v.frames, frames);
  EXPECT_EQ(v.width, 160);
  EXPECT_EQ(v.height, 120);
  EXPECT_NEAR(v.fps, 10, 1e-6);
  EXPECT_NEAR(v.duration, frames / 10.0, 0.11);
  // The plots and the CSV.
  for (const char* f : {"joint_positions.png", "joint_velocities.png", "joint_torques.png", "tracking_error.png"})
    EXPECT_GT(fs::file_size(dir / f), 10000u) << f;
  const std::string csv = slurp(dir / "trajectory.csv");
  EXPECT_EQ(csv.rfind("t,q_plan:arm.a1,", 0), 0u);  // ROBOT.JOINT: the scene has two robots
  EXPECT_NE(csv.find(",tau:hand.f1_proximal"), std::string::npos);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 900);
}

// The demo scene with its program replaced by `program` (the model paths made absolute), written
// into the test's scratch folder.
fs::path demo_with_program(const std::string& name, const std::string& program) {
  std::string text = slurp(klimt::test::source_path("scenes/demo.yaml"));
  const size_t a = text.find("program:\n"), b = text.find("simulation:\n");
  EXPECT_TRUE(a != std::string::npos && b != std::string::npos);
  text = text.substr(0, a) + "program:\n" + program + text.substr(b);
  for (size_t at; (at = text.find("../assets/")) != std::string::npos;)
    text.replace(at, 10, klimt::test::source_path("assets/"));
  const fs::path path = scratch() / (name + ".yaml");
  std::ofstream(path) << text;
  return path;
}

// Held means gripped and lifted: fingers closed on the box that never lift it, and fingers
// closed short of it, are no hold (the report once counted any contact as held).
TEST(Run, AGraspThatDoesNotLiftIsNotHeld) {
  const std::string approach =
      "  - ptp: {robot: arm, to: {xyz: [0.7, -0.35, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.5}\n"
      "  - lin: {robot: arm, to: {xyz: [0.7, -0.35, 0.445], rpy: [3.14159, 0, 0]}, speed: 0.15}\n";
  fs::path dir;
  const json squeezed = run_scene(demo_with_program("grip_no_lift", approach +
                                      "  - grip: {robot: hand, close: 0.3, speed: 0.4}\n  - wait: 0.3\n"
                                      "  - grip: {robot: hand, open: true, speed: 0.4}\n").string(),
                                  "--no-video --no-plots", dir);
  ASSERT_EQ(squeezed["grasps"].size(), 1u);
  const json& g = squeezed["grasps"][0];
  EXPECT_GE(g["gripped_by"].size(), 2u) << g.dump();  // the fingers did close on it
  EXPECT_LT(g["max_lift"].get<double>(), 0.005);
  EXPECT_FALSE(g["held"].get<bool>());
  EXPECT_FALSE(squeezed["grasp_success"].get<bool>());
  // Closed to 0.05 rad: the fingertips stop short of the box (they reach it at about 0.11).
  const json short_of_it = run_scene(demo_with_program("grip_short", approach +
                                         "  - grip: {robot: hand, close: 0.05, speed: 0.4}\n  - wait: 0.3\n"
                                         "  - lin: {robot: arm, to: {xyz: [0.7, -0.35, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.2}\n").string(),
                                     "--no-video --no-plots", dir);
  ASSERT_EQ(short_of_it["grasps"].size(), 1u);
  EXPECT_TRUE(short_of_it["grasps"][0]["gripped_by"].empty());
  EXPECT_FALSE(short_of_it["grasps"][0]["held"].get<bool>());
  EXPECT_FALSE(short_of_it["grasp_success"].get<bool>());
}

// Removes every key that holds a wall-clock time or a figure made from one (real_time_factor):
// they differ from run to run by nature.
json without_wall_times(json j) {
  if (j.is_object()) {
    json out = json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key().find("wall") == std::string::npos && it.key() != "real_time_factor")
        out[it.key()] = without_wall_times(it.value());
    return out;
  }
  if (j.is_array())
    for (json& e : j) e = without_wall_times(e);
  return j;
}

// A scene run twice gives the same trajectory.csv bytes and the same report, wall times apart.
TEST(Run, TheSameSceneTwiceGivesTheSameBytes) {
  fs::path first, second;
  const json a = run_scene("scenes/demo.yaml", "--no-video --no-plots", first);
  const fs::path kept = scratch() / "demo_first";
  fs::remove_all(kept);
  fs::rename(first, kept);
  const json b = run_scene("scenes/demo.yaml", "--no-video --no-plots", second);
  ASSERT_FALSE(a.empty() || b.empty());
  const std::string csv = slurp(kept / "trajectory.csv");
  ASSERT_GT(csv.size(), 100000u);
  EXPECT_TRUE(csv == slurp(second / "trajectory.csv")) << "trajectory.csv differs";
  EXPECT_TRUE(without_wall_times(a) == without_wall_times(b)) << json::diff(without_wall_times(a), without_wall_times(b)).dump();
  EXPECT_NE(without_wall_times(a).dump().find("place_error"), std::string::npos);
}

TEST(Run, PaperM1OnM2OpensAndCloses) {
  fs::path dir;
  const json r = run_scene("scenes/paper_m1_on_m2.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  expect_tracking(r, {"m2.bottom", "m1.right", "m1.left"}, 2e-3);  // measured 1.7e-4 at most
  // left = -right, a gear row: measured 0, as in the unit test (1e-12 there).
  EXPECT_LT(r["residuals"]["coupling"].get<double>(), 1e-9);
  EXPECT_TRUE(r["video"].is_null());
  EXPECT_FALSE(fs::exists(dir / "video.mp4"));
}

TEST(Run, SevenDofFollowsLinesAndArcs) {
  fs::path dir;
  const json r = run_scene("scenes/seven_dof.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  // Measured 1.5e-4 at most.
  expect_tracking(r, {"lift", "shoulder_yaw", "shoulder_pitch", "elbow_pitch", "wrist_roll", "wrist_pitch", "tool_roll"}, 2e-3);
  EXPECT_EQ(r["motions"].size(), 6u);
  EXPECT_TRUE(r["overall"]["saturation_events"].empty());
}

TEST(Run, MobileManipulatorDrivesPicksAndPlaces) {
  fs::path dir;
  const json r = run_scene("scenes/mobile.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  expect_tracking(r, {"base_x", "base_y", "base_yaw", "arm_j1", "arm_j2", "arm_j3"}, 0.01);
  ASSERT_EQ(r["grasps"].size(), 1u);
  EXPECT_EQ(r["grasps"][0]["mechanism"], "suction");
  EXPECT_LT(r["grasps"][0]["place_error"].get<double>(), 3e-3);  // measured 2.5e-4
  EXPECT_TRUE(r["grasp_success"].get<bool>());
}

// A work cell (issue 11): two arms of one model on the ground hand a part over. Each Cartesian
// target moves its own robot (the other's planned joints stay where they are) but in the two
// `parallel:` blocks, which start together; the second arm's joints are its own (prefixed, not
// the first's), and the part ends where it should.
TEST(Run, TwoArmsOnTheGroundHandAPartOver) {
  fs::path dir;
  const json r = run_scene("scenes/two_arms.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  ASSERT_EQ(r["robots"].size(), 2u);
  EXPECT_TRUE(r["robots"][1]["mounted_on"].is_null());
  EXPECT_EQ(r["robots"][1]["tcp"], "right/flange");
  EXPECT_EQ(r["robots"][1]["joints"][0], "right.a1");
  ASSERT_EQ(r["grasps"].size(), 2u);
  EXPECT_EQ(r["grasps"][0]["robot"], "left");
  EXPECT_EQ(r["grasps"][1]["robot"], "right");
  EXPECT_TRUE(r["grasp_success"].get<bool>());
  EXPECT_LT(r["grasps"][1]["place_error"].get<double>(), 3e-3);  // measured 6.5e-4
  expect_tracking(r, {"left.a1", "left.a2", "left.a3", "right.a1", "right.a2", "right.a3"}, 0.02);
  // The robots collide with each other (one multibody, a group per robot): the cell is laid out
  // so that they never touch.
  for (const json& mo : r["motions"])
    for (const json& p : mo["contacts"]["pairs"])
      EXPECT_FALSE(p["a"].get<std::string>().rfind("link", 0) == 0 && p["b"].get<std::string>().rfind("link", 0) == 0)
          << mo["label"] << ": " << p;
  // While the right arm moves, the left arm's plan holds still, and the other way round.
  std::ifstream csv(dir / "trajectory.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> head;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) head.push_back(line);
  const auto col = [&](const std::string& name) { return std::find(head.begin(), head.end(), name) - head.begin(); };
  // Each arm's joints under its own name in the scene (the assembly renamed the right one's).
  const long left = col("q_plan:left.a2"), right = col("q_plan:right.a2");
  ASSERT_LT(left, static_cast<long>(head.size()));
  ASSERT_LT(right, static_cast<long>(head.size()));
  std::vector<std::vector<double>> rows;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) v.push_back(std::stod(line));
    rows.push_back(v);
  }
  int checked = 0, together = 0;
  double previous_start = -1;
  for (const json& mo : r["motions"]) {
    if (mo["kind"] == "attach" || mo["kind"] == "detach" || !mo.contains("robot")) continue;
    // A parallel block's motions start together, and both robots move.
    if (mo["label"].get<std::string>().find("(parallel)") != std::string::npos) {
      if (mo["label"].get<std::string>().find("entry 11") != std::string::npos ||
          mo["label"].get<std::string>().find("entry 16") != std::string::npos) {
        EXPECT_NEAR(mo["start"].get<double>(), previous_start, 1e-12) << mo["label"];
        ++together;
      }
      previous_start = mo["start"].get<double>();
      continue;
    }
    const long other = mo["robot"] == "left" ? right : left;
    const double t0 = mo["start"].get<double>(), t1 = t0 + mo["duration"].get<double>();
    double lo = 1e9, hi = -1e9;
    for (const auto& v : rows)
      if (v[0] >= t0 && v[0] <= t1) lo = std::min(lo, v[other]), hi = std::max(hi, v[other]);
    if (hi < lo) continue;
    EXPECT_LT(hi - lo, 1e-9) << mo["label"];
    ++checked;
  }
  EXPECT_GE(checked, 8);
  EXPECT_EQ(together, 2);
}

// A legged robot on a floating base (issue 11): klimt's own quadruped (scenes/dog.yaml) dropped
// from 1.5 cm stands at its standing height (0.405 m less the knees' sag under kp 300, about
// 1 mm), crouches and stands up again where it landed; trajectory.csv carries its base and
// momentum.
TEST(Run, DogStandsCrouchesAndStandsUp) {
  fs::path dir;
  const json r = run_scene("scenes/dog.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  std::ifstream csv(dir / "trajectory.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> head;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) head.push_back(line);
  const auto col = [&](const std::string& name) {
    const long c = std::find(head.begin(), head.end(), name) - head.begin();
    EXPECT_LT(c, static_cast<long>(head.size())) << name;
    return c;
  };
  const long x = col("base.x"), y = col("base.y"), z = col("base.z");
  EXPECT_EQ(std::find(head.begin(), head.end(), "q:dog"), head.end());
  double z_stand = 0, z_low = 1e9, z_end = 0, drift = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) v.push_back(std::stod(line));
    if (std::abs(v[0] - 0.9) < 1e-9) z_stand = v[z];
    z_low = std::min(z_low, v[z]);
    z_end = v[z];
    drift = std::max(drift, std::hypot(v[x], v[y]));
  }
  EXPECT_NEAR(z_stand, 0.405, 0.01);  // measured 0.4039
  EXPECT_NEAR(z_end, 0.405, 0.01);
  EXPECT_LT(z_low, 0.34);  // crouched: measured 0.321
  EXPECT_LT(drift, 0.03);  // measured 0.019
  expect_tracking(r, {"fl_hip", "fl_knee", "hr_hip", "hr_knee"}, 0.05);
}

// A scene's trajectory.csv as its header and rows.
struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<double>> rows;
  long col(const std::string& name) const {
    const long c = std::find(head.begin(), head.end(), name) - head.begin();
    EXPECT_LT(c, static_cast<long>(head.size())) << name;
    return c < static_cast<long>(head.size()) ? c : 0;
  }
  bool has(const std::string& name) const { return std::find(head.begin(), head.end(), name) != head.end(); }
};
Table read_table(const fs::path& path) {
  Table t;
  std::ifstream csv(path);
  std::string line;
  std::getline(csv, line);
  for (std::stringstream ss(line); std::getline(ss, line, ',');) t.head.push_back(line);
  while (std::getline(csv, line)) {
    std::vector<double> v;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) v.push_back(std::stod(line));
    t.rows.push_back(v);
  }
  return t;
}

// A work cell of free robots beside a fixed one (issue 11): two quadrupeds 1.5 m apart stand
// under PD while an industrial arm beside them runs a ptp. Each dog's base has its own columns
// (dog1.base.x ..., dog2.base.x ...) and stands at the height the same dog alone stands at (the
// same scene without the other robots, run here too); the arm tracks its ptp.
TEST(Run, TwoFreeQuadrupedsStandBesideAnArmRunningAPtp) {
  const std::string dog = klimt::test::source_path("assets/robots/quadruped.yaml"),
                    arm = klimt::test::source_path("assets/robots/industrial6.yaml");
  const auto gains = [](const std::string& robot) {
    std::string g;
    for (const char* j : {"fl_hip", "fr_hip", "hl_hip", "hr_hip", "fl_knee", "fr_knee", "hl_knee", "hr_knee"})
      g += "    - {robot: " + robot + ", joint: " + j + ", kp: 300, kd: 6}\n";
    return g;
  };
  const std::string tail = "simulation:\n  dt: 0.001\n  controller: pd\n  settle: 0.5\n  gains:\n";
  const fs::path cell = scratch() / "free_cell.yaml", alone = scratch() / "free_alone.yaml";
  std::ofstream(cell) << "name: free_cell\nrobots:\n"
                      << "  - {name: dog1, model: " << dog << ", base: {xyz: [0, 0, 0.42]}, floating: true}\n"
                      << "  - {name: dog2, model: " << dog << ", base: {xyz: [1.5, 0, 0.42]}, floating: true}\n"
                      << "  - {name: arm, model: " << arm << ", base: {xyz: [0.75, 1.5, 0], rpy: [0, 0, 1.5707963]}}\n"
                      << "program:\n  - wait: 0.8\n  - ptp: {robot: arm, to: {a1: 1.0, a2: 0.4, a3: -0.3}, speed: 0.5}\n"
                      << "  - wait: 0.3\n"
                      << tail << gains("dog1") << gains("dog2");
  fs::path dir;
  const json r = run_scene(cell.string(), "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  const Table t = read_table(dir / "trajectory.csv");
  ASSERT_FALSE(t.rows.empty());
  // The same dog alone, standing for as long (one robot: the plain base.x columns).
  std::ofstream(alone) << "name: free_alone\nrobots:\n"
                       << "  - {name: dog1, model: " << dog << ", base: {xyz: [0, 0, 0.42]}, floating: true}\n"
                       << "program:\n  - wait: " << r["program_duration"].get<double>() << "\n"
                       << tail << gains("dog1");
  fs::path dir_alone;
  const json ra = run_scene(alone.string(), "--no-video --no-plots", dir_alone);
  ASSERT_FALSE(ra.empty());
  const Table ta = read_table(dir_alone / "trajectory.csv");
  ASSERT_EQ(ta.rows.size(), t.rows.size());
  EXPECT_FALSE(ta.has("dog1.base.z"));
  const double z_alone = ta.rows.back()[ta.col("base.z")];
  EXPECT_NEAR(z_alone, 0.405, 0.01);  // measured 0.403964
  EXPECT_FALSE(t.has("base.z"));
  // Both dogs: their sixteen columns, standing level where they were dropped at the lone dog's height.
  const double x0[] = {0, 1.5};
  for (int i = 0; i < 2; ++i) {
    const std::string d = i == 0 ? "dog1." : "dog2.";
    for (const char* c : {"base.x", "base.y", "base.z", "base.qw", "base.qx", "base.qy", "base.qz", "com.x", "com.y",
                          "com.z", "p.x", "p.y", "p.z", "L.x", "L.y", "L.z"})
      EXPECT_TRUE(t.has(d + c)) << d + c;
    const std::vector<double>& end = t.rows.back();
    EXPECT_NEAR(end[t.col(d + "base.z")], z_alone, 1e-3) << d;  // measured 0.403964 both, alone too
    EXPECT_LT(std::hypot(end[t.col(d + "base.x")] - x0[i], end[t.col(d + "base.y")]), 0.03) << d;
    EXPECT_GT(end[t.col(d + "base.qw")], std::cos(0.05 / 2)) << d;  // level to 0.05 rad
    EXPECT_LT(std::abs(end[t.col(d + "p.z")]), 0.05) << d;         // at rest
    EXPECT_NEAR(end[t.col(d + "com.x")], x0[i], 0.03) << d;        // each dog's own centre of mass
    const json& fb = r["robots"][i]["free_base"];
    ASSERT_TRUE(fb.is_object()) << d;
    EXPECT_NEAR(fb["end"][2].get<double>(), end[t.col(d + "base.z")], 1e-9) << d;
    EXPECT_GT(fb["lowest_z"].get<double>(), 0.39) << d;  // never fell: measured 0.40315
  }
  EXPECT_TRUE(r["robots"][2]["free_base"].is_null());
  // The dogs' joints under their robots' names; the arm reached its target and tracked on the way.
  EXPECT_TRUE(t.has("q:dog2.fl_knee"));
  EXPECT_NEAR(t.rows.back()[t.col("q:arm.a1")], 1.0, 0.01);
  // Measured: arm.a1..a3 5.5, 4.2, 7.6 mrad (PD's default gains under gravity), the knees 21 and 16 mrad.
  expect_tracking(r, {"arm.a1", "arm.a2", "arm.a3", "dog1.fl_knee", "dog2.hr_knee"}, 0.05);
}

// Minitaur's pose from a trajectory.csv row: the base columns and every joint by name (one robot:
// its own names) into independent coordinates.
Eigen::VectorXd minitaur_q(const klimt::Model& m, const std::vector<std::string>& head, const std::vector<double>& row) {
  Eigen::VectorXd q = m.q_initial;
  auto at = [&](const std::string& name) {
    const long c = std::find(head.begin(), head.end(), name) - head.begin();
    EXPECT_LT(c, static_cast<long>(head.size())) << name;
    return c < static_cast<long>(head.size()) ? row[c] : std::nan("");
  };
  for (const klimt::JointInfo& j : m.joints) {
    if (j.iq < 0) continue;
    if (j.type == klimt::JointType::Floating) {
      int k = 0;
      for (const char* c : {"base.x", "base.y", "base.z", "base.qw", "base.qx", "base.qy", "base.qz"}) q[j.iq + k++] = at(c);
      q.segment<4>(j.iq + 3).normalize();
    } else {
      q[j.iq] = at("q:" + j.name);
    }
  }
  return q;
}

// The lowest point of a body's collision shapes (boxes' corners, cylinders' rims) at data.X_WB.
double lowest_point(const klimt::Model& m, const klimt::Data& d, int body) {
  double low = 1e9;
  for (const klimt::Geometry& g : m.collision[body]) {
    const Eigen::Isometry3d X = d.X_WB[body] * g.origin.transform();
    if (g.kind == klimt::Geometry::Kind::Box) {
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? 0.5 : -0.5);
        low = std::min(low, (X * corner.cwiseProduct(g.size)).z());
      }
    } else if (g.kind == klimt::Geometry::Kind::Cylinder) {
      for (int k = 0; k < 360; ++k)
        for (double h : {-0.5, 0.5})
          low = std::min(low, (X * Eigen::Vector3d(g.radius * std::cos(k * M_PI / 180), g.radius * std::sin(k * M_PI / 180),
                                                   h * g.length)).z());
    }
  }
  return low;
}

// Minitaur (scenes/quadruped.yaml, issue 11): a real legged robot whose legs are five-bar loops
// the URDF cannot express, closed by the scene's `closures:`. Dropped from 0.1 m, it stands on
// its eight PD motors (knees passive) within 1 cm of its standing height 2 s later, upright, its
// loops closed and its four toes on the ground; then it crouches and stands up again.
//
// The standing height comes from the geometry, not from a run: the scene starts the robot upright
// in the pose at which its loops close, its lowest point (the toes' collision boxes) `drop` above
// the ground; standing upright in that same pose puts the base `drop` lower. What the motors'
// PD gives way under the weight and the contacts' penetration come on top.
TEST(Run, MinitaurDroppedFromATenthOfAMetreStandsOnItsClosedLegs) {
  // The scene names the shared robots by ${KLIMT_SHARED_ROBOTS}, as run_scene's command line sets
  // it: a checkout without shared/robots beside it (a clean clone elsewhere) has no other way.
  ::setenv("KLIMT_SHARED_ROBOTS", KLIMT_SHARED_ROBOTS, 1);
  klimt::set_warning_handler([](const std::string&) {});  // the URDF's knee limits lack lower/upper
  const klimt::Scene scene = klimt::read_scene(klimt::test::source_path("scenes/quadruped.yaml"));
  const klimt::Assembly a = klimt::assemble(scene);
  klimt::set_warning_handler({});
  const klimt::Model& m = a.model;
  ASSERT_EQ(a.closures.size(), 4u);
  klimt::Data d(m);
  const auto toes = [&](const Eigen::VectorXd& q) {  // the lowest point of each leg's two lower legs
    klimt::fk(m, d, q);
    std::vector<double> low;
    for (const klimt::AssembledClosure& c : a.closures)
      low.push_back(std::min(lowest_point(m, d, c.body_a), lowest_point(m, d, c.body_b)));
    return low;
  };
  const auto lowest_of_all = [&](const Eigen::VectorXd& q) {
    klimt::fk(m, d, q);
    double low = 1e9;
    for (size_t b = 0; b < m.bodies.size(); ++b) low = std::min(low, lowest_point(m, d, static_cast<int>(b)));
    return low;
  };
  const auto gap = [&](const Eigen::VectorXd& q) {  // the loops' largest opening, by klimt's fk
    klimt::fk(m, d, q);
    double worst = 0;
    for (const klimt::AssembledClosure& c : a.closures)
      worst = std::max(worst, (d.X_WB[c.body_a] * c.p_A - d.X_WB[c.body_b] * c.p_B).norm());
    return worst;
  };
  const double z_start = a.q_start[m.joints[0].iq + 2];
  const double drop = lowest_of_all(a.q_start), z_standing = z_start - drop;
  EXPECT_NEAR(drop, 0.1, 1e-3);     // measured 0.10008: standing height 0.16892 m, the scene's base 0.269
  EXPECT_LT(gap(a.q_start), 1e-4);  // measured 9.8e-6: loops.json's pose is given to 4 digits

  fs::path dir;
  const json r = run_scene("scenes/quadruped.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  EXPECT_LT(r["residuals"]["closure"].get<double>(), 1e-4);  // Bullet's, every step: measured 8.6e-6
  std::ifstream csv(dir / "trajectory.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> head;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) head.push_back(line);
  double z_low = 1e9, drift = 0, worst_gap = 0;
  std::vector<double> at2, last;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) v.push_back(std::stod(line));
    const Eigen::VectorXd q = minitaur_q(m, head, v);
    if (std::abs(v[0] - 2.0) < 1e-9) at2 = v;
    if (v[0] > 2.0) z_low = std::min(z_low, q[2]);
    if (v[0] > 0.5) drift = std::max(drift, std::hypot(q[0], q[1]));
    worst_gap = std::max(worst_gap, gap(q));
    last = v;
  }
  ASSERT_FALSE(at2.empty());
  for (const auto& [row, what] : {std::pair<const std::vector<double>*, const char*>{&at2, "2 s after the drop"}, {&last, "at the end"}}) {
    SCOPED_TRACE(what);
    const Eigen::VectorXd q = minitaur_q(m, head, *row);
    // Measured 0.16690 m at 2 s and 0.16701 at the end: 2 mm below the geometry's, the motors'
    // PD (kp 100) giving way by 0.0064 rad under the weight.
    EXPECT_NEAR(q[2], z_standing, 0.01);
    const Eigen::Quaterniond R(q[3], q[4], q[5], q[6]);
    EXPECT_LT(std::acos(std::min(1.0, R.toRotationMatrix()(2, 2))), 0.02);  // upright: measured 0.0058 rad
    EXPECT_LT(gap(q), 1e-4);  // measured 9.4e-6
    for (double toe : toes(q)) {  // each toe on the ground: measured within 5e-6 m of it
      EXPECT_GT(toe, -2e-3);
      EXPECT_LT(toe, 2e-3);
    }
  }
  EXPECT_LT(worst_gap, 1e-4);               // klimt's fk on the recorded states: measured 1.0e-5
  EXPECT_LT(z_low, z_standing - 0.03);      // crouched: measured 0.1267 m, 4.2 cm below
  EXPECT_LT(drift, 0.01);                   // measured 1.3 mm
  // The knees are passive (kp 0, kd 0): the report says so and leaves their motion against the
  // plan (which holds them where they started) out of the worst tracking error; the motors track.
  for (const json& j : r["overall"]["joints"]) {
    const std::string name = j["name"];
    EXPECT_EQ(j.value("passive", false), name.rfind("knee_", 0) == 0) << name;
  }
  expect_tracking(r, {"motor_front_leftL_joint", "motor_front_rightR_joint", "motor_back_leftR_joint", "motor_back_rightL_joint"},
                  0.05);                                             // measured 0.036 rad at most
  EXPECT_LT(r["overall"]["max_tracking_error"].get<double>(), 0.05);  // the knees' 0.37 left out
}

// 10-90 % rise time of the unit step of omega^2 / (s^2 + 2 zeta omega s + omega^2), by bisection
// on its closed form over the first rise.
double second_order_rise_time(double omega, double zeta) {
  const double wd = omega * std::sqrt(1 - zeta * zeta);
  auto y = [&](double t) {
    return 1 - std::exp(-zeta * omega * t) * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t));
  };
  auto crossing = [&](double level) {
    double lo = 0, hi = M_PI / wd;  // y rises monotonically up to its first peak
    for (int i = 0; i < 100; ++i) (y(0.5 * (lo + hi)) < level ? lo : hi) = 0.5 * (lo + hi);
    return lo;
  };
  return crossing(0.9) - crossing(0.1);
}

TEST(Run, StepResponseReportsRiseOvershootSettling) {
  fs::path dir;
  const json r = run_scene("scenes/step_response.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  ASSERT_EQ(r["step_response"].size(), 2u);
  // Computed torque with omega 20 rad/s, zeta 0.6: error dynamics e'' + 2 zeta omega e' +
  // omega^2 e = 0 for a controller that knows the robot, overshoot exp(-pi zeta / sqrt(1 -
  // zeta^2)) = 9.48 %, rise time 0.0927 s.
  const double omega = 20, zeta = 0.6;
  const double overshoot = 100 * std::exp(-M_PI * zeta / std::sqrt(1 - zeta * zeta));
  const double rise = second_order_rise_time(omega, zeta);
  // The step itself is taken holding 5 kg the controller does not know, so it is not that
  // system; what can be asserted in closed form is where it comes to rest: M^ Kp e = delta tau,
  // the payload's gravity torque, so omega^2 M^(q) e = delta tau(q) at q = q_ref - e. The
  // payload: a 0.12 m cube of 5 kg, its centre 0.061 m out along the flange's z (the scene's
  // pose). The scene's 1.5 s hold is too short for that: the wrist, whose controller stiffness
  // the payload's gravity nearly cancels, still swings by 0.1 rad at 0.7 Hz when it ends (a2
  // then reads 5% and a3 3% off the rest). The same scene held for 8 s settles.
  EXPECT_EQ(r["step_response"][0]["kind"], "step");
  std::string text = slurp(klimt::test::source_path("scenes/step_response.yaml"));
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"hold: 1.5", "hold: 8.0"},
                                 {"../assets/", klimt::test::source_path("assets/")}}) {
    ASSERT_NE(text.find(from), std::string::npos) << from;
    text.replace(text.find(from), from.size(), to);
  }
  const fs::path long_hold = scratch() / "step_response_long_hold.yaml";
  std::ofstream(long_hold) << text;
  const json held = run_scene(long_hold.string(), "--no-video --no-plots", dir);
  ASSERT_FALSE(held.empty());
  const json& step = held["step_response"][0];
  ASSERT_EQ(step["joints"].size(), 2u);
  // The payload drop is that system: once the payload is gone the controller's model is the
  // robot, and each joint's error returns from where the payload held it to zero (taken from the
  // long hold: after 1.5 s the wrist still swings, and a step from a moving start is not a
  // step response). Measured on all three joints (a2, a3, a5): overshoot 9.268 % (the
  // semi-implicit Euler step at omega dt = 0.02 takes 0.21 points off), rise 0.09258 s.
  const json& drop = held["step_response"][1];
  EXPECT_EQ(drop["kind"], "payload_drop");
  ASSERT_EQ(drop["joints"].size(), 3u);
  for (const json& j : drop["joints"]) {
    SCOPED_TRACE(j["joint"].get<std::string>());
    EXPECT_NEAR(j["overshoot"].get<double>(), overshoot, 0.3);
    EXPECT_NEAR(j["rise_time"].get<double>(), rise, 1e-3);
    EXPECT_LT(std::abs(j["steady_state_error"].get<double>()), 1e-7);  // measured 1.1e-9 at most
  }
  const klimt::Model robot = klimt::compile(klimt::load_robot(klimt::test::source_path("assets/robots/industrial6.yaml")));
  klimt::Model loaded = robot;
  klimt::Payload payload;
  payload.mass = 5;
  payload.com = Eigen::Vector3d(0, 0, 0.061);
  payload.inertia = Eigen::Matrix3d::Identity() * 5 * 0.12 * 0.12 / 6;
  klimt::add_payload(loaded, "flange", payload);
  Eigen::VectorXd q_ref(6), zero = Eigen::VectorXd::Zero(6), g(6), g_loaded(6), e = Eigen::VectorXd::Zero(6);
  q_ref << 0, 0.4, 0.3, 0, 0.9, 0;
  klimt::Data d(robot), d_loaded(loaded);
  Eigen::MatrixXd M(6, 6);
  // F(e) = omega^2 M^(q) e - delta tau(q) at q = q_ref - e, solved by Newton's method (a numerical
  // Jacobian: this is the test's own arithmetic, not the code under test). A plain fixed-point
  // iteration diverges: at the wrist the payload's gravity stiffness (m g r, about 3 N m/rad) is
  // close to the controller's (M^55 omega^2).
  auto residual = [&](const Eigen::VectorXd& err) {
    const Eigen::VectorXd q = q_ref - err;
    klimt::rnea(robot, d, q, zero, zero, g);
    klimt::rnea(loaded, d_loaded, q, zero, zero, g_loaded);
    klimt::crba(robot, d, q, M);
    return Eigen::VectorXd(omega * omega * M * err - (g_loaded - g));
  };
  for (int it = 0; it < 20; ++it) {
    const Eigen::VectorXd f = residual(e);
    Eigen::MatrixXd J(6, 6);
    for (int c = 0; c < 6; ++c) {
      Eigen::VectorXd h = e;
      h[c] += 1e-7;
      J.col(c) = (residual(h) - f) / 1e-7;
    }
    e -= J.partialPivLu().solve(f);
  }
  ASSERT_LT(residual(e).norm(), 1e-9);
  // Measured: a2 -2.05005e-3 against -2.05046e-3 (2e-4 relative), a3 -2.07882e-2 against
  // -2.07868e-2 (7e-5).
  for (const json& j : step["joints"]) {
    const int k = j["joint"] == "a2" ? 1 : 2;
    SCOPED_TRACE(j["joint"].get<std::string>());
    EXPECT_NEAR(j["steady_state_error"].get<double>(), e[k], 2e-3 * std::abs(e[k]));
  }
}

// The largest normal force between `link` and the cube in program entry `entry` (1-based).
double pad_force(const json& report, int entry, const std::string& link) {
  double f = 0;
  for (const json& p : report["motions"][entry - 1]["contacts"]["pairs"])
    if ((p["a"] == "link '" + link + "'" && p["b"] == "object 'cube'") || (p["b"] == "link '" + link + "'" && p["a"] == "object 'cube'"))
      f = std::max(f, p["max_normal_force"].get<double>());
  return f;
}

// The Robotiq's pick and place through contact: both pads squeeze the cube before it leaves the
// table and while it is carried, it goes up with the gripper and ends on the table at its place.
// Before the grip drive and the fingers' inertia from their geometry
// (measured on these two scenes without `effort:`): in both, one pad pushed the off-centre cube
// at 0.8-0.9 N and stalled against the table's friction, the other touching it only once it was
// lifted; the mimic rows drifted by 2.1e-2 and 2.6e-2 rad; the lower pick ended 4.3 cm off its
// place, the cube turned in the grip onto the inner knuckles.
void expect_robotiq_pick(const json& r, double cube_z) {
  ASSERT_EQ(r["grasps"].size(), 1u);
  const json& g = r["grasps"][0];
  EXPECT_EQ(g["mechanism"], "fingers");
  EXPECT_TRUE(g["held"].get<bool>());
  EXPECT_TRUE(g["success"].get<bool>());
  EXPECT_LT(g["place_error"].get<double>(), 4e-3);  // measured 1.9e-3 and 6.7e-4 (the lower pick)
  EXPECT_NEAR(g["final_xyz"][2].get<double>(), cube_z, 1e-3) << "not standing on the table";
  // Planned 0.125 m up; the cube sits up to 4 mm lower in the grip (measured 0.1234 and 0.1278).
  EXPECT_GT(g["max_lift"].get<double>(), 0.11);
  EXPECT_EQ(g["gripped_by"], json({"link 'left_inner_finger_pad'", "link 'right_inner_finger_pad'"}));
  // Entry 4 waits with the gripper closed on the cube, still on the table; entry 6 carries it.
  // Measured 7.8-15 N (6.7-14 N on the smaller cube) and 17-19 N a pad (2 N m on finger_joint).
  for (const std::string pad : {"left_inner_finger_pad", "right_inner_finger_pad"}) {
    EXPECT_GT(pad_force(r, 4, pad), 3) << pad << " does not squeeze before the lift";
    EXPECT_GT(pad_force(r, 6, pad), 12) << pad << " does not squeeze during the carry";
  }
  // Not asserted: under the 19 N squeeze Bullet's solver leaves the mimic rows 2.1e-2 rad (2.5e-2
  // on the lower pick) short; the pads still hold the cube.
}

TEST(Run, SharedRealRobotUr5WithRobotiq) {
  ASSERT_TRUE(fs::exists(klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf"))) << "shared robots missing";
  fs::path dir;
  const json r = run_scene("scenes/ur5_robotiq.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  // finger_joint stops at the cube, short of its target: it is squeezing, not tracking. The pads
  // close on an arc and press the cube into the table, whose 18 N push the wrist back (measured
  // 0.022 rad on wrist_1_joint; in the air the arm tracked within 0.005).
  expect_tracking(r, {"ur5.shoulder_pan_joint", "ur5.shoulder_lift_joint", "ur5.elbow_joint", "ur5.wrist_1_joint"}, 0.04);
  EXPECT_EQ(r["robots"][1]["mounted_on"], "ur5");
  EXPECT_EQ(r["robots"][0]["tcp"], "grasp");
  {
    SCOPED_TRACE("scenes/ur5_robotiq.yaml");
    expect_robotiq_pick(r, 0.125);
  }
  // The same pick from a table 5 cm lower, of a 4.5 cm cube 8 mm off the TCP on the other side.
  std::string text = slurp(klimt::test::source_path("scenes/ur5_robotiq.yaml"));
  const std::vector<std::pair<std::string, std::string>> changes = {
      {"${KLIMT_SHARED_ROBOTS}", klimt::test::robot_path("").substr(0, klimt::test::robot_path("").size() - 1)},
      {"box: [0.4, 0.6, 0.1], mass: 0, pose: {xyz: [0.45, 0, 0.05]}", "box: [0.4, 0.6, 0.05], mass: 0, pose: {xyz: [0.45, 0, 0.025]}"},
      {"box: [0.05, 0.05, 0.05]", "box: [0.045, 0.045, 0.045]"},
      {"[0.455, 0.11, 0.125]", "[0.442, 0.11, 0.0725]"},
      {"0.125]", "0.0725]"},
      {"0.126]", "0.0735]"},
      {"0.25]", "0.2]"}};
  for (const auto& [from, to] : changes) {
    ASSERT_NE(text.find(from), std::string::npos) << from;
    for (size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size())) text.replace(at, from.size(), to);
  }
  const fs::path lower = scratch() / "ur5_robotiq_lower_table.yaml";
  std::ofstream(lower) << text;
  const json v = run_scene(lower.string(), "--no-video --no-plots --no-keyframes --no-replay", dir);
  ASSERT_FALSE(v.empty());
  SCOPED_TRACE("lower table, smaller cube");
  expect_robotiq_pick(v, 0.0725);
}

TEST(Run, JsonAndQuietAndCheck) {
  const fs::path dir = scratch() / "json";
  fs::remove_all(dir);
  const CliRun r = klimt_cli("run scenes/paper_m1_on_m2.yaml --no-video --no-plots --json -o " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const json report = json::parse(r.out);
  EXPECT_EQ(report["scene"], "paper_m1_on_m2");
  EXPECT_EQ(report, json::parse(slurp(dir / "report.json")));
  // No argument: the demo scene (checked only: read, assembled, planned).
  const CliRun c = klimt_cli("run --check");
  EXPECT_EQ(c.code, 0) << c.err;
  EXPECT_NE(c.out.find("demo:"), std::string::npos) << c.out;
}

// A scene that must fail: exit 1, one message naming the scene file, the entry and the reason,
// and no output folder.
void expect_refused(const std::string& name, const std::string& text, const std::vector<std::string>& parts) {
  SCOPED_TRACE(name);
  // In a folder of its own laid out as the source tree (scenes/ beside a link to assets/), so
  // that relative model paths resolve as the shipped scenes' do without writing into the source.
  const klimt::test::TempDir tmp("klimt_refused_" + name);
  fs::create_directories(tmp / "scenes");
  fs::create_directory_symlink(klimt::test::source_path("assets"), tmp / "assets");
  const fs::path scene = tmp / "scenes" / (".test_" + name + ".yaml");
  std::ofstream(scene) << text;
  const fs::path out = scratch() / ("refused_" + name);
  fs::remove_all(out);
  const CliRun r = klimt_cli("run " + scene.string() + " --size 160x120 -o " + out.string());
  fs::remove(scene);
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(scene.filename().string()), std::string::npos) << r.err;
  for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << "'" << p << "' not in: " << r.err;
  EXPECT_FALSE(fs::exists(out)) << "output written for a refused scene";
  for (const auto& e : fs::directory_iterator(scratch()))
    EXPECT_EQ(e.path().filename().string().find(".refused_" + name), std::string::npos) << e.path();
}

const char* kArm = "robots:\n  - {name: arm, model: ../assets/robots/industrial6.yaml}\n";

TEST(Run, RefusesBadScenesBeforeWritingAnything) {
  expect_refused("missing_model", "robots:\n  - {name: arm, model: ../assets/robots/no_such_robot.yaml}\n",
                 {":2:", "robot 'arm'", "no_such_robot.yaml"});
  expect_refused("mount_on_vtcp",
                 std::string(kArm) +
                     "  - {name: hand, model: ../assets/grippers/four_finger.yaml, mount: {on: arm}}\n"
                     "  - {name: tool, model: ../assets/paper/m1.yaml, mount: {on: hand, at: grasp_center}}\n",
                 {":4:", "robot 'tool'", "VTCP"});
  expect_refused("unreachable", std::string(kArm) + "program:\n  - ptp: {robot: arm, to: {xyz: [4, 0, 1]}}\n",
                 {":4:", "program entry 1 (ptp)", "out of reach"});
  expect_refused("colliding",
                 std::string(kArm) +
                     "objects:\n  - {name: wall, box: [0.1, 2, 2], mass: 0, pose: {xyz: [0.6, 0, 1]}}\n"
                     "program:\n  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0]}\n",
                 {":6:", "program entry 1 (ptp)", "the plan collides", "object 'wall'"});
  // Two robots on the ground whose stretched arms overlap at the start: both named, and the links.
  expect_refused("overlapping",
                 std::string(kArm) +
                     "  - {name: twin, model: ../assets/robots/industrial6.yaml, base: {xyz: [1.6, 0, 0], rpy: [0, 0, 3.14159265]}}\n",
                 {"robots 'arm' and 'twin' overlap at the start", "link 'twin/"});
  // Loop closures: a link the robot does not have, a pivot that is no number, pivots that miss.
  expect_refused("closure_link",
                 "robots:\n  - {name: arm, model: ../assets/robots/industrial6.yaml,\n"
                 "     closures: [{a: link1, a_pivot: [0, 0, 0], b: lnk2, b_pivot: [0, 0, 0]}]}\n",
                 {":3:", "robot 'arm': closure 1: b: the robot has no link named 'lnk2'", "nearest: link2"});
  expect_refused("closure_nan",
                 "robots:\n  - {name: arm, model: ../assets/robots/industrial6.yaml,\n"
                 "     closures: [{a: link1, a_pivot: [0, .nan, 0], b: link2, b_pivot: [0, 0, 0]}]}\n",
                 {":3:", "robot 'arm': closure 1: a_pivot is '.nan' (expected a finite number)"});
  expect_refused("closure_open",
                 "robots:\n  - {name: arm, model: ../assets/robots/industrial6.yaml,\n"
                 "     closures: [{a: link1, a_pivot: [0, 0, 0], b: link2, b_pivot: [0, 0, 0]}]}\n",
                 {":3:", "robot 'arm': closure 1: the pivots on 'link1' and 'link2' lie", "mm apart in the start configuration"});
  // A run that diverges stops and says where (a divergence speed no motion stays under).
  expect_refused("diverges",
                 std::string(kArm) + "program:\n  - ptp: {robot: arm, to: [0.5, 0, 0, 0, 0, 0]}\n"
                                     "simulation: {divergence_speed: 0.05}\n",
                 {":4:", "program entry 1 (ptp)", "diverged", "step"});
}

}  // namespace
