// Floating bases in the simulator (issue 11): Bullet's free multibody against klimt's own
// floating dynamics (an independent implementation of the same physics), momentum kept without
// gravity, and a quadruped standing on the ground under PD.
#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "klimt/configuration.hpp"
#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "floating_support.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

// A free torso with a two-link arm whose joints are not parallel (as in floating_base_test).
const char* kChain = R"(
name: free_arm
links:
  - {name: torso, joint: {type: floating}, inertial: {mass: 3, com: [0.02, -0.01, 0.1], inertia: [0.05, 0.04, 0.03, 0.002, 0, 0]},
     successors: [{name: upper, origin: {xyz: [0.2, 0, 0.1]}}]}
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 1, com: [0.15, 0, 0], inertia: [0.002, 0.01, 0.01, 0, 0, 0]},
     successors: [{name: fore, origin: {xyz: [0.3, 0, 0]}}]}
  - {name: fore, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 0.6, com: [0.12, 0.01, 0], inertia: [0.001, 0.005, 0.005, 0, 0, 0]}}
bases: [{name: torso, origin: {xyz: [0, 0, 1]}}]
)";

using test::rk4_step;

sim::WorldOptions free_space(const Eigen::Vector3d& gravity) {
  sim::WorldOptions o;
  o.ground = false;
  o.integrator = sim::Integrator::Rk4;
  o.gravity = gravity;
  return o;
}

// Bullet integrates a free base to first order only, RK4 or not: what it leaves of a conserved
// quantity halves with the step (measured without gravity over 1 s at 1 kHz: momentum 2.1e-4,
// angular momentum 3.5e-5, energy 2.7e-5 J of 0.29 J, each half at 0.5 kHz; Euler three times
// that). So these tests run at two steps and ask for small errors that fall with the step: the
// two dynamics converge to the same motion, and it keeps what physics keeps.
struct Gap {
  double pose = 0, twist = 0;
};

Gap bullet_against_klimt(const Model& m, double dt) {
  Eigen::VectorXd q = m.q_initial, v(m.nv);
  q.segment<4>(3) = Eigen::Vector4d(std::cos(0.2), 0.3 * std::sin(0.2), 0, std::sin(0.2) * std::sqrt(0.91));
  q[7] = 0.4;
  q[8] = -0.7;
  v << 0.2, -0.1, 0.3, 0.5, -0.8, 0.4, 2.0, -1.5;
  sim::WorldOptions o = free_space(kGravity);
  o.dt = dt;
  sim::World world(m, o);
  world.set_state(q, v);
  // The state reads back as it was set (the conversions to Bullet's base and back).
  EXPECT_LT((world.q() - q).norm(), 1e-14);
  EXPECT_LT((world.v() - v).norm(), 1e-13);
  Data d(m);
  for (int k = 0; k < static_cast<int>(std::lround(0.5 / dt)); ++k) {
    world.step();
    rk4_step(m, d, q, v, dt, kGravity);
  }
  // It fell: 0.5 g t^2 of its centre of mass, about 1.2 m.
  EXPECT_LT(world.q()[2], 0.2);
  Eigen::VectorXd dq(m.nv);
  difference(m, q, world.q(), dq);
  return {dq.norm(), (world.v() - v).norm()};
}

TEST(FloatingSim, BulletsFreeMultibodyFollowsKlimtsDynamics) {
  const Model m = compile(read_yaml_robot(kChain, "free_arm.yaml"));
  // Half a second of tumbling while falling: the same pose and twist (measured at 1 kHz: 3.4e-5
  // and 1.6e-4).
  const Gap a = bullet_against_klimt(m, 1e-3), b = bullet_against_klimt(m, 5e-4);
  EXPECT_LT(a.pose, 2e-4);
  EXPECT_LT(a.twist, 1e-3);
  EXPECT_LT(b.pose, 0.6 * a.pose);
  EXPECT_LT(b.twist, 0.6 * a.twist);
}

// A free chain in zero gravity whose joints move: its linear and angular momentum stay as they
// were (World keeps them where nothing outside pushes: Bullet's semi-implicit Euler alone lost
// 2.1e-4 of p in the second), and its centre of mass moves on the line p / m t.
TEST(FloatingSim, WithoutGravityMomentumIsKept) {
  const Model m = compile(read_yaml_robot(kChain, "free_arm.yaml"));
  Eigen::VectorXd v(m.nv);
  v << 0.2, -0.1, 0.3, 0.5, -0.8, 0.4, 2.0, -1.5;
  auto drift = [&](double dt) {
    sim::WorldOptions o = free_space(Eigen::Vector3d::Zero());
    o.dt = dt;
    sim::World world(m, o);
    world.set_state(m.q_initial, v);
    const sim::World::Momentum start = world.momentum();
    const double e0 = world.energy();
    EXPECT_GT(start.p.norm(), 0.1);  // it moves
    EXPECT_GT(start.L.norm(), 0.01);  // and turns
    for (int k = 0; k < static_cast<int>(std::lround(1.0 / dt)); ++k) world.step();
    const sim::World::Momentum end = world.momentum();
    EXPECT_GT((world.q() - m.q_initial).tail(2).cwiseAbs().maxCoeff(), 0.5);  // the joints moved
    return std::array<double, 4>{(end.p - start.p).norm() / start.p.norm(), (end.L - start.L).norm() / start.L.norm(),
                                 std::abs(world.energy() - e0) / e0, (end.com - start.com - start.p / 4.6).norm()};
  };
  const std::array<double, 4> a = drift(1e-3), b = drift(5e-4);
  EXPECT_LT(a[0], 1e-9);  // measured 1e-15 (rounding)
  EXPECT_LT(a[1], 1e-9);
  EXPECT_LT(a[2], 1e-7);  // measured 1.0e-9
  EXPECT_LT(a[3], 1e-6);  // m, measured 1.4e-8: the positions' first-order integration
  EXPECT_LT(b[2], 0.6 * a[2]);
  EXPECT_LT(b[3], 0.6 * a[3]);
}

// The quadruped of assets/robots, freed and dropped 1.5 cm onto the ground, holding its standing
// pose with PD on its eight joints: it lands, sags a little and stays up, level, where it fell.
TEST(FloatingSim, AQuadrupedStandsOnTheGroundUnderPd) {
  Chain c = load_robot(test::source_path("assets/robots/quadruped.yaml"));
  free_root(c);
  const Model m = compile(c);
  ASSERT_EQ(m.nv, 14);
  sim::WorldOptions wo;
  wo.ground = true;
  wo.ground_touches_robot = true;
  sim::World world(m, wo);
  Eigen::VectorXd q0 = m.q_initial;
  q0[2] = 0.42;
  world.set_state(q0, Eigen::VectorXd::Zero(m.nv));
  sim::SimulationOptions so;
  so.controller.kind = sim::ControllerKind::Pd;
  so.controller.kp = Eigen::VectorXd::Constant(m.nv, 300);
  so.controller.kd = Eigen::VectorXd::Constant(m.nv, 6);
  sim::Simulation s(world, so);
  s.run_until(3.0);
  const Eigen::VectorXd q = world.q();
  // The knee's load, a quarter of 11.6 kg at 0.113 m, against kp 300: a sag of about 0.01 rad.
  EXPECT_GT(q[2], 0.38);
  EXPECT_LT(q[2], 0.41);
  const Eigen::Quaterniond r(q[3], q[4], q[5], q[6]);
  EXPECT_LT(Eigen::AngleAxisd(r).angle(), 0.05);
  EXPECT_LT(q.head<2>().norm(), 0.02);
  for (int k = 7; k < m.nq; ++k) EXPECT_NEAR(q[k], q0[k], 0.05) << m.joints[k - 6].name;
  // Standing still: the momentum is gone, the centre of mass above the feet.
  const sim::World::Momentum mo = world.momentum();
  EXPECT_LT(mo.p.norm(), 1e-2);
  EXPECT_LT(mo.com.head<2>().norm(), 0.02);
  int feet = 0;
  for (const sim::Contact& ct : world.contacts()) feet += ct.body_a == "ground" || ct.body_b == "ground";
  EXPECT_GE(feet, 4);
  // The recording carries the base and the momentum columns.
  const std::string csv = s.recording().csv();
  EXPECT_NE(csv.find(",base.x,base.y,base.z,base.qw,base.qx,base.qy,base.qz,com.x,com.y,com.z,p.x,p.y,p.z,L.x,L.y,L.z\n"),
            std::string::npos);
  EXPECT_EQ(csv.find("q.torso"), std::string::npos);
}

// Two robots on the ground (two trees under the world, as a work cell compiles) collide with
// each other, and a robot's own links still do not: a slider driven into another pushes it.
TEST(WorkCell, TwoRobotsCollidersTouchAndPush) {
  const Model m = compile(read_yaml_robot(R"(
name: pushers
links:
  - {name: a, joint: {type: prismatic, axis: [1, 0, 0]}, inertial: {mass: 1, inertia: [0.01, 0.01, 0.01, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.1]}], successors: [{name: a_tip, origin: {xyz: [0.02, 0, 0]}}]}
  - {name: a_tip, inertial: {mass: 0.1, inertia: [0.001, 0.001, 0.001, 0, 0, 0]}, collision: [{box: [0.1, 0.1, 0.1]}]}
  - {name: b, joint: {type: prismatic, axis: [1, 0, 0]}, inertial: {mass: 1, inertia: [0.01, 0.01, 0.01, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.1]}]}
bases: [{name: a, origin: {xyz: [0, 0, 0.5]}}, {name: b, origin: {xyz: [0.4, 0, 0.5]}}]
)", "pushers.yaml"));
  sim::WorldOptions o;
  o.ground = false;
  sim::World world(m, o);
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nv);
  const int a = m.joints[m.joint_index("a")].iv, b = m.joints[m.joint_index("b")].iv;
  tau[a] = 2.0;
  bool touched = false;
  for (int k = 0; k < 2000; ++k) {
    world.set_torque(tau);
    world.step();
    for (const sim::Contact& c : world.contacts())
      touched = touched || (c.body_a == "link 'b'" && c.body_b.rfind("link 'a", 0) == 0) ||
                (c.body_b == "link 'b'" && c.body_a.rfind("link 'a", 0) == 0);
  }
  EXPECT_TRUE(touched);
  // a reached b after its 0.28 m gap (a and a_tip, overlapping each other all along, never
  // collided: a robot's own links do not) and pushed it on.
  EXPECT_GT(world.q()[b], 0.1);
  EXPECT_GT(world.q()[a], 0.38);
  EXPECT_EQ(world.stats().multibodies, 2);
}

// Two wheels on their own axes in the world, one geared to the other: two trees that a coupling
// joins are one multibody (a coupling's row acts inside one), and the follower turns with the
// driven wheel.
TEST(WorkCell, TreesJoinedByACouplingShareAMultibody) {
  const Model m = compile(read_yaml_robot(R"(
name: gears
links:
  - {name: wheel, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 1, inertia: [0.01, 0.01, 0.02, 0, 0, 0]}}
  - {name: pinion, joint: {type: revolute, axis: [0, 0, 1]}, depends: {on: wheel, multiplier: -2},
     inertial: {mass: 0.5, inertia: [0.005, 0.005, 0.01, 0, 0, 0]}}
  - {name: other, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 1, inertia: [0.01, 0.01, 0.02, 0, 0, 0]}}
bases: [{name: wheel}, {name: pinion, origin: {xyz: [0.3, 0, 0]}}, {name: other, origin: {xyz: [2, 0, 0]}}]
)", "gears.yaml"));
  sim::WorldOptions o;
  o.ground = false;
  sim::World world(m, o);
  EXPECT_EQ(world.stats().multibodies, 2);  // wheel and pinion; the other wheel alone
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nv);
  tau[m.joints[m.joint_index("wheel")].iv] = 0.1;
  for (int k = 0; k < 500; ++k) {
    world.set_torque(tau);
    world.step();
  }
  const double wheel = world.q_all()[m.joints[m.joint_index("wheel")].iq_all];
  EXPECT_GT(wheel, 0.05);
  EXPECT_NEAR(world.q_all()[m.joints[m.joint_index("pinion")].iq_all], -2 * wheel, 1e-6);
  EXPECT_EQ(world.q_all()[m.joints[m.joint_index("other")].iq_all], 0.0);
}

// Two free bodies (a crate, a drone with a rotor) and a fixed arm turning about the vertical.
const char* kCell = R"(
name: cell
links:
  - {name: crate, joint: {type: floating}, inertial: {mass: 2, inertia: [0.01, 0.01, 0.01, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.1]}]}
  - {name: drone, joint: {type: floating}, inertial: {mass: 1, inertia: [0.01, 0.01, 0.01, 0, 0, 0]},
     collision: [{sphere: 0.05}], successors: [{name: rotor, origin: {xyz: [0, 0, 0.06]}}]}
  - {name: rotor, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 0.1, inertia: [0.001, 0.001, 0.002, 0, 0, 0]}}
  - {name: swing, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 1, com: [0.25, 0, 0], inertia: [0.001, 0.02, 0.02, 0, 0, 0]},
     collision: [{box: [0.5, 0.04, 0.04], origin: {xyz: [0.25, 0, 0]}}]}
bases: [{name: crate, origin: {xyz: [0.3, 0.3, 0.5]}}, {name: drone, origin: {xyz: [-2, 0, 1]}}, {name: swing, origin: {xyz: [0, 0, 0.5]}}]
)";

// Each robot of a cell is a multibody of its own, so free robots stand beside fixed ones: two
// free bodies and a fixed arm in one world (one tree each). Without gravity the arm swings into
// the first free body and pushes it; under gravity both free bodies fall exactly as Bullet's
// semi-implicit Euler integrates a free fall, z_n = z_0 - g dt^2 n (n + 1) / 2, while the arm,
// turning about the vertical, stays where it is.
TEST(WorkCell, FreeRobotsBesideAFixedOneAreMultibodiesOfTheirOwn) {
  const Model m = compile(read_yaml_robot(kCell, "cell.yaml"));
  const int crate = m.body_index("crate"), drone = m.body_index("drone");
  {
    sim::WorldOptions o;
    o.ground = false;
    o.gravity.setZero();
    sim::World world(m, o);
    EXPECT_EQ(world.stats().multibodies, 3);
    EXPECT_EQ(world.stats().links, 2);  // the free bodies are their multibodies' bases
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(m.nv);
    tau[m.joints[m.joint_index("swing")].iv] = 0.5;
    bool touched = false;
    for (int k = 0; k < 1500; ++k) {
      world.set_torque(tau);
      world.step();
      for (const sim::Contact& c : world.contacts())
        touched = touched || (c.body_a == "link 'swing'" && c.body_b == "link 'crate'") ||
                  (c.body_a == "link 'crate'" && c.body_b == "link 'swing'");
    }
    EXPECT_TRUE(touched);
    // The swing turned counter-clockwise into the crate at 45 degrees and pushed it away from the
    // axis; the drone, far away, never moved.
    const Eigen::Vector3d c = world.body_pose(crate).translation();
    EXPECT_GT(Eigen::Vector2d(c.x(), c.y()).norm(), 0.5) << c.transpose();  // from 0.42
    EXPECT_EQ(world.body_pose(drone).translation(), Eigen::Vector3d(-2, 0, 1));
  }
  {
    sim::WorldOptions o;
    o.ground = false;
    sim::World world(m, o);
    const long n = 500;
    for (long k = 0; k < n; ++k) world.step();
    const double fall = 9.80665 * o.dt * o.dt * n * (n + 1) / 2;
    EXPECT_NEAR(world.body_pose(crate).translation().z(), 0.5 - fall, 1e-9);
    EXPECT_NEAR(world.body_pose(drone).translation().z(), 1.0 - fall, 1e-9);
    EXPECT_EQ(world.q()[m.joints[m.joint_index("swing")].iq], 0.0);
  }
}

TEST(FloatingSim, AFloatingJointOffTheRootIsRefused) {
  const Model m = compile(read_yaml_robot(R"(
name: two
links:
  - {name: a, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 1, inertia: [1, 1, 1, 0, 0, 0]}, successors: [{name: b}]}
  - {name: b, joint: {type: floating}, inertial: {mass: 1, inertia: [1, 1, 1, 0, 0, 0]}}
bases: [{name: a}]
)", "two.yaml"));
  test::expect_error([&] { sim::World w(m, sim::WorldOptions{}); }, {"two.yaml", "joint 'b'", "only on a link attached to the world", "not under link 'a'"});
  // Bullet inverts a free base's own inertia: a root without one is refused, named.
  const Model bare = compile(read_yaml_robot(R"(
name: bare
links:
  - {name: torso, joint: {type: floating}, successors: [{name: leg}]}
  - {name: leg, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 1, inertia: [1, 1, 1, 0, 0, 0]}}
bases: [{name: torso}]
)", "bare.yaml"));
  test::expect_error([&] { sim::World w(bare, sim::WorldOptions{}); }, {"bare.yaml", "link 'torso'", "floating base needs a mass"});
}

// A controller of a model with two floating roots (the cell's crate and drone): under PD and
// computed torque, away from the reference in every coordinate and moving, neither base's six
// velocities get a torque, while the rotor's and the arm's joints do.
TEST(WorkCell, ControllerGivesNoTorqueToAnyFreeBase) {
  const Model m = compile(read_yaml_robot(kCell, "cell.yaml"));
  std::vector<int> bases;
  for (const JointInfo& j : m.joints)
    if (j.type == JointType::Floating) bases.push_back(j.iv);
  ASSERT_EQ(bases.size(), 2u);
  const Eigen::VectorXd q = m.q_initial, v = Eigen::VectorXd::LinSpaced(m.nv, 0.3, -0.4);
  Eigen::VectorXd q_ref(m.nq), tau(m.nv);
  integrate(m, q, Eigen::VectorXd::LinSpaced(m.nv, -0.2, 0.25), 1.0, q_ref);
  const Eigen::VectorXd v_ref = Eigen::VectorXd::Zero(m.nv), a_ref = Eigen::VectorXd::Constant(m.nv, 0.5);
  Eigen::VectorXi saturated(m.nv);
  for (sim::ControllerKind kind : {sim::ControllerKind::Pd, sim::ControllerKind::ComputedTorque}) {
    sim::ControllerOptions o;
    o.kind = kind;
    sim::Controller c(m, o);
    c.compute(q, v, q_ref, v_ref, a_ref, tau, saturated);
    for (int iv : bases) {
      EXPECT_EQ(tau.segment<6>(iv).norm(), 0.0) << sim::to_string(kind) << " base at v " << iv;
      EXPECT_EQ(saturated.segment<6>(iv).sum(), 0);
    }
    for (const char* name : {"rotor", "swing"})
      EXPECT_GT(std::abs(tau[m.joints[m.joint_index(name)].iv]), 1e-3) << sim::to_string(kind) << ' ' << name;
  }
}

// The recording of that cell carries a set of base columns per free body, named by its floating
// joint, with the momentum of what each carries: falling freely, the crate (2 kg) and the drone
// with its rotor (1.1 kg) gain p_z = -m g t each, and the drone's centre of mass sits between it
// and its rotor.
TEST(WorkCell, RecordingHasBaseColumnsPerFreeBody) {
  const Model m = compile(read_yaml_robot(kCell, "cell.yaml"));
  sim::WorldOptions wo;
  wo.ground = false;
  sim::World world(m, wo);
  sim::SimulationOptions so;
  so.controller.kind = sim::ControllerKind::Passive;
  sim::Simulation s(world, so);
  s.run_until(0.5);
  const sim::Recording& r = s.recording();
  ASSERT_EQ(r.bases.size(), 2u);
  const std::string crate = m.joints[m.bodies[m.body_index("crate")].joint].name,
                    drone = m.joints[m.bodies[m.body_index("drone")].joint].name;
  EXPECT_EQ(r.bases[0].label, crate);
  EXPECT_EQ(r.bases[1].label, drone);
  const std::string csv = r.csv(), header = csv.substr(0, csv.find('\n'));
  for (const std::string& b : {crate, drone})
    for (const char* c : {".base.x,", ".base.qz,", ".com.x,", ".p.z,"})
      EXPECT_NE(header.find("," + b + c), std::string::npos) << b << c;
  EXPECT_NE(header.find("," + drone + ".L.z"), std::string::npos);
  EXPECT_EQ(header.find(",base.x"), std::string::npos);
  EXPECT_EQ(header.find("q." + crate + ","), std::string::npos);
  const double t = r.t.back(), g = 9.80665;
  EXPECT_NEAR(t, 0.5, 1e-9);
  EXPECT_NEAR(r.bases[0].p.back().z(), -2.0 * g * t, 1e-6);
  EXPECT_NEAR(r.bases[1].p.back().z(), -1.1 * g * t, 1e-6);
  const Eigen::Vector3d d = world.body_pose(m.body_index("drone")).translation();
  EXPECT_LT((r.bases[1].com.back() - (d + Eigen::Vector3d(0, 0, 0.1 * 0.06 / 1.1))).norm(), 1e-9);
  EXPECT_LT((r.bases[0].com.back() - world.body_pose(m.body_index("crate")).translation()).norm(), 1e-9);
  // Every other joint keeps its columns (the rotor, the arm).
  EXPECT_NE(header.find(",q.rotor,"), std::string::npos);
  EXPECT_NE(header.find(",q.swing,"), std::string::npos);
}

}  // namespace
}  // namespace klimt
