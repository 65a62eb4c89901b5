// Jacobians against finite differences of fk, on every shared robot and every asset.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

std::vector<std::string> models() {
  std::vector<std::string> m = {
      test::robot_path("ur5/ur_description/urdf/ur5.urdf"),
      test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"),
      test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"),
      test::robot_path("allegro_right/example-robot-data/robots/allegro_hand_description/urdf/allegro_right_hand.urdf"),
      test::robot_path("kuka_iiwa_bullet/kuka_iiwa/model.urdf"),
      test::robot_path("abb_irb120/abb_irb120_support/urdf/irb120_3_58.urdf"),
      test::robot_path("minitaur/quadruped/minitaur.urdf")};
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::source_path("assets")))
    if (e.path().extension() == ".yaml") m.push_back(e.path().string());
  return m;
}

TEST(Jacobian, MatchesFiniteDifferencesOfFkOnEveryRobot) {
  set_warning_handler([](const std::string&) {});
  std::mt19937 rng(99);
  for (const std::string& path : models()) {
    SCOPED_TRACE(path);
    const Model m = compile(load_robot(path));
    Data d(m), dp(m), dm(m);
    Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv), Jl(6, m.nv);
    std::vector<FrameId> frames;
    for (int b = 0; b < static_cast<int>(m.bodies.size()); ++b) frames.push_back({b, -1});
    for (int f = 0; f < static_cast<int>(m.frames.size()); ++f) frames.push_back({-1, f});
    for (int trial = 0; trial < 5; ++trial) {
      Eigen::VectorXd q = test::random_configuration(m, rng);
      fk(m, d, q);
      // A closed mechanism written with explicit couplings (the library's delta) has no solution
      // at some configurations inside the limits (its dependent joints come out NaN): draw again.
      for (int tries = 0; tries < 200 && !d.q_all.allFinite(); ++tries) {
        q = test::random_configuration(m, rng);
        fk(m, d, q);
      }
      ASSERT_TRUE(d.q_all.allFinite());
      for (const FrameId& f : frames) {
        jacobian(m, d, f, Expressed::World, J);
        jacobian(m, d, f, Expressed::Local, Jl);
        const Eigen::Matrix3d R = frame_pose(d, f).linear();
        for (int k = 0; k < m.nv; ++k) {
          const double h = 1e-6;
          Eigen::VectorXd qp = q, qm = q;
          qp[k] += h;
          qm[k] -= h;
          fk(m, dp, qp);
          fk(m, dm, qm);
          const Eigen::Isometry3d &Xp = frame_pose(dp, f), &Xm = frame_pose(dm, f);
          const Eigen::Vector3d v = (Xp.translation() - Xm.translation()) / (2 * h);
          const Eigen::AngleAxisd aa(Xp.linear() * Xm.linear().transpose());
          const Eigen::Vector3d w = aa.angle() * aa.axis() / (2 * h);
          EXPECT_LT((J.col(k).head<3>() - v).norm(), 1e-6) << "frame " << f.body << "/" << f.frame << " col " << k;
          EXPECT_LT((J.col(k).tail<3>() - w).norm(), 1e-6) << "frame " << f.body << "/" << f.frame << " col " << k;
          EXPECT_LT((Jl.col(k).head<3>() - R.transpose() * J.col(k).head<3>()).norm(), 1e-12);
          EXPECT_LT((Jl.col(k).tail<3>() - R.transpose() * J.col(k).tail<3>()).norm(), 1e-12);
        }
      }
    }
  }
  set_warning_handler({});
}

TEST(Jacobian, FloatingBaseAndFrameVelocity) {
  const Model m = compile(read_yaml_robot(R"(
name: floating
links:
  - {name: body, joint: {type: floating}, successors: [{name: arm, origin: {xyz: [0.5, 0, 0]}}]}
  - {name: arm, joint: {type: revolute, axis: [0, 1, 0]}, successors: [{name: tip, origin: {xyz: [0.3, 0, 0.1]}}]}
end_effectors: [{name: tip, kind: VTCP}]
bases: [{name: body, origin: {xyz: [0, 0, 1], rpy: [0.1, 0.2, 0.3]}}]
)", "floating.yaml"));
  ASSERT_EQ(m.nv, 7);
  Data d(m), d2(m);
  Eigen::VectorXd q(8);
  q << 0.1, -0.2, 0.3, std::cos(0.2), 0, std::sin(0.2) * 0.6, std::sin(0.2) * 0.8, 0.4;
  fk(m, d, q);
  const FrameId tip = find_frame(m, "tip");
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 7);
  jacobian(m, d, tip, Expressed::World, J);
  // Velocity v integrated over a small dt by hand: the body twist, both parts in body axes
  // (configuration.hpp), so p <- p + R v dt and r <- r exp(w dt).
  Eigen::VectorXd v(7);
  v << 0.3, -0.1, 0.2, 0.5, -0.4, 0.2, 0.7;
  const double dt = 1e-7;
  const Eigen::Quaterniond r(q[3], q[4], q[5], q[6]);
  const Eigen::Vector3d w = v.segment<3>(3);
  const Eigen::Quaterniond r2 = r * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt, w.normalized()));
  Eigen::VectorXd q2 = q;
  q2.head<3>() += r.normalized() * Eigen::Vector3d(v.head<3>()) * dt;
  q2.segment<4>(3) << r2.w(), r2.x(), r2.y(), r2.z();
  q2[7] += v[6] * dt;
  fk(m, d2, q2);
  const Eigen::Vector3d v_fd = (frame_pose(d2, tip).translation() - frame_pose(d, tip).translation()) / dt;
  const Eigen::Matrix<double, 6, 1> vel = frame_velocity(m, d, tip, Expressed::World, v);
  EXPECT_LT((vel.head<3>() - v_fd).norm(), 1e-5);
  EXPECT_LT((vel - J * v).norm(), 1e-14);
}

TEST(Jacobian, DependentJointsEnterThroughTheChainRule) {
  // Robotiq 2F-85: one independent joint drives five mimics; the Jacobian has one column.
  set_warning_handler([](const std::string&) {});
  const Model m = compile(load_robot(
      test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf")));
  set_warning_handler({});
  ASSERT_EQ(m.nv, 1);
  Data d(m);
  const FrameId pad = find_frame(m, "left_inner_finger_pad");
  ASSERT_TRUE(pad.valid());
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 1);
  for (double q : {0.0, 0.3, 0.79}) {
    fk(m, d, Eigen::VectorXd::Constant(1, q));
    jacobian(m, d, pad, Expressed::World, J);
    // With correct coupling the pad translates without turning.
    EXPECT_LT(J.col(0).tail<3>().norm(), 1e-9) << "q " << q;
    EXPECT_GT(J.col(0).head<3>().norm(), 1e-3);
  }
}

}  // namespace
}  // namespace klimt
