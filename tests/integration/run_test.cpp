// `klimt run` end to end: every shipped scene at low resolution, the facts of its report (the box
// ends at its place, tracking errors and torques within limits, the video's frame count and
// duration read back from the MP4), and the errors that must stop a run before any output.
extern "C" {
#include <libavformat/avformat.h>
}
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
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

fs::path scratch() {
  static const fs::path dir = fs::temp_directory_path() / ("klimt_run_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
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
  EXPECT_GT(g["max_lift"].get<double>(), 0.1);
  EXPECT_LT(g["place_error"].get<double>(), 0.01);
  EXPECT_TRUE(r["grasp_success"].get<bool>());
  // The arm tracks its plan; the fingers stop at the box (their error is the squeeze).
  expect_tracking(r, {"a1", "a2", "a3", "a4", "a5", "a6"}, 0.01);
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
  EXPECT_EQ(csv.rfind("t,q_plan:a1,", 0), 0u);
  EXPECT_NE(csv.find(",tau:f1_proximal"), std::string::npos);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 900);
}

TEST(Run, PaperM1OnM2OpensAndCloses) {
  fs::path dir;
  const json r = run_scene("scenes/paper_m1_on_m2.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  expect_tracking(r, {"bottom", "right", "left"}, 0.005);
  EXPECT_LT(r["residuals"]["coupling"].get<double>(), 1e-3);  // left = -right
  EXPECT_TRUE(r["video"].is_null());
  EXPECT_FALSE(fs::exists(dir / "video.mp4"));
}

TEST(Run, SevenDofFollowsLinesAndArcs) {
  fs::path dir;
  const json r = run_scene("scenes/seven_dof.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  expect_tracking(r, {"lift", "shoulder_yaw", "shoulder_pitch", "elbow_pitch", "wrist_roll", "wrist_pitch", "tool_roll"}, 0.005);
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
  EXPECT_LT(r["grasps"][0]["place_error"].get<double>(), 0.01);
  EXPECT_TRUE(r["grasp_success"].get<bool>());
}

TEST(Run, StepResponseReportsRiseOvershootSettling) {
  fs::path dir;
  const json r = run_scene("scenes/step_response.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  ASSERT_EQ(r["step_response"].size(), 2u);
  const json& step = r["step_response"][0];
  EXPECT_EQ(step["kind"], "step");
  ASSERT_EQ(step["joints"].size(), 2u);
  // Computed torque with omega 20 rad/s, zeta 0.6: a second-order response, 9.5 % overshoot,
  // 10-90 % rise time 1.85 / omega, settling (2 %) about 4 / (zeta omega).
  const double overshoot = 100 * std::exp(-M_PI * 0.6 / std::sqrt(1 - 0.36));
  const json& a2 = step["joints"][0];
  EXPECT_EQ(a2["joint"], "a2");
  EXPECT_NEAR(a2["overshoot"].get<double>(), overshoot, 2.0);
  EXPECT_NEAR(a2["rise_time"].get<double>(), 1.85 / 20, 0.015);
  EXPECT_LT(a2["settling_time"].get<double>(), 0.5);
  // The payload is not in the controller's model: it leaves a steady-state error while held ...
  EXPECT_GT(std::abs(step["joints"][1]["steady_state_error"].get<double>()), 0.005);
  // ... that goes away when it drops, through the same second-order response.
  const json& drop = r["step_response"][1];
  EXPECT_EQ(drop["kind"], "payload_drop");
  ASSERT_FALSE(drop["joints"].empty());
  for (const json& j : drop["joints"]) {
    EXPECT_NEAR(j["overshoot"].get<double>(), overshoot, 2.0) << j["joint"];
    EXPECT_LT(std::abs(j["steady_state_error"].get<double>()), 1e-3) << j["joint"];
  }
}

TEST(Run, SharedRealRobotUr5WithRobotiq) {
  ASSERT_TRUE(fs::exists(klimt::test::robot_path("ur5/ur_description/urdf/ur5.urdf"))) << "shared robots missing";
  fs::path dir;
  const json r = run_scene("scenes/ur5_robotiq.yaml", "--no-video --no-plots", dir);
  ASSERT_FALSE(r.empty());
  expect_tracking(r, {"shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "finger_joint"}, 0.005);
  EXPECT_EQ(r["robots"][1]["mounted_on"], "ur5");
  EXPECT_EQ(r["robots"][0]["tcp"], "grasp");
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
  // A run that diverges stops and says where (a divergence speed no motion stays under).
  expect_refused("diverges",
                 std::string(kArm) + "program:\n  - ptp: {robot: arm, to: [0.5, 0, 0, 0, 0, 0]}\n"
                                     "simulation: {divergence_speed: 0.05}\n",
                 {":4:", "program entry 1 (ptp)", "diverged", "step"});
}

}  // namespace
