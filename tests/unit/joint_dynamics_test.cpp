// Joint damping, Coulomb friction and armature from the robot files (issue 11), against closed
// forms: a damped pendulum's decay exp(-b t / 2I), an overdamped one at a stiff damping, a joint
// that friction stops at I v0^2 / 2F, a pendulum that friction holds, and the period that the
// armature lengthens to 2 pi sqrt((I + J) / m g d). Then klimt's own dynamics with them, and the
// files that carry them (URDF <dynamics>, YAML dynamics:) read, written and refused.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using sim::World;

// The compound pendulum of sim_test: 2 kg, centre of mass 0.5 m out along x, Iyy 0.01 about the
// com: I = 0.51 kg m^2 about the joint, m g d = 9.80665 N m. `joint` goes inside the joint map.
std::string pendulum(const std::string& joint, const std::string& axis = "[0, 1, 0]") {
  return "name: pendulum\nlinks:\n  - {name: arm, joint: {type: revolute, axis: " + axis + joint +
         "}, inertial: {mass: 2, com: [0.5, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}}\n"
         "bases: [{name: arm, origin: {xyz: [0, 0, 1]}}]\n";
}
constexpr double kI = 0.51, kMgd = 2 * 9.80665 * 0.5;
constexpr double kRest = M_PI / 2;  // hanging straight down

Model pendulum_model(const std::string& joint, const std::string& axis = "[0, 1, 0]") {
  return compile(read_yaml_robot(pendulum(joint, axis), "pendulum.yaml"));
}

sim::WorldOptions options(sim::Integrator integrator) {
  sim::WorldOptions o;
  o.ground = false;
  o.integrator = integrator;
  return o;
}

const sim::Integrator kIntegrators[] = {sim::Integrator::Euler, sim::Integrator::Rk4};

// The swing's peaks (local maxima of q - rest) and their times, over `seconds`.
struct Peaks {
  std::vector<double> t, x;
};
Peaks peaks(World& w, double seconds) {
  Peaks p;
  double x2 = w.q()[0] - kRest, x1 = x2;
  while (w.time() < seconds) {
    w.step();
    const double x = w.q()[0] - kRest;
    if (x1 > x2 && x1 >= x && x1 > 0) {
      p.t.push_back(w.time() - w.options().dt);
      p.x.push_back(x1);
    }
    x2 = x1;
    x1 = x;
  }
  return p;
}

class JointDynamics : public test::Fixture {};

TEST_F(JointDynamics, DampedPendulumDecaysAsTheClosedForm) {
  const double b = 0.2;
  for (sim::Integrator integrator : kIntegrators) {
    SCOPED_TRACE(sim::to_string(integrator));
    const Model m = pendulum_model(", dynamics: {damping: 0.2}");
    EXPECT_EQ(m.joints[0].damping, b);
    World w(m, options(integrator));
    w.set_state(Eigen::VectorXd::Constant(1, kRest + 0.02), Eigen::VectorXd::Zero(1));
    const Peaks p = peaks(w, 10);
    ASSERT_GE(p.x.size(), 6u);
    // Successive peaks of A exp(-sigma t) cos(omega_d t) are one damped period apart, their
    // ratio exp(-sigma T_d) exactly: sigma from the first and the last.
    const double sigma = std::log(p.x.front() / p.x.back()) / (p.t.back() - p.t.front());
    const double expected = b / (2 * kI);
    EXPECT_NEAR(sigma / expected, 1.0, 0.01) << "sigma " << sigma << " 1/s, closed form " << expected;
  }
}

TEST_F(JointDynamics, TheWorldsJointDampingReplacesTheFilesOwn) {
  const Model m = pendulum_model(", dynamics: {damping: 0.2}");
  for (double override_value : {0.0, 0.4}) {
    SCOPED_TRACE(override_value);
    sim::WorldOptions o = options(sim::Integrator::Euler);
    o.joint_damping = override_value;
    World w(m, o);
    w.set_state(Eigen::VectorXd::Constant(1, kRest + 0.02), Eigen::VectorXd::Zero(1));
    const double e0 = w.energy();
    const Peaks p = peaks(w, 6);
    ASSERT_GE(p.x.size(), 4u);
    const double sigma = std::log(p.x.front() / p.x.back()) / (p.t.back() - p.t.front());
    if (override_value == 0) {
      // No damping at all: the energy stays (semi-implicit Euler's own wobble is O(dt)).
      EXPECT_NEAR(w.energy(), e0, 1e-4 * std::abs(e0));
      EXPECT_LT(std::abs(sigma), 1e-3);
    } else {
      EXPECT_NEAR(sigma / (override_value / (2 * kI)), 1.0, 0.01);
    }
  }
}

TEST_F(JointDynamics, StiffDampingIsStableAtOneKilohertz) {
  // b dt / I = 3.9: an explicit damping torque would overshoot rest by a factor 2.9 a step and
  // diverge. Overdamped, the pendulum creeps back at the slow root of I s^2 + b s + m g d = 0.
  const double b = 2000;
  for (sim::Integrator integrator : kIntegrators) {
    SCOPED_TRACE(sim::to_string(integrator));
    const Model m = pendulum_model(", dynamics: {damping: 2000}");
    World w(m, options(integrator));
    const double x0 = 0.01;
    w.set_state(Eigen::VectorXd::Constant(1, kRest + x0), Eigen::VectorXd::Zero(1));
    for (int k = 0; k < 2000; ++k) w.step();
    const double slow = (-b + std::sqrt(b * b - 4 * kI * kMgd)) / (2 * kI);
    const double fast = (-b - std::sqrt(b * b - 4 * kI * kMgd)) / (2 * kI);
    // x(t) = c1 e^(slow t) + c2 e^(fast t) with x(0) = x0, x'(0) = 0.
    const double c1 = x0 * fast / (fast - slow);
    const double expected = c1 * std::exp(slow * w.time());
    EXPECT_NEAR((w.q()[0] - kRest) / expected, 1.0, 1e-3) << "at t = " << w.time();
    EXPECT_LT(std::abs(w.v()[0]), 1e-3);
  }
}

TEST_F(JointDynamics, CoulombFrictionStopsAJointWhereTheClosedFormSays) {
  // About the vertical: gravity does no work. From v0 the friction decelerates at F / I, the
  // joint stops after I v0 / F, having turned I v0^2 / 2F, and stays.
  const double F = 0.5, v0 = 2;
  for (sim::Integrator integrator : kIntegrators) {
    SCOPED_TRACE(sim::to_string(integrator));
    const Model m = pendulum_model(", dynamics: {friction: 0.5}", "[0, 0, 1]");
    World w(m, options(integrator));
    EXPECT_EQ(w.stats().friction_constraints, 1);
    w.set_state(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, v0));
    double stopped_at = -1;
    while (w.time() < 3) {
      w.step();
      if (stopped_at < 0 && std::abs(w.v()[0]) < 1e-12) stopped_at = w.time();
    }
    const double t_stop = kI * v0 / F, angle = kI * v0 * v0 / (2 * F);
    EXPECT_NEAR(stopped_at, t_stop, 2 * w.options().dt);
    EXPECT_NEAR(w.q()[0] / angle, 1.0, 1e-3) << "turned " << w.q()[0] << " rad, closed form " << angle;
    const double q_rest = w.q()[0];
    for (int k = 0; k < 500; ++k) w.step();
    EXPECT_EQ(w.q()[0], q_rest);
    // Stuck: the solver stops once its residual is below 1e-12 rad/s (world.cpp), which leaves
    // the velocity at a denormal (4.9e-324 measured) rather than an exact zero.
    EXPECT_LT(std::abs(w.v()[0]), 1e-300);
  }
  // With an armature J the same friction stops I + J: at (I + J) v0^2 / 2F.
  for (sim::Integrator integrator : kIntegrators) {
    SCOPED_TRACE(sim::to_string(integrator));
    const Model m = pendulum_model(", dynamics: {friction: 0.5, armature: 0.3}", "[0, 0, 1]");
    World w(m, options(integrator));
    w.set_state(Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, v0));
    for (int k = 0; k < 4000; ++k) w.step();
    const double angle = (kI + 0.3) * v0 * v0 / (2 * F);
    EXPECT_NEAR(w.q()[0] / angle, 1.0, 1e-3) << "turned " << w.q()[0] << " rad, closed form " << angle;
    EXPECT_LT(std::abs(w.v()[0]), 1e-12);
  }
}

TEST_F(JointDynamics, CoulombFrictionHoldsAPendulumBelowItsBreakaway) {
  // 0.1 rad from rest gravity pulls with m g d sin(0.1) = 0.979 N m.
  for (sim::Integrator integrator : kIntegrators) {
    SCOPED_TRACE(sim::to_string(integrator));
    {
      const Model m = pendulum_model(", dynamics: {friction: 1.0}");
      World w(m, options(integrator));
      w.set_state(Eigen::VectorXd::Constant(1, kRest + 0.1), Eigen::VectorXd::Zero(1));
      for (int k = 0; k < 1000; ++k) w.step();
      EXPECT_NEAR(w.q()[0], kRest + 0.1, 1e-12) << "a friction above the pull holds";
    }
    {
      // Below the pull it swings about a centre that friction shifts by F / k (k = m g d, small
      // angles) against the motion: each half swing loses 2F / k of amplitude, until a turning
      // point lies inside the dead band |x| <= F / k. From 0.1: -0.0388 (outside), then
      // 0.1 - 4F/k = -0.0224 (inside), for good.
      const double F = 0.3;
      const Model m = pendulum_model(", dynamics: {friction: 0.3}");
      World w(m, options(integrator));
      w.set_state(Eigen::VectorXd::Constant(1, kRest + 0.1), Eigen::VectorXd::Zero(1));
      for (int k = 0; k < 8000; ++k) w.step();
      const double x = w.q()[0] - kRest;
      EXPECT_LE(std::abs(x), std::asin(F / kMgd) + 1e-6);
      EXPECT_LT(std::abs(w.v()[0]), 1e-12);
      EXPECT_NEAR(x, 0.1 - 4 * F / kMgd, 5e-4);
    }
  }
}

TEST_F(JointDynamics, ArmatureLengthensThePendulumsPeriod) {
  // gear_ratio 10, rotor_inertia 0.002: armature 0.2 kg m^2. (RK4 is first order in the torques
  // that stand in for the armature, held over its step: measured 1.4 % of amplitude lost in 12 s,
  // so the amplitude is asserted for Euler only.)
  for (sim::Integrator integrator : kIntegrators) {
    SCOPED_TRACE(sim::to_string(integrator));
    const Model m = pendulum_model(", dynamics: {gear_ratio: 10, rotor_inertia: 0.002}");
    ASSERT_NEAR(m.joints[0].armature, 0.2, 1e-15);
    World w(m, options(integrator));
    w.set_state(Eigen::VectorXd::Constant(1, kRest + 0.01), Eigen::VectorXd::Zero(1));
    const Peaks p = peaks(w, 12);
    ASSERT_GE(p.t.size(), 4u);
    const double period = (p.t.back() - p.t.front()) / static_cast<double>(p.t.size() - 1);
    const double expected = 2 * M_PI * std::sqrt((kI + 0.2) / kMgd);
    EXPECT_NEAR(period / expected, 1.0, 1e-3) << "period " << period << " s, closed form " << expected;
    // And no energy made or lost by the torques that stand in for the rotor (its kinetic energy
    // is not in World::energy(): the swing's amplitude instead).
    if (integrator == sim::Integrator::Euler) {
      EXPECT_NEAR(p.x.back() / p.x.front(), 1.0, 1e-3);
    }
  }
}

TEST_F(JointDynamics, KlimtsDynamicsCarryThem) {
  // A two-joint arm whose second joint is geared to a third (a coupling), with every loss.
  const Model m = compile(read_yaml_robot(R"(
name: lossy
links:
  - {name: a, joint: {type: revolute, axis: [0, 1, 0], dynamics: {damping: 0.3, friction: 0.2, armature: 0.05}},
     inertial: {mass: 1, com: [0.2, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}, successors: [{name: b, origin: {xyz: [0.4, 0, 0]}}]}
  - {name: b, joint: {type: revolute, axis: [0, 1, 0], dynamics: {damping: 0.1, armature: 0.02}},
     inertial: {mass: 0.5, com: [0.2, 0, 0], inertia: [0.01, 0.01, 0.01, 0, 0, 0]}, successors: [{name: c, origin: {xyz: [0.4, 0, 0]}}]}
  - {name: c, joint: {type: revolute, axis: [0, 1, 0], dynamics: {armature: 0.01, damping: 0.05}}, depends: {on: b, multiplier: 2},
     inertial: {mass: 0.2, com: [0.1, 0, 0], inertia: [0.001, 0.001, 0.001, 0, 0, 0]}}
bases: [{name: a}]
)", "lossy.yaml"));
  Model rigid = m;
  for (JointInfo& j : rigid.joints) j.damping = j.friction = j.armature = 0;
  Data d(m), dr(rigid);
  const Eigen::Vector2d q(0.3, -0.7), v(1.5, -0.4), a(0.2, 2.0);
  Eigen::MatrixXd M(2, 2), Mr(2, 2);
  crba(m, d, q, M);
  crba(rigid, dr, q, Mr);
  // G = [1 0; 0 1; 0 2]: the armature adds diag(0.05, 0.02 + 4 * 0.01).
  EXPECT_NEAR((M - Mr - Eigen::Vector2d(0.05, 0.06).asDiagonal().toDenseMatrix()).norm(), 0, 1e-14);
  Eigen::VectorXd tau(2), tau_r(2);
  rnea(m, d, q, v, a, tau);
  rnea(rigid, dr, q, v, a, tau_r);
  // damping G' B G v: joint b sees 0.1 * -0.4 + 2 * (0.05 * 2 * -0.4); friction 0.2 sign(1.5).
  const Eigen::Vector2d losses(0.05 * 0.2 + 0.3 * 1.5 + 0.2, 0.06 * 2.0 + 0.1 * -0.4 + 2 * 0.05 * 2 * -0.4);
  EXPECT_NEAR((tau - tau_r - losses).norm(), 0, 1e-13);
  Eigen::VectorXd back(2);
  forward_dynamics(m, d, q, v, tau, back);
  EXPECT_NEAR((back - a).norm(), 0, 1e-12);
  // At rest the friction is zero here (no sticking in klimt's dynamics: the simulator sticks).
  rnea(m, d, q, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), tau);
  rnea(rigid, dr, q, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), tau_r);
  EXPECT_NEAR((tau - tau_r).norm(), 0, 1e-14);
}

TEST_F(JointDynamics, ComputedTorqueCompensatesThemInTheSimulator) {
  // The controller's model has the same losses as the world: a held pose stays held.
  const Model m = pendulum_model(", dynamics: {damping: 0.5, friction: 0.1, armature: 0.3}");
  World w(m, options(sim::Integrator::Euler));
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(1, kRest + 0.4);
  w.set_state(q, Eigen::VectorXd::Constant(1, 0.3));
  Data d(m);
  Eigen::VectorXd tau(1);
  // Constant velocity 0.3 rad/s: tau = rnea(q, v, 0) each step, with the world's own state.
  for (int k = 0; k < 1000; ++k) {
    rnea(m, d, w.q(), w.v(), Eigen::VectorXd::Zero(1), tau);
    w.set_torque(tau);
    w.step();
  }
  EXPECT_NEAR(w.v()[0], 0.3, 1e-3);
  EXPECT_NEAR(w.q()[0], kRest + 0.4 + 0.3, 2e-3);
}

TEST_F(JointDynamics, FilesCarryThemBothWays) {
  const std::string urdf = R"(<robot name="r">
  <link name="base"/>
  <link name="arm"><inertial><mass value="1"/><origin xyz="0.2 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/><dynamics damping="0.05" friction="0.3"/></joint>
</robot>)";
  const Chain c = read_urdf(urdf, "r.urdf");
  const Model m = compile(c);
  ASSERT_EQ(m.joints.size(), 1u);
  EXPECT_EQ(m.joints[0].damping, 0.05);
  EXPECT_EQ(m.joints[0].friction, 0.3);
  // URDF out and back.
  const Model again = compile(read_urdf(write_urdf(c), "again.urdf"));
  EXPECT_EQ(again.joints[0].damping, 0.05);
  EXPECT_EQ(again.joints[0].friction, 0.3);
  // YAML out and back, with an armature too.
  Chain cy = c;
  for (Link& l : cy.links)
    if (l.name == "arm") l.joint.dynamics.armature = 0.125;
  const Model y = compile(read_yaml_robot(write_yaml_robot(cy), "again.yaml"));
  EXPECT_EQ(y.joints[0].damping, 0.05);
  EXPECT_EQ(y.joints[0].friction, 0.3);
  EXPECT_EQ(y.joints[0].armature, 0.125);
  // URDF has no armature: written without it, and said so.
  const std::string out = write_urdf(cy);
  const std::vector<std::string> w = take_warnings();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("armature 0.125 cannot be written to URDF"), std::string::npos) << w[0];
  EXPECT_NE(out.find("<dynamics damping=\"0.05\" friction=\"0.3\"/>"), std::string::npos) << out;
}

TEST_F(JointDynamics, BadValuesAreRefusedWithTheirPlace) {
  test::expect_error([] { pendulum_model(", dynamics: {damping: -0.1}"); },
                     {"pendulum.yaml:3", "link 'arm'", "dynamics: damping is -0.1 (must not be negative)"});
  test::expect_error([] { pendulum_model(", dynamics: {friction: .nan}"); }, {"pendulum.yaml", "link 'arm'", "friction"});
  test::expect_error([] { pendulum_model(", dynamics: {armature: 0.1, gear_ratio: 2, rotor_inertia: 1}"); },
                     {"pendulum.yaml:3", "give 'armature' or 'gear_ratio' with 'rotor_inertia', not both"});
  test::expect_error([] { pendulum_model(", dynamics: {gear_ratio: 2}"); }, {"pendulum.yaml:3", "'gear_ratio' and 'rotor_inertia' go together"});
  test::expect_error([] { pendulum_model(", dynamics: {gear_ratio: 0, rotor_inertia: 1}"); }, {"pendulum.yaml:3", "gear_ratio is 0"});
  test::expect_error([] { pendulum_model(", dynamics: {dampin: 1}"); }, {"pendulum.yaml:3", "dampin"});
  test::expect_error(
      [] {
        read_urdf(R"(<robot name="r"><link name="base"/><link name="arm"/>
<joint name="j" type="continuous"><parent link="base"/><child link="arm"/>
  <dynamics damping="-2"/></joint></robot>)",
                  "bad.urdf");
      },
      {"bad.urdf:3", "joint 'j'", "<dynamics> damping=\"-2\""});
}

}  // namespace
}  // namespace klimt
