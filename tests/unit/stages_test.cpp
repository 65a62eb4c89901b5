// The stages of a scene run (src/run/stages.hpp) on their own: settings, the controller's gains
// (one source of defaults, overrides per joint), the joint resolver's messages, the simulation
// at the start, the plan check's unreadable mesh, and one number grammar in scene files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "klimt/dynamics.hpp"
#include "klimt/scene.hpp"
#include "run/stages.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;

Scene scene(const std::string& text) { return read_scene_text(text, test::source_path("scenes/inline_test.yaml")); }

// The arm away from its initial pose, with the four-finger hand: PD's default gains depend on
// where they are taken.
const char* kPdArm = R"(
name: t
robots:
  - {name: arm, model: ../assets/robots/industrial6.yaml, initial: [0.3, 0.6, -0.9, 0.2, 0.7, 0]}
  - {name: hand, model: ../assets/grippers/four_finger.yaml, mount: {on: arm, at: RTCP}}
program:
  - wait: 0.1
)";

class StagesTest : public test::Fixture {};

TEST_F(StagesTest, SettingsTakeTheCallersOverridesAndCheckThem) {
  const Scene s = scene(std::string(kPdArm) + "output: {size: [320, 240], fps: 25, video: false}\n");
  RunOptions o;
  run::Settings st = run::resolve_settings(s, o);
  EXPECT_EQ(st.width, 320);
  EXPECT_EQ(st.fps, 25);
  EXPECT_FALSE(st.pictures());
  EXPECT_EQ(st.output_dir, fs::path("out") / "t");
  o.width = 640;
  o.gif = true;
  o.output_dir = "elsewhere";
  st = run::resolve_settings(s, o);
  EXPECT_EQ(st.width, 640);
  EXPECT_TRUE(st.pictures());
  EXPECT_EQ(st.output_dir, fs::path("elsewhere"));
  o.width = 8;
  test::expect_error([&] { run::resolve_settings(s, o); }, {"image size", "16 x 16"});
  o.width = 640;
  o.fps = 0;
  test::expect_error([&] { run::resolve_settings(s, o); }, {"fps"});
}

// The defaults of PD are diag(M(q_start)) omega^2 whether or not the scene overrides one joint:
// one override used to move every other joint's defaults from q_initial to q_start.
TEST_F(StagesTest, PdDefaultsAreTakenAtTheStartWithOrWithoutOverrides) {
  const std::string base = std::string(kPdArm) + "simulation: {controller: pd, omega: 30, zeta: 0.7";
  const Scene plain = scene(base + "}\n");
  const Scene tuned = scene(base + ", gains: [{robot: hand, joint: f1_proximal, kp: 123, kd: 4}]}\n");
  const Assembly a = assemble(plain);
  const Model& m = a.model;
  ASSERT_GT((a.q_start - m.q_initial).norm(), 0.5);

  // An independent computation of the expected gains: the joint-space inertia at the start.
  Data d(m);
  Eigen::MatrixXd M(m.nv, m.nv);
  crba(m, d, a.q_start, M);
  const Eigen::VectorXd kp = M.diagonal() * 30 * 30, kd = M.diagonal() * 2 * 0.7 * 30;

  const sim::Controller c_plain(m, run::controller_options(plain, a));
  const sim::Controller c_tuned(m, run::controller_options(tuned, assemble(tuned)));
  const int finger = m.joints[require_joint(m, "f1_proximal")].iv;
  for (int i = 0; i < m.nv; ++i) {
    EXPECT_NEAR(c_plain.kp()[i], kp[i], 1e-9 * (1 + kp[i])) << i;
    EXPECT_NEAR(c_plain.kd()[i], kd[i], 1e-9 * (1 + kd[i])) << i;
    if (i == finger) continue;
    EXPECT_EQ(c_tuned.kp()[i], c_plain.kp()[i]) << i;
    EXPECT_EQ(c_tuned.kd()[i], c_plain.kd()[i]) << i;
  }
  EXPECT_EQ(c_tuned.kp()[finger], 123);
  EXPECT_EQ(c_tuned.kd()[finger], 4);
  // The arm's defaults at the start differ from those at the initial pose (the test means something).
  crba(m, d, m.q_initial, M);
  EXPECT_GT(std::abs(M(1, 1) * 900 - kp[1]), 1e-3 * kp[1]);
}

TEST_F(StagesTest, DefaultGainsCheckTheirInputs) {
  const Assembly a = assemble(scene(kPdArm));
  const Model& m = a.model;
  sim::ControllerOptions o;
  o.kind = sim::ControllerKind::ComputedTorque;
  const sim::Gains g = sim::default_gains(m, o, m.q_initial);
  EXPECT_EQ(g.kp, Eigen::VectorXd::Constant(m.nv, 3600));
  EXPECT_EQ(g.kd, Eigen::VectorXd::Constant(m.nv, 120));
  test::expect_error([&] { sim::default_gains(m, o, Eigen::VectorXd::Zero(3)); }, {"3 values", std::to_string(m.nq)});
  o.overrides.push_back({m.nv, 1.0, std::nullopt, std::nullopt});
  test::expect_error([&] { sim::default_gains(m, o, m.q_initial); }, {"velocity " + std::to_string(m.nv)});
  o.overrides = {{0, -1.0, std::nullopt, std::nullopt}};
  test::expect_error([&] { sim::default_gains(m, o, m.q_initial); }, {"'a1'", "not negative"});
}

TEST_F(StagesTest, AGainOfAMisspelledJointNamesTheNearest) {
  const Scene s = scene(std::string(kPdArm) + "simulation: {gains: [{robot: hand, joint: f1_proximl, kp: 1}]}\n");
  const Assembly a = assemble(s);
  test::expect_error([&] { run::controller_options(s, a); },
                     {"inline_test.yaml:8", "robot 'hand'", "no independent joint named 'f1_proximl'", "nearest: f1_proximal"});
}

TEST_F(StagesTest, TheSimulationStartsAtThePlansStart) {
  const Scene s = scene(std::string(kPdArm) + "objects:\n  - {name: b, box: [0.1, 0.1, 0.1], mass: 0.2, pose: {xyz: [1, 1, 0.05]}}\n");
  const Assembly a = assemble(s);
  const ScenePlan p = plan_scene(s, a);
  run::SimulationSetup sim = run::build_simulation(s, a, p, object_start_poses(s, a));
  ASSERT_TRUE(sim.world && sim.simulation);
  EXPECT_LT((sim.world->q() - p.q_start).norm(), 1e-12);
  ASSERT_EQ(sim.world->object_count(), 1);
  EXPECT_NEAR((sim.world->object_pose(0).translation() - Eigen::Vector3d(1, 1, 0.05)).norm(), 0, 1e-12);
}

// A collision mesh that cannot be read stops the plan check (it used to be left out silently).
// A pair in self_collision_ignore that names no link of the scene's robots is refused with its
// line before anything runs, whether self-collision is on or not.
TEST_F(StagesTest, AnIgnoredSelfCollisionPairNamesItsLink) {
  const test::TempDir tmp("klimt_stages");
  const fs::path dir = tmp.path();
  std::ofstream(dir / "arm.yaml") << R"(
name: arm
links:
  - name: base
    successors: [{name: link, origin: {xyz: [0, 0, 0.1]}}]
  - name: link
    joint: {type: revolute, axis: [0, 1, 0]}
    limits: {lower: -1, upper: 1, velocity: 1, effort: 10}
    inertial: {mass: 1, inertia: [0.01, 0.01, 0.01, 0, 0, 0]}
bases: [{name: base}]
)";
  const Scene s = read_scene_text("robots:\n  - {name: arm, model: arm.yaml}\nprogram:\n  - ptp: {robot: arm, to: [0.5]}\n"
                                  "simulation:\n  self_collision_ignore: [[base, elbow]]\n",
                                  (dir / "scene.yaml").string());
  const Assembly a = assemble(s);
  test::expect_error([&] { plan_scene(s, a); }, {"scene.yaml:6", "self_collision_ignore", "no link 'elbow'"});
}

// A parallelogram four-bar with `closures:` in the scene: two cranks of 0.1 m hang from the base
// 0.2 m apart; a coupler of 0.2 m on the first crank's tip closes on the second's (a tree of
// three revolute joints, one loop). Started tilted 0.3 rad and left to swing under gravity, the
// cranks keep equal angles (a parallelogram's, in closed form) and the coupler stays level.
const char* kFourBar = R"(
name: four_bar
links:
  - name: base
    successors: [{name: crank1, origin: {xyz: [0, 0, 0.5]}}, {name: crank2, origin: {xyz: [0.2, 0, 0.5]}}]
  - name: crank1
    joint: {type: revolute, axis: [0, 1, 0]}
    limits: {lower: -3, upper: 3, velocity: 10, effort: 10}
    inertial: {mass: 0.2, com: [0, 0, -0.05], inertia: [0.0002, 0.0002, 0.00002, 0, 0, 0]}
    successors: [{name: coupler, origin: {xyz: [0, 0, -0.1]}}]
  - name: coupler
    joint: {type: revolute, axis: [0, 1, 0]}
    limits: {lower: -3, upper: 3, velocity: 10, effort: 10}
    inertial: {mass: 0.3, com: [0.1, 0, 0], inertia: [0.00002, 0.001, 0.001, 0, 0, 0]}
  - name: crank2
    joint: {type: revolute, axis: [0, 1, 0]}
    limits: {lower: -3, upper: 3, velocity: 10, effort: 10}
    inertial: {mass: 0.2, com: [0, 0, -0.05], inertia: [0.0002, 0.0002, 0.00002, 0, 0, 0]}
bases: [{name: base}]
)";

std::string four_bar_scene(const std::string& closure) {
  return "robots:\n  - {name: bar, model: bar.yaml, initial: {crank1: 0.3, crank2: 0.3, coupler: -0.3},\n"
         "     closures: [" + closure + "]}\nprogram:\n  - wait: 0.1\nsimulation: {controller: passive}\n";
}

TEST_F(StagesTest, ASceneClosureClosesTheLoopInTheWorld) {
  const test::TempDir tmp("klimt_stages");
  std::ofstream(tmp.path() / "bar.yaml") << kFourBar;
  const Scene s = read_scene_text(four_bar_scene("{a: coupler, a_pivot: [0.2, 0, 0], b: crank2, b_pivot: [0, 0, -0.1]}"),
                                  (tmp.path() / "scene.yaml").string());
  ASSERT_EQ(s.robots.front().closures.size(), 1u);
  const Assembly a = assemble(s);
  const Model& m = a.model;
  ASSERT_EQ(a.closures.size(), 1u);
  EXPECT_EQ(m.bodies[a.closures[0].body_a].name, "coupler");
  EXPECT_EQ(m.bodies[a.closures[0].body_b].name, "crank2");
  const ScenePlan p = plan_scene(s, a);
  run::SimulationSetup sim = run::build_simulation(s, a, p, object_start_poses(s, a));
  EXPECT_EQ(sim.world->stats().closure_constraints, 1);
  EXPECT_LT(sim.world->closure_residual(), 1e-12);
  const int iq1 = m.joints[m.joint_index("crank1")].iq_all, iq2 = m.joints[m.joint_index("crank2")].iq_all,
            iqc = m.joints[m.joint_index("coupler")].iq_all;
  double worst = 0, parallel = 0, level = 0, swing = 0;
  while (sim.world->time() < 1.0) {
    sim.simulation->step();
    const Eigen::VectorXd& q = sim.world->q_all();
    worst = std::max(worst, sim.world->closure_residual());
    parallel = std::max(parallel, std::abs(q[iq1] - q[iq2]));
    level = std::max(level, std::abs(q[iq1] + q[iqc]));
    swing = std::max(swing, 0.3 - q[iq1]);
  }
  EXPECT_GT(swing, 0.5);     // it swings through the bottom to -0.3 rad: measured 0.6
  EXPECT_LT(worst, 1e-8);    // measured 1.4e-15
  EXPECT_LT(parallel, 1e-8);  // measured 1.4e-14
  EXPECT_LT(level, 1e-8);    // measured 4.1e-15
}

// A closure's link is checked against the robot (with the nearest names), and its pivots must
// meet in the start configuration.
TEST_F(StagesTest, AClosureNamesItsUnknownLinkOrItsOpenStart) {
  const test::TempDir tmp("klimt_stages");
  std::ofstream(tmp.path() / "bar.yaml") << kFourBar;
  const std::string scene = (tmp.path() / "scene.yaml").string();
  const Scene unknown_a = read_scene_text(four_bar_scene("{a: couplr, a_pivot: [0.2, 0, 0], b: crank2, b_pivot: [0, 0, -0.1]}"), scene);
  test::expect_error([&] { assemble(unknown_a); },
                     {"scene.yaml:3", "robot 'bar': closure 1: a: the robot has no link named 'couplr'", "nearest: coupler"});
  const Scene unknown_b = read_scene_text(
      four_bar_scene("{a: coupler, a_pivot: [0.2, 0, 0], b: crank2, b_pivot: [0, 0, -0.1]}, {a: crank1, a_pivot: [0, 0, 0], b: crank3, b_pivot: [0, 0, 0]}"),
      scene);
  test::expect_error([&] { assemble(unknown_b); }, {"scene.yaml:3", "closure 2: b: the robot has no link named 'crank3'"});
  const Scene open = read_scene_text(four_bar_scene("{a: coupler, a_pivot: [0.2, 0, 0], b: crank2, b_pivot: [0, 0, -0.15]}"), scene);
  test::expect_error([&] { assemble(open); },
                     {"scene.yaml:3", "closure 1: the pivots on 'coupler' and 'crank2' lie 50 mm apart", "'initial:'"});
}

TEST_F(StagesTest, AnUnreadableCollisionMeshIsAnError) {
  const test::TempDir tmp("klimt_stages");
  const fs::path dir = tmp.path();
  std::ofstream(dir / "garbage.stl") << "these bytes are no mesh\n";
  std::ofstream(dir / "arm.yaml") << R"(
name: arm
links:
  - name: base
    successors: [{name: link, origin: {xyz: [0, 0, 0.1]}}]
  - name: link
    joint: {type: revolute, axis: [0, 1, 0]}
    limits: {lower: -1, upper: 1, velocity: 1, effort: 10}
    inertial: {mass: 1, inertia: [0.01, 0.01, 0.01, 0, 0, 0]}
    collision: [{mesh: {file: garbage.stl}}]
bases: [{name: base}]
)";
  const Scene s = read_scene_text("robots:\n  - {name: arm, model: arm.yaml}\nprogram:\n  - ptp: {robot: arm, to: [0.5]}\n",
                                  (dir / "scene.yaml").string());
  const Assembly a = assemble(s);
  test::expect_error([&] { plan_scene(s, a); }, {"scene.yaml", "collision check", "link 'link'", "garbage.stl"});
}

TEST_F(StagesTest, SceneAndProgramNumbersTakeExpressions) {
  const Scene s = scene(std::string(kPdArm) + "  - ptp: {robot: arm, to: [0, pi/4, -pi/4, 0, 2*pi/9, 0], speed: 1/2}\n"
                                              "simulation: {dt: 1/1000}\n");
  EXPECT_DOUBLE_EQ(s.simulation.world.dt, 0.001);
  ASSERT_EQ(s.program.size(), 2u);
  EXPECT_DOUBLE_EQ(s.program[1].spec.joints[1].value, M_PI / 4);
  EXPECT_DOUBLE_EQ(s.program[1].spec.motion.speed, 0.5);
  // Still finite, and still one number.
  test::expect_error([&] { scene(std::string(kPdArm) + "simulation: {dt: .inf}\n"); }, {"dt", "expected a finite number"});
  test::expect_error([&] { scene(std::string(kPdArm) + "simulation: {dt: '1,2'}\n"); }, {"dt", "'1,2'", "expected a finite number"});
  test::expect_error([&] { scene(std::string(kPdArm) + "simulation: {dt: 'pi/'}\n"); }, {"dt", "'pi/'", "expected a finite number"});
}

}  // namespace
}  // namespace klimt
