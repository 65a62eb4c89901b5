// The Bullet simulation against closed-form answers: the multibody agrees with klimt's FK, a
// compound pendulum's period, a passive double pendulum's energy, coupled joints held by gear and
// coupling constraints, computed-torque holding and tracking, joint limits.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using sim::World;

Model quiet(const std::string& path) {
  set_warning_handler([](const std::string&) {});
  Model m = compile(load_robot(path));
  set_warning_handler({});
  return m;
}

sim::WorldOptions no_ground() {
  sim::WorldOptions o;
  o.ground = false;
  return o;
}

// The compound pendulum of dynamics_test: 2 kg, centre of mass 0.5 m out along x, turning about
// +y, Iyy 0.01 about the com.
constexpr const char* kPendulum = R"(
name: pendulum
links:
  - {name: arm, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 2, com: [0.5, 0, 0], inertia: [0.02, 0.01, 0.02, 0, 0, 0]}}
bases: [{name: arm, origin: {xyz: [0, 0, 1]}}]
)";

class Sim : public test::Fixture {};

TEST_F(Sim, MultibodyPosesEqualForwardKinematics) {
  std::mt19937 rng(7);
  for (const std::string& path : {test::source_path("assets/robots/industrial6.yaml"),
                                 test::source_path("assets/robots/seven_dof.yaml"),
                                 test::source_path("assets/robots/mobile_manipulator.yaml"),
                                 test::source_path("assets/grippers/four_finger.yaml"),
                                 test::robot_path("ur5/ur_description/urdf/ur5.urdf"),
                                 test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"),
                                 test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf")}) {
    SCOPED_TRACE(path);
    const Model m = quiet(path);
    World w(m, no_ground());
    Data d(m);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = test::random_configuration(m, rng);
      w.set_state(q, Eigen::VectorXd::Zero(m.nv));
      fk(m, d, q);
      for (size_t b = 0; b < m.bodies.size(); ++b) {
        const Eigen::Isometry3d X = w.body_pose(static_cast<int>(b));
        EXPECT_LT((X.translation() - d.X_WB[b].translation()).norm(), 1e-9) << m.bodies[b].name;
        EXPECT_LT((X.linear() - d.X_WB[b].linear()).norm(), 1e-9) << m.bodies[b].name;
      }
    }
    EXPECT_EQ(w.stats().colliders, static_cast<int>(m.bodies.size()));
  }
}

TEST_F(Sim, CompoundPendulumPeriod) {
  const Model m = compile(read_yaml_robot(kPendulum, "pendulum.yaml"));
  World w(m, no_ground());
  // Hanging straight down at q = pi/2; start 0.01 rad away.
  const double rest = M_PI / 2;
  w.set_state(Eigen::VectorXd::Constant(1, rest + 0.01), Eigen::VectorXd::Zero(1));
  std::vector<double> crossings;
  double previous = 0.01;
  while (w.time() < 10) {
    w.step();
    const double x = w.q()[0] - rest;
    if (previous > 0 && x <= 0) {
      // Linear interpolation of the downward crossing inside the step.
      crossings.push_back(w.time() - w.options().dt * (-x) / (previous - x));
    }
    previous = x;
  }
  ASSERT_GE(crossings.size(), 5u);
  const double measured = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  const double expected = 2 * M_PI * std::sqrt((2 * 0.25 + 0.01) / (2 * 9.80665 * 0.5));
  EXPECT_NEAR(measured / expected, 1.0, 1e-3) << "measured " << measured << " s, expected " << expected << " s";
}

TEST_F(Sim, PassiveDoublePendulumKeepsItsEnergy) {
  const Model m = compile(read_yaml_robot(R"(
name: double_pendulum
links:
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, successors: [{name: lower, origin: {xyz: [0.5, 0, 0]}}],
     inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.021, 0.021, 0, 0, 0]}}
  - {name: lower, joint: {type: revolute, axis: [0, 1, 0]},
     inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.021, 0.021, 0, 0, 0]}}
bases: [{name: upper, origin: {xyz: [0, 0, 2]}}]
)", "double_pendulum.yaml"));
  // Bullet's semi-implicit Euler gains 3.6% here; a passive run is what RK4 is for.
  sim::WorldOptions options = no_ground();
  options.integrator = sim::Integrator::Rk4;
  World w(m, options);
  // The energy above the hanging rest is what the swing has to keep.
  w.set_state(Eigen::Vector2d(M_PI / 2, 0), Eigen::Vector2d::Zero());
  const double e_rest = w.energy();
  w.set_state(Eigen::Vector2d(0.3, 0.8), Eigen::Vector2d::Zero());
  const double e0 = w.energy();
  ASSERT_GT(e0 - e_rest, 5.0);
  double worst = 0;
  while (w.time() < 10) {
    w.step();
    worst = std::max(worst, std::abs(w.energy() - e0) / (e0 - e_rest));
  }
  EXPECT_LT(worst, 5e-3);
}

// A planned PTP from q0 to q1 (independent coordinates).
Trajectory ptp(const Model& m, const Eigen::VectorXd& q0, const Eigen::VectorXd& q1, double speed = 0.5) {
  Motion motion;
  motion.kind = Motion::Kind::Ptp;
  motion.speed = speed;
  motion.accel = speed;
  for (int k = 0; k < m.nq; ++k) motion.joints.emplace_back(k, q1[k]);
  return plan(m, {motion}, q0);
}

// Two links turning about parallel axes; the second follows the first: q2 = -0.5 q1 + 0.1, or
// an expression of it.
std::string coupled_pair(const std::string& depends) {
  return R"(
name: pair
links:
  - {name: a, joint: {type: revolute, axis: [0, 0, 1]}, limits: {lower: -1.5, upper: 1.5, effort: 50},
     successors: [{name: b, origin: {xyz: [0.3, 0, 0]}}],
     inertial: {mass: 1, com: [0.15, 0, 0], inertia: [0.001, 0.008, 0.008, 0, 0, 0]},
     collision: [{box: [0.3, 0.04, 0.04], origin: {xyz: [0.15, 0, 0]}}]}
  - {name: b, joint: {type: revolute, axis: [0, 0, 1]}, depends: )" +
         depends + R"(,
     inertial: {mass: 0.5, com: [0.1, 0, 0], inertia: [0.001, 0.002, 0.002, 0, 0, 0]},
     collision: [{box: [0.2, 0.04, 0.04], origin: {xyz: [0.1, 0, 0]}}]}
bases: [{name: a}]
)";
}

double max_coupling_residual_along(const Model& m, const Eigen::VectorXd& q1, double speed = 0.5) {
  World w(m, no_ground());
  sim::SimulationOptions options;
  options.record_rate = 0;
  sim::Simulation s(w, options);
  const Trajectory t = ptp(m, m.q_initial, q1, speed);
  s.follow(&t);
  s.run_until(t.duration() + 0.2);
  return s.summary().max_coupling_residual;
}

TEST_F(Sim, GearConstraintHoldsAMimicPairThroughItsRange) {
  const Model m = compile(read_yaml_robot(coupled_pair("{on: [a], multiplier: -0.5, offset: 0.1}"), "pair.yaml"));
  ASSERT_TRUE(m.couplings[0].linear);
  EXPECT_LT(max_coupling_residual_along(m, Eigen::VectorXd::Constant(1, 1.4), 1.0), 1e-6);
  World w(m, no_ground());
  EXPECT_EQ(w.stats().gear_constraints, 1);
}

TEST_F(Sim, CouplingConstraintHoldsAnExpression) {
  const Model m = compile(read_yaml_robot(coupled_pair("{on: [a], fn: \"0.6*sin(x) + 0.2*x^2\"}"), "pair.yaml"));
  ASSERT_FALSE(m.couplings[0].linear);
  EXPECT_LT(max_coupling_residual_along(m, Eigen::VectorXd::Constant(1, 1.4), 1.0), 1e-5);
  World w(m, no_ground());
  EXPECT_EQ(w.stats().coupling_constraints, 1);
}

TEST_F(Sim, RobotiqInnerPadsKeepTheirOrientationWhileClosing) {
  const Model m = quiet(test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"));
  ASSERT_EQ(m.nv, 1);
  World w(m, no_ground());
  sim::SimulationOptions options;
  options.record_rate = 0;
  sim::Simulation s(w, options);
  const Trajectory t = ptp(m, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, 0.8));
  s.follow(&t);
  const int pads[2] = {m.body_index("left_inner_finger_pad"), m.body_index("right_inner_finger_pad")};
  ASSERT_GE(pads[0], 0);
  ASSERT_GE(pads[1], 0);
  const Eigen::Matrix3d R0[2] = {w.body_pose(pads[0]).linear(), w.body_pose(pads[1]).linear()};
  double worst = 0, closed = 0;
  while (w.time() < t.duration() + 0.2) {
    s.step();
    for (int k = 0; k < 2; ++k)
      worst = std::max(worst, Eigen::AngleAxisd(R0[k].transpose() * w.body_pose(pads[k]).linear()).angle());
    closed = std::max(closed, w.q()[0]);
  }
  EXPECT_GT(closed, 0.79);
  EXPECT_LT(worst, 1e-4);
}

TEST_F(Sim, ComputedTorqueHoldsAPoseUnderGravity) {
  const Model m = quiet(test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"));
  World w(m, no_ground());
  Eigen::VectorXd q = m.q_initial;
  q.head(7) << 0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7;
  w.set_state(q, Eigen::VectorXd::Zero(m.nv));
  sim::SimulationOptions options;
  sim::Simulation s(w, options);
  s.run_until(2.0);
  EXPECT_LT((w.q() - q).cwiseAbs().maxCoeff(), 1e-4);
}

TEST_F(Sim, ComputedTorqueTracksAPtp) {
  const Model m = quiet(test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"));
  World w(m, no_ground());
  Eigen::VectorXd q0 = m.q_initial, q1 = m.q_initial;
  q0.head(7) << 0, -0.3, 0, -2.0, 0, 1.6, 0.8;
  q1.head(7) << 0.8, 0.2, -0.4, -1.2, 0.5, 2.2, -0.3;
  w.set_state(q0, Eigen::VectorXd::Zero(m.nv));
  sim::SimulationOptions options;
  sim::Simulation s(w, options);
  const Trajectory t = ptp(m, q0, q1);
  s.follow(&t);
  s.run_until(t.duration() + 0.5);
  const sim::Summary summary = s.summary();
  for (size_t i = 0; i < summary.joints.size(); ++i)
    EXPECT_LT(summary.max_tracking_error[i], 1e-3) << summary.joints[i];
  EXPECT_LT((w.q() - q1).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(summary.saturations, 0);
}

TEST_F(Sim, JointLimitStopsAJointDrivenAtFullEffort) {
  const Model m = compile(read_yaml_robot(coupled_pair("{on: [a], multiplier: 1}"), "pair.yaml"));
  World w(m, no_ground());
  sim::JointInput input;
  input.kind = sim::JointInput::Kind::Torque;
  input.t = {0.0, 2.0};
  input.values = {Eigen::VectorXd::Constant(1, 50), Eigen::VectorXd::Constant(1, 50)};
  sim::SimulationOptions options;
  options.record_rate = 0;
  sim::Simulation s(w, options);
  s.follow(&input);
  double highest = -1;
  while (w.time() < 2.0) {
    s.step();
    highest = std::max(highest, w.q()[0]);
  }
  EXPECT_GT(highest, 1.49);
  EXPECT_LT(highest - 1.5, 0.01);
}

}  // namespace
}  // namespace klimt
