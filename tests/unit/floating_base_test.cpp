// Floating bases (issue 11): the configuration space (integrate/difference), and the dynamics of
// a free body against Newton-Euler written out here, and of a free chain against the physics it
// must keep: momentum and energy without gravity, the centre of mass falling at g with it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "klimt/configuration.hpp"
#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "floating_support.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::VectorXd random_pose(const Model& m, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::VectorXd q(m.nq);
  for (int k = 0; k < m.nq; ++k) q[k] = n(rng);
  normalize(m, q);
  return q;
}

Eigen::VectorXd random_vector(int size, std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::VectorXd v(size);
  for (int k = 0; k < size; ++k) v[k] = n(rng);
  return v;
}

const char* kBody = R"(
name: free
links:
  - {name: body, joint: {type: floating}, inertial: {mass: 2.5, com: [0.1, -0.2, 0.05], inertia: [0.3, 0.2, 0.25, 0.01, -0.02, 0.03]}}
bases: [{name: body}]
)";

// A free torso with a two-link arm: the smallest tree where the base and the joints exchange
// momentum.
const char* kChain = R"(
name: free_arm
links:
  - {name: torso, joint: {type: floating}, inertial: {mass: 3, com: [0, 0, 0.1], inertia: [0.05, 0.04, 0.03, 0, 0, 0]},
     successors: [{name: upper, origin: {xyz: [0.2, 0, 0.1]}}]}
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 1, com: [0.15, 0, 0], inertia: [0.002, 0.01, 0.01, 0, 0, 0]},
     successors: [{name: fore, origin: {xyz: [0.3, 0, 0]}}]}
  - {name: fore, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 0.6, com: [0.12, 0.01, 0], inertia: [0.001, 0.005, 0.005, 0, 0, 0]}}
bases: [{name: torso, origin: {xyz: [0, 0, 1]}}]
)";

TEST(FloatingBase, IntegrateFollowsTheScrewMotion) {
  const Model m = compile(read_yaml_robot(kBody, "free.yaml"));
  // Forward at 1 m/s along its own x while turning at 1 rad/s about its z: a circle of radius 1
  // about (0, 1, 0); after pi seconds at (0, 2, 0), turned by pi.
  Eigen::VectorXd q = m.q_initial, v(6), q1(7);
  v << 1, 0, 0, 0, 0, 1;
  integrate(m, q, v, M_PI, q1);
  EXPECT_LT((q1.head<3>() - Eigen::Vector3d(0, 2, 0)).norm(), 1e-14);
  EXPECT_NEAR(std::abs(q1[6]), 1.0, 1e-14);  // quaternion (0, 0, 0, +-1)
  // difference is its inverse, from any pose, for turns below pi.
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q0 = random_pose(m, rng);
    Eigen::VectorXd w = random_vector(6, rng);
    w.tail<3>() *= 2.5 / std::max(1.0, w.tail<3>().norm());
    Eigen::VectorXd qt(7), back(6);
    integrate(m, q0, w, 1.0, qt);
    EXPECT_NEAR(qt.segment<4>(3).norm(), 1.0, 1e-15);
    difference(m, q0, qt, back);
    EXPECT_LT((back - w).norm(), 1e-12) << trial;
  }
  // Sizes are checked.
  Eigen::VectorXd bad(6);
  test::expect_error([&] { integrate(m, bad, v, 1, q1); }, {"integrate", "q has 6 entries", "nq = 7"});
}

// Newton-Euler for one rigid body in its own axes: with w, v the body twist and alpha, a its
// rate (of the body-axis components), the com accelerates by a + w x v + alpha x c + w x (w x c);
// F = m (that - R' g), N (about the origin) = I_c alpha + w x I_c w + c x F.
TEST(FloatingBase, OneFreeBodyFollowsNewtonEuler) {
  const Model m = compile(read_yaml_robot(kBody, "free.yaml"));
  const double mass = 2.5;
  const Eigen::Vector3d c(0.1, -0.2, 0.05);
  Eigen::Matrix3d Ic;
  Ic << 0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25;
  Data d(m);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = random_pose(m, rng), v = random_vector(6, rng), a = random_vector(6, rng);
    const Eigen::Matrix3d R = Eigen::Quaterniond(q[3], q[4], q[5], q[6]).toRotationMatrix();
    const Eigen::Vector3d vo = v.head<3>(), w = v.tail<3>(), ao = a.head<3>(), al = a.tail<3>();
    const Eigen::Vector3d acc = ao + w.cross(vo) + al.cross(c) + w.cross(w.cross(c));
    const Eigen::Vector3d F = mass * (acc - R.transpose() * kGravity);
    const Eigen::Vector3d N = Ic * al + w.cross(Ic * w) + c.cross(F);
    Eigen::VectorXd tau(6);
    rnea(m, d, q, v, a, tau);
    EXPECT_LT((tau.head<3>() - F).norm(), 1e-12) << trial;
    EXPECT_LT((tau.tail<3>() - N).norm(), 1e-12) << trial;
    // The mass matrix in the same coordinates.
    Eigen::MatrixXd M(6, 6), expected(6, 6);
    expected << mass * Eigen::Matrix3d::Identity(), -mass * skew(c), mass * skew(c), Ic - mass * skew(c) * skew(c);
    crba(m, d, q, M);
    EXPECT_LT((M - expected).norm(), 1e-12) << trial;
  }
}

// Momentum of every body about the world origin from the body poses and twists (the frame
// velocities), summed here: [L; p] with L about `point`.
struct Momentum {
  Eigen::Vector3d p, L, com;
  double kinetic = 0;
};
Momentum momentum(const Model& m, Data& d, const Eigen::VectorXd& q, const Eigen::VectorXd& v) {
  fk(m, d, q);
  Momentum out{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  double total = 0;
  for (size_t b = 0; b < m.bodies.size(); ++b) {
    const Body& body = m.bodies[b];
    out.com += body.mass * (d.X_WB[b] * body.com);
    total += body.mass;
  }
  out.com /= total;
  for (size_t b = 0; b < m.bodies.size(); ++b) {
    const Body& body = m.bodies[b];
    const FrameId f{static_cast<int>(b), -1};
    const Eigen::Matrix<double, 6, 1> tw = frame_velocity(m, d, f, Expressed::World, v);
    const Eigen::Matrix3d R = d.X_WB[b].linear();
    const Eigen::Vector3d r = d.X_WB[b] * body.com, w = tw.tail<3>();
    const Eigen::Vector3d vc = tw.head<3>() + w.cross(r - d.X_WB[b].translation());
    const Eigen::Matrix3d I = R * body.inertia * R.transpose();
    out.p += body.mass * vc;
    out.L += (r - out.com).cross(body.mass * vc) + I * w;
    out.kinetic += 0.5 * body.mass * vc.squaredNorm() + 0.5 * w.dot(I * w);
  }
  return out;
}

using test::rk4_step;

// What RK4 (floating_support.hpp) leaves of a conserved quantity falls with the step as the integration error
// does (integrate() at the stage twists is second order on the group: measured 4x smaller at
// half the step), so each check runs at dt and dt/2: small at dt, and smaller at dt/2.
struct Drift {
  double p = 0, L = 0, kinetic = 0, com = 0;
};

TEST(FloatingBase, AFreeChainKeepsItsMomentumAndEnergy) {
  const Model m = compile(read_yaml_robot(kChain, "free_arm.yaml"));
  ASSERT_EQ(m.nq, 9);
  ASSERT_EQ(m.nv, 8);
  Data d(m);
  Eigen::VectorXd q0 = m.q_initial, v0(8);
  q0[7] = 0.4;
  q0[8] = -0.7;
  v0 << 0.2, -0.1, 0.3, 0.5, -0.8, 0.4, 2.0, -1.5;
  const Eigen::Vector3d none = Eigen::Vector3d::Zero();
  const Momentum start = momentum(m, d, q0, v0);
  // The mass matrix is the kinetic energy's: 1/2 v' M v from the bodies' own motion.
  Eigen::MatrixXd M(8, 8);
  crba(m, d, q0, M);
  EXPECT_NEAR(0.5 * v0.dot(M * v0), start.kinetic, 1e-12 * start.kinetic);
  const double total = 4.6, t = 2.0;
  auto drift = [&](double dt) {
    Eigen::VectorXd q = q0, v = v0;
    for (int k = 0; k < static_cast<int>(std::lround(t / dt)); ++k) rk4_step(m, d, q, v, dt, none);
    const Momentum end = momentum(m, d, q, v);
    // The arm moved relative to the torso (the test is not of a rigid body).
    EXPECT_GT(std::abs(q[7] - 0.4), 0.5);
    // The centre of mass drifts in a straight line at p / m.
    return Drift{(end.p - start.p).norm(), (end.L - start.L).norm(), std::abs(end.kinetic - start.kinetic) / start.kinetic,
                 (end.com - start.com - start.p / total * t).norm()};
  };
  const Drift a = drift(1e-3), b = drift(5e-4);  // measured at 1e-3: 6.8e-8, 4e-8 (p, com)
  EXPECT_LT(a.p, 1e-6);
  EXPECT_LT(a.L, 1e-6);
  EXPECT_LT(a.kinetic, 1e-7);
  EXPECT_LT(a.com, 1e-6);
  EXPECT_LT(b.p, a.p / 3);
  EXPECT_LT(b.com, a.com / 3);
}

TEST(FloatingBase, UnderGravityTheCentreOfMassFallsAtG) {
  const Model m = compile(read_yaml_robot(kChain, "free_arm.yaml"));
  Data d(m);
  Eigen::VectorXd v0(8);
  v0 << 0.1, 0.2, -0.3, 0.4, 0.3, -0.2, 1.0, 0.5;
  const Momentum start = momentum(m, d, m.q_initial, v0);
  const double total = 4.6, t = 1.0;
  Eigen::VectorXd q, v;
  auto drift = [&](double dt) {
    q = m.q_initial;
    v = v0;
    for (int k = 0; k < static_cast<int>(std::lround(t / dt)); ++k) rk4_step(m, d, q, v, dt, kGravity);
    const Momentum end = momentum(m, d, q, v);
    // Gravity exerts no torque about the centre of mass.
    return Drift{(end.p - start.p - total * kGravity * t).norm(), (end.L - start.L).norm(), 0,
                 (end.com - start.com - start.p / total * t - 0.5 * kGravity * t * t).norm()};
  };
  const Drift b = drift(5e-4), a = drift(1e-3);  // measured at 1e-3: 4e-7, 3.9e-7 (p, com)
  EXPECT_LT(a.p, 4e-6);
  EXPECT_LT(a.L, 4e-6);
  EXPECT_LT(a.com, 4e-6);
  EXPECT_LT(b.p, a.p / 3);
  EXPECT_LT(b.com, a.com / 3);
  // And the inverse dynamics inverts the forward dynamics at a floating pose.
  std::mt19937 rng(5);
  const Eigen::VectorXd acc = random_vector(8, rng);
  Eigen::VectorXd tau(8), back(8);
  rnea(m, d, q, v, acc, tau);
  forward_dynamics(m, d, q, v, tau, back);
  EXPECT_LT((back - acc).norm(), 1e-10);
}

}  // namespace
}  // namespace klimt
