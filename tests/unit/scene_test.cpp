// Scene files: reading and checking, assembly (mounting, joints, TCPs), planning per robot,
// grasps the program makes, and the plan's collision check.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "klimt/scene.hpp"
#include "run/internal.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;

// Scenes written inline live in the source tree's scenes/ folder (by name only), so that their
// relative model paths resolve as the shipped scenes' do.
std::string scene_source() { return test::source_path("scenes/inline_test.yaml"); }
Scene scene(const std::string& text) { return read_scene_text(text, scene_source()); }

const char* kArmAndHand = R"(
name: t
robots:
  - {name: arm, model: ../assets/robots/industrial6.yaml}
  - {name: hand, model: ../assets/grippers/four_finger.yaml, mount: {on: arm, at: RTCP}}
)";

class SceneTest : public test::Fixture {};

TEST_F(SceneTest, ReadsEverySection) {
  const Scene s = scene(std::string(kArmAndHand) + R"(
objects:
  - {name: table, box: [0.5, 1.2, 0.4], mass: 0, pose: {xyz: [0.75, 0, 0.2]}}
  - {name: can, cylinder: {radius: 0.03, length: 0.1}, mass: 0.3, friction: 0.5, pose: {xyz: [1, 0, 0.45], rpy: [0, 0, 1]},
     place: {xyz: [1, 0.4, 0.45], tolerance: 0.02}, color: [0.1, 0.2, 0.3]}
program:
  - ptp: {robot: arm, to: [0, 0.1, 0.2, 0, 0.5, 0], speed: 0.5}
  - lin: {robot: arm, to: {xyz: [0.7, 0, 0.6], rpy: [3.14159, 0, 0]}, speed: 0.2}
  - grip: {robot: hand, close: 0.3}
  - wait: 0.5
  - attach: {object: can, to: hand}
  - detach: can
simulation: {dt: 0.002, controller: pd, omega: 30, zeta: 0.8, settle: 1, record_rate: 50,
             gains: [{robot: hand, joint: f1_proximal, kp: 1000}]}
camera: {position: [2, 1, 1], target: [0, 0, 0.5], fov: 50}
output: {video: false, fps: 25, size: [320, 240], plots: false, gif: true, antialias: none, shadows: false}
)");
  EXPECT_EQ(s.name, "t");
  ASSERT_EQ(s.robots.size(), 2u);
  EXPECT_EQ(s.robots[1].mount_on, "arm");
  EXPECT_EQ(s.robots[1].mount_at, "RTCP");
  EXPECT_TRUE(fs::exists(s.robots[0].path)) << s.robots[0].path;
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[0].spec.mass, 0);
  EXPECT_EQ(s.objects[1].spec.geometry.kind, Geometry::Kind::Cylinder);
  EXPECT_DOUBLE_EQ(s.objects[1].place_tolerance, 0.02);
  EXPECT_NEAR(s.objects[1].spec.pose.translation().x(), 1, 1e-12);
  ASSERT_EQ(s.program.size(), 6u);
  EXPECT_EQ(s.program[0].robot, "arm");
  EXPECT_NE(s.program[1].label.find("inline_test.yaml:13: program entry 2 (lin)"), std::string::npos) << s.program[1].label;
  EXPECT_EQ(s.program[2].spec.grip, MotionSpec::Grip::Close);
  EXPECT_EQ(s.program[4].kind, SceneStep::Kind::Attach);
  EXPECT_EQ(s.program[5].object, "can");
  EXPECT_EQ(s.simulation.controller, sim::ControllerKind::Pd);
  EXPECT_DOUBLE_EQ(s.simulation.world.dt, 0.002);
  ASSERT_EQ(s.simulation.gains.size(), 1u);
  EXPECT_TRUE(s.camera.given);
  EXPECT_FALSE(s.output.video);
  EXPECT_EQ(s.output.width, 320);
  EXPECT_EQ(s.output.antialias, "none");
}

TEST_F(SceneTest, BadInputNamesFileLineAndEntry) {
  const std::string src = "inline_test.yaml";
  test::expect_error([&] { scene("robots:\n  - {name: arm, modle: x.yaml}\n"); }, {src + ":2", "unknown key 'modle'"});
  test::expect_error([&] { scene("robots:\n  - {name: arm}\n"); }, {src + ":2", "robot 'arm'", "needs 'model'"});
  test::expect_error([&] { scene("robots: []\n"); }, {src, "needs 'robots'"});
  test::expect_error([&] { scene("robots:\n  - {name: a, model: x.yaml}\n  - {name: b, model: y.yaml, mount: {on: c}}\n"); },
                     {src + ":3", "mounted on 'c'"});
  test::expect_error(
      [&] { scene(std::string(kArmAndHand) + "program:\n  - ptp: {robot: leg, to: [0]}\n"); },
      {src + ":7", "program entry 1 (ptp)", "no robot named 'leg'"});
  test::expect_error([&] { scene(std::string(kArmAndHand) + "program:\n  - ptp: {to: [0]}\n"); },
                     {"program entry 1 (ptp)", "needs 'robot'"});
  test::expect_error([&] { scene(std::string(kArmAndHand) + "program:\n  - lin: {robot: arm, to: {xyz: [1, 0]}}\n"); },
                     {src + ":7", "3 numbers"});
  test::expect_error(
      [&] {
        scene(std::string(kArmAndHand) +
              "objects:\n  - {name: t, box: [1, 1, 1], mass: 0}\nprogram:\n  - attach: {object: t, to: hand}\n");
      },
      {"program entry 1 (attach)", "static"});
  test::expect_error(
      [&] { scene(std::string(kArmAndHand) + "program:\n  - step: {robot: arm, to: {a2: 0.1}}\n  - ptp: {robot: arm, to: [0, 0, 0, 0, 0, 0]}\n"); },
      {"program entry 2 (ptp)", "only step, wait, attach and detach"});
  test::expect_error([&] { scene(std::string(kArmAndHand) + "objects:\n  - {name: b, box: [1, 1, 1], sphere: 1}\n"); },
                     {"object 'b'", "exactly one shape"});
  test::expect_error([&] { scene(std::string(kArmAndHand) + "output: {size: [10, 10]}\n"); }, {"output size"});
  test::expect_error([&] { scene(std::string(kArmAndHand) + "simulation: {controller: magic}\n"); }, {src, "magic"});
  test::expect_error([&] { read_scene("no/such/scene.yaml"); }, {"no/such/scene.yaml", "cannot be read"});
}

TEST_F(SceneTest, ExpandsVariablesInModelPaths) {
  ::setenv("KLIMT_TEST_ASSETS", test::source_path("assets").c_str(), 1);
  const Scene s = scene("robots:\n  - {name: arm, model: \"${KLIMT_TEST_ASSETS}/robots/industrial6.yaml\"}\n");
  EXPECT_EQ(s.robots[0].path, fs::path(test::source_path("assets/robots/industrial6.yaml")).lexically_normal().string());
  ::unsetenv("KLIMT_TEST_ASSETS");
  test::expect_error([&] { scene("robots:\n  - {name: arm, model: \"${KLIMT_TEST_ASSETS}/x.yaml\"}\n"); },
                     {"inline_test.yaml:2", "${KLIMT_TEST_ASSETS} is not set"});
  // The shared robots default to a shared/robots folder above the scene: a layout of the test's
  // own, so that the lookup is checked wherever the checkout lies.
  ::unsetenv("KLIMT_SHARED_ROBOTS");
  const test::TempDir tmp("klimt_shared_lookup");
  fs::create_directories(tmp / "shared/robots");
  std::ofstream(tmp / "shared/robots/README.md") << "robots\n";
  fs::create_directories(tmp / "project/scenes");
  std::string found;
  EXPECT_NO_THROW(found = expand_path_variables("${KLIMT_SHARED_ROBOTS}", (tmp / "project/scenes").string(), "here"));
  EXPECT_TRUE(fs::exists(found + "/README.md")) << found;
  ::setenv("KLIMT_SHARED_ROBOTS", KLIMT_SHARED_ROBOTS, 1);
}

TEST_F(SceneTest, AssemblesMountedRobotsIntoOneModel) {
  const Assembly a = assemble(scene(kArmAndHand));
  EXPECT_EQ(a.model.nv, 7);  // a1..a6 and the one independent finger joint
  const AssembledRobot* arm = a.find("arm");
  const AssembledRobot* hand = a.find("hand");
  ASSERT_TRUE(arm && hand);
  EXPECT_EQ(arm->scope.names, (std::vector<std::string>{"a1", "a2", "a3", "a4", "a5", "a6"}));
  EXPECT_EQ(hand->scope.names, (std::vector<std::string>{"f1_proximal"}));
  EXPECT_EQ(hand->joints.size(), 8u);  // the independent joint and its seven followers
  EXPECT_EQ(hand->host, "arm");
  // A Cartesian target of the arm places the hand's grasp frame.
  EXPECT_EQ(arm->tcp_name, "grasp_center");
  EXPECT_EQ(hand->tcp_name, "grasp_center");
}

TEST_F(SceneTest, NameClashesGetTheRobotsNameAsPrefix) {
  // Two of the same gripper: the second one's names clash and get its scene name as prefix.
  const Assembly a = assemble(scene(R"(
robots:
  - {name: m2, model: ../assets/paper/m2.yaml}
  - {name: g1, model: ../assets/paper/m1.yaml, mount: {on: m2, at: RTCP}}
)"));
  EXPECT_GE(a.model.joint_index("right"), 0);
  const AssembledRobot* g = a.find("g1");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->scope.names, std::vector<std::string>{"right"});
  EXPECT_EQ(g->tcp_name, "VTCP");  // M1's VTCP sits on a base: it moves with the mount
}

TEST_F(SceneTest, AssemblyErrorsNameTheSceneAndTheRobot) {
  test::expect_error([&] { assemble(scene("robots:\n  - {name: arm, model: ../assets/robots/nothing.yaml}\n")); },
                     {"inline_test.yaml:2", "robot 'arm'", "nothing.yaml"});
  // Mounting on a VTCP: the paper mounts only on RTCPs.
  test::expect_error(
      [&] {
        assemble(scene(std::string(kArmAndHand) +
                       "  - {name: tool, model: ../assets/paper/m1.yaml, mount: {on: hand, at: grasp_center}}\n"));
      },
      {"inline_test.yaml:6", "robot 'tool'", "grasp_center", "VTCP"});
  test::expect_error(
      [&] { assemble(scene(std::string(kArmAndHand) + "  - {name: tool, model: ../assets/paper/m1.yaml, mount: {on: hand}}\n")); },
      {"robot 'tool'", "no free RTCP"});
  test::expect_error(
      [&] { assemble(scene("robots:\n  - {name: arm, model: ../assets/robots/industrial6.yaml, initial: {a2: 3}}\n")); },
      {"robot 'arm'", "initial", "'a2'", "outside its limits"});
  test::expect_error(
      [&] { assemble(scene("robots:\n  - {name: arm, model: ../assets/robots/industrial6.yaml, initial: {f1: 3}}\n")); },
      {"robot 'arm'", "no independent joint named 'f1'"});
}

TEST_F(SceneTest, PlansPerRobotAndFindsTheGrasp) {
  const Scene s = read_scene(test::source_path("scenes/demo.yaml"));
  const Assembly a = assemble(s);
  const ScenePlan p = plan_scene(s, a);
  EXPECT_TRUE(p.has_trajectory);
  EXPECT_EQ(p.entries.size(), s.program.size());
  EXPECT_GT(p.duration, 8);
  EXPECT_LT(p.duration, 12);
  ASSERT_EQ(p.grasps.size(), 1u);
  const ScenePlan::Grasp& g = p.grasps[0];
  EXPECT_EQ(s.objects[g.object].spec.name, "box");
  EXPECT_EQ(g.robot, "hand");
  // The program carries the box to where the scene says it goes.
  EXPECT_LT((g.expected - *s.objects[g.object].place).norm(), 0.005);
  // A grip of the hand moves only the finger joint.
  const ScenePlan::Entry& grip = p.entries[2];
  EXPECT_EQ(grip.kind, "grip");
  Eigen::VectorXd q0(a.model.nq), q1(a.model.nq), v(a.model.nq), acc(a.model.nq);
  p.sample(grip.start, q0, v, acc);
  p.sample(grip.start + grip.duration, q1, v, acc);
  const int finger = a.model.joints[a.model.joint_index("f1_proximal")].iq;
  for (int i = 0; i < a.model.nq; ++i) {
    if (i != finger) {
      EXPECT_NEAR(q0[i], q1[i], 1e-12) << i;
    }
  }
  EXPECT_NEAR(q1[finger], 0.3, 1e-9);
}

TEST_F(SceneTest, UnreachableAndCollidingPlansAreErrorsNamingTheEntry) {
  test::expect_error(
      [&] {
        const Scene s = scene(std::string(kArmAndHand) + "program:\n  - ptp: {robot: arm, to: {xyz: [3, 0, 0.5]}}\n");
        plan_scene(s, assemble(s));
      },
      {"inline_test.yaml:7", "program entry 1 (ptp)", "out of reach"});
  test::expect_error(
      [&] {
        const Scene s = scene(std::string(kArmAndHand) +
                              "objects:\n  - {name: table, box: [0.5, 1.2, 0.4], mass: 0, pose: {xyz: [0.75, 0, 0.2]}}\n"
                              "program:\n  - ptp: {robot: arm, to: {xyz: [0.7, 0, 0.6], rpy: [3.14159, 0, 0]}}\n"
                              "  - lin: {robot: arm, to: {xyz: [0.7, 0, 0.3], rpy: [3.14159, 0, 0]}}\n");
        plan_scene(s, assemble(s));
      },
      {"inline_test.yaml:10", "program entry 2 (lin)", "the plan collides", "object 'table'"});
  test::expect_error(
      [&] {
        const Scene s = scene(std::string(kArmAndHand) + "program:\n  - lin: {robot: hand, to: {xyz: [0.7, 0, 0.6]}}\n");
        plan_scene(s, assemble(s));
      },
      {"program entry 1 (lin)", "robot 'hand' is mounted on 'arm'"});
  test::expect_error(
      [&] {
        const Scene s = scene(std::string(kArmAndHand) + "program:\n  - ptp: {robot: arm, to: [0, 0, 0]}\n");
        plan_scene(s, assemble(s));
      },
      {"inline_test.yaml:7", "robot 'arm'", "needs 6 values"});
}

TEST_F(SceneTest, StepsMakeAPiecewiseConstantReference) {
  const Scene s = scene(R"(
robots:
  - {name: arm, model: ../assets/robots/industrial6.yaml, initial: [0, 0.3, 0.4, 0, 0.9, 0]}
program:
  - wait: 1
  - step: {robot: arm, to: {a2: 0.4}, hold: 2}
)");
  const Assembly a = assemble(s);
  const ScenePlan p = plan_scene(s, a);
  EXPECT_FALSE(p.has_trajectory);
  EXPECT_DOUBLE_EQ(p.duration, 3);
  ASSERT_EQ(p.steps.size(), 1u);
  EXPECT_DOUBLE_EQ(p.steps[0].t, 1);
  Eigen::VectorXd q(6), v(6), acc(6);
  p.sample(0.999, q, v, acc);
  EXPECT_DOUBLE_EQ(q[1], 0.3);
  p.sample(1.001, q, v, acc);
  EXPECT_DOUBLE_EQ(q[1], 0.4);
  EXPECT_DOUBLE_EQ(q[2], 0.4);
}

}  // namespace
}  // namespace klimt
