// Dynamics: closed-form pendulum and coupled fingers, and the algorithms against each other
// (tau = M a + h, forward dynamics as the inverse of RNEA) on real robots.
#include <gtest/gtest.h>

#include <random>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

Model quiet(const std::string& path) {
  set_warning_handler([](const std::string&) {});
  Model m = compile(load_robot(path));
  set_warning_handler({});
  return m;
}

TEST(Dynamics, PendulumMatchesClosedForm) {
  // A body of 2 kg whose centre of mass is 0.5 m out along x, turning about +y; Iyy about the
  // com 0.01. Height of the com: -l sin q, so tau = (m l^2 + Iyy) qdd - m g l cos q.
  const Model m = compile(read_yaml_robot(R"(
name: pendulum
links:
  - {name: arm, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 2, com: [0.5, 0, 0], inertia: [0.02, 0.01, 0.02, 0, 0, 0]}}
bases: [{name: arm, origin: {xyz: [0, 0, 1]}}]
)", "pendulum.yaml"));
  Data d(m);
  const double mass = 2, l = 0.5, Iyy = 0.01, g = 9.80665;
  Eigen::VectorXd tau(1), M(1, 1);
  for (double q : {0.0, 0.4, -1.2, 2.5})
    for (double qd : {0.0, 1.5})
      for (double qdd : {0.0, -3.0}) {
        rnea(m, d, Eigen::VectorXd::Constant(1, q), Eigen::VectorXd::Constant(1, qd), Eigen::VectorXd::Constant(1, qdd), tau);
        EXPECT_NEAR(tau[0], (mass * l * l + Iyy) * qdd - mass * g * l * std::cos(q), 1e-12) << q << " " << qd << " " << qdd;
      }
  Eigen::MatrixXd Mm(1, 1);
  crba(m, d, Eigen::VectorXd::Constant(1, 0.3), Mm);
  EXPECT_NEAR(Mm(0, 0), mass * l * l + Iyy, 1e-14);
}

TEST(Dynamics, APayloadAtTheTipAddsItsStaticTorque) {
  // The pendulum of PendulumMatchesClosedForm with 1.5 kg at 1.0 m along x (an end effector),
  // held horizontally: tau = -(2 * 0.5 + 1.5 * 1.0) g; picking it up and putting it down again
  // leaves the model as it was.
  Model m = compile(read_yaml_robot(R"(
name: pendulum
links:
  - {name: arm, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 2, com: [0.5, 0, 0], inertia: [0.02, 0.01, 0.02, 0, 0, 0]},
     successors: [{name: tool, origin: {xyz: [1, 0, 0]}}]}
end_effectors: [{name: tool, kind: RTCP}]
bases: [{name: arm, origin: {xyz: [0, 0, 1]}}]
)", "pendulum.yaml"));
  const Model unloaded = m;
  Payload p;
  p.mass = 1.5;
  p.inertia = Eigen::Vector3d(0.001, 0.002, 0.003).asDiagonal();
  add_payload(m, "tool", p);
  Data d(m);
  Eigen::VectorXd tau(1);
  rnea(m, d, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1), tau);
  EXPECT_NEAR(tau[0], -(2 * 0.5 + 1.5 * 1.0) * 9.80665, 1e-9);
  // The inertia about the axis: 0.01 + 2 * 0.25 (arm) + 0.002 + 1.5 * 1 (payload).
  Eigen::MatrixXd M(1, 1);
  crba(m, d, Eigen::VectorXd::Zero(1), M);
  EXPECT_NEAR(M(0, 0), 0.01 + 0.5 + 0.002 + 1.5, 1e-12);
  p.mass = -1.5;
  p.inertia = -p.inertia;
  add_payload(m, "tool", p);
  EXPECT_NEAR(m.bodies[0].mass, unloaded.bodies[0].mass, 1e-12);
  EXPECT_LT((m.bodies[0].com - unloaded.bodies[0].com).norm(), 1e-12);
  EXPECT_LT((m.bodies[0].inertia - unloaded.bodies[0].inertia).norm(), 1e-12);
  test::expect_error([&] { add_payload(m, "nowhere", p); }, {"payload", "nowhere"});
}

TEST(Dynamics, CoupledFingersAddTheirMasses) {
  // M1 on M2: left = -right, both fingers slide along y (0.05 kg each): moving the independent
  // finger moves both, so its effective mass is 0.1 kg.
  const Model m = compile(mount(load_robot(test::source_path("assets/paper/m2.yaml")), "RTCP",
                                load_robot(test::source_path("assets/paper/m1.yaml"))));
  Data d(m);
  Eigen::VectorXd tau(2);
  rnea(m, d, Eigen::Vector2d(0, 0.02), Eigen::Vector2d::Zero(), Eigen::Vector2d(0, 2.0), tau, Eigen::Vector3d::Zero());
  EXPECT_NEAR(tau[1], 0.1 * 2.0, 1e-14);
  Eigen::MatrixXd M(2, 2);
  crba(m, d, Eigen::Vector2d(0, 0.02), M);
  EXPECT_NEAR(M(1, 1), 0.1, 1e-14);
}

TEST(Dynamics, AlgorithmsAgreeOnRealRobots) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const std::string& path :
       {test::robot_path("ur5/ur_description/urdf/ur5.urdf"),
        test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"),
        test::robot_path("kuka_iiwa_bullet/kuka_iiwa/model.urdf"),
        test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"),
        test::source_path("assets/robots/puma560.yaml"), test::source_path("assets/robots/industrial6.yaml")}) {
    SCOPED_TRACE(path);
    const Model m = quiet(path);
    Data d(m);
    const int n = m.nv;
    Eigen::VectorXd tau(n), h(n), a2(n);
    Eigen::MatrixXd M(n, n);
    for (int t = 0; t < 10; ++t) {
      const Eigen::VectorXd q = Eigen::VectorXd::NullaryExpr(n, [&] { return u(rng); });
      const Eigen::VectorXd v = Eigen::VectorXd::NullaryExpr(n, [&] { return 2 * u(rng); });
      const Eigen::VectorXd a = Eigen::VectorXd::NullaryExpr(n, [&] { return 3 * u(rng); });
      rnea(m, d, q, v, a, tau);
      crba(m, d, q, M);
      nonlinear_effects(m, d, q, v, h);
      EXPECT_LT((tau - (M * a + h)).cwiseAbs().maxCoeff(), 1e-9 * (1 + tau.cwiseAbs().maxCoeff()));
      EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_GT(M.llt().matrixLLT().diagonal().minCoeff(), 0);  // positive definite
      forward_dynamics(m, d, q, v, tau, a2);
      EXPECT_LT((a2 - a).cwiseAbs().maxCoeff(), 1e-7 * (1 + a.cwiseAbs().maxCoeff()));
    }
  }
}

TEST(Dynamics, EnergyBalance) {
  // d/dt of kinetic energy = v' (tau - g) with gravity split out: check v' (M a + h_nograv) against
  // the finite difference of 1/2 v' M v along a short trajectory q + v t + a t^2 / 2.
  const Model m = quiet(test::robot_path("ur5/ur_description/urdf/ur5.urdf"));
  Data d(m);
  const Eigen::VectorXd q = (Eigen::VectorXd(6) << 0.3, -1.0, 1.2, 0.2, -0.4, 0.9).finished();
  const Eigen::VectorXd v = (Eigen::VectorXd(6) << 0.5, -0.3, 0.8, 1.0, -0.7, 0.4).finished();
  const Eigen::VectorXd a = (Eigen::VectorXd(6) << -0.2, 0.6, 0.1, -1.0, 0.3, 0.5).finished();
  Eigen::VectorXd tau(6);
  rnea(m, d, q, v, a, tau, Eigen::Vector3d::Zero());
  const double power = v.dot(tau);
  auto kinetic = [&](double t) {
    Eigen::MatrixXd M(6, 6);
    crba(m, d, q + v * t + 0.5 * a * t * t, M);
    const Eigen::VectorXd vt = v + a * t;
    return 0.5 * vt.dot(M * vt);
  };
  const double h = 1e-5;
  EXPECT_NEAR(power, (kinetic(h) - kinetic(-h)) / (2 * h), 1e-6);
}

}  // namespace
}  // namespace klimt
