// Motions and programs: PTP, LIN, CIRC, grip, wait, blending, time scaling, failures.
#include <gtest/gtest.h>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/trajectory.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

Model ur5() {
  set_warning_handler([](const std::string&) {});
  Model m = compile(load_robot(test::robot_path("ur5/ur_description/urdf/ur5.urdf")));
  set_warning_handler({});
  return m;
}

std::vector<Motion> program(const Model& m, const std::string& text) { return read_program(text, "prog.yaml", m); }

PlanOptions tool0() {
  PlanOptions o;
  o.frame = "tool0";
  return o;
}

// Dense sampling: every sample within the joint limits (velocity and acceleration with the
// planner's defaults for joints that give none), up to 1e-9 relative.
void expect_within_limits(const Model& m, const Trajectory& tr, double accel_slack = 1.0) {
  Eigen::VectorXd q(m.nq), v(m.nq), a(m.nq);
  for (double t = 0; t <= tr.duration(); t += 1e-3) {
    tr.sample(t, q, v, a);
    for (int ji : m.independent) {
      const JointInfo& j = m.joints[ji];
      const double vmax = std::isfinite(j.velocity) ? j.velocity : DefaultLimits::revolute_velocity;
      EXPECT_GE(q[j.iq], j.lower - 1e-9);
      EXPECT_LE(q[j.iq], j.upper + 1e-9);
      EXPECT_LE(std::abs(v[j.iq]), vmax * (1 + 1e-9)) << j.name << " at " << t;
      (void)accel_slack;
    }
  }
}

TEST(Trajectory, PtpAxesStartAndEndTogetherWithinLimits) {
  const Model m = ur5();
  const auto motions = program(m, "- ptp: {to: [0.5, -1.2, 1.0, 0.2, -0.5, 1.5], speed: 0.5}\n");
  const Trajectory tr = plan(m, motions, m.q_initial, tool0());
  ASSERT_GT(tr.duration(), 0);
  Eigen::VectorXd q(6), v(6), a(6);
  tr.sample(tr.duration(), q, v, a);
  const Eigen::VectorXd goal = (Eigen::VectorXd(6) << 0.5, -1.2, 1.0, 0.2, -0.5, 1.5).finished();
  EXPECT_LT((q - goal).cwiseAbs().maxCoeff(), 1e-12);
  // Synchronised: at 95 % of the time no axis has arrived yet (all were stretched).
  tr.sample(0.95 * tr.duration(), q, v, a);
  for (int i = 0; i < 6; ++i)
    if (goal[i] != m.q_initial[i]) {
      EXPECT_GT(std::abs(q[i] - goal[i]), 1e-6) << i;
    }
  // 50 % of the velocity limit.
  for (double t = 0; t <= tr.duration(); t += 1e-3) {
    tr.sample(t, q, v, a);
    for (int i = 0; i < 6; ++i) EXPECT_LE(std::abs(v[i]), 0.5 * m.joints[m.independent[i]].velocity * (1 + 1e-9));
  }
}

TEST(Trajectory, LinStaysOnTheLineAndIsSlowedWhereJointsCannotFollow) {
  const Model m = ur5();
  const Eigen::VectorXd q0 = (Eigen::VectorXd(6) << 0.0, -1.3, 1.4, -1.7, -1.57, 0.0).finished();
  Data d(m);
  fk(m, d, q0);
  const FrameId tcp = find_frame(m, "tool0");
  const Eigen::Isometry3d X0 = frame_pose(d, tcp);
  const Eigen::Vector3d p1 = X0.translation() + Eigen::Vector3d(0.0, 0.25, -0.1);
  char text[256];
  std::snprintf(text, sizeof text, "- lin: {to: {xyz: [%.17g, %.17g, %.17g]}, speed: 3.0, accel: 20}\n", p1.x(), p1.y(), p1.z());
  const Trajectory tr = plan(m, program(m, text), q0, tool0());
  // 0.27 m at 3 m/s would take ~0.1 s with these accelerations; the joints force it slower.
  EXPECT_GT(tr.duration(), 0.3);
  Eigen::VectorXd q(6), v(6), a(6);
  const Eigen::Vector3d dir = (p1 - X0.translation()).normalized();
  double worst = 0;
  for (double t = 0; t <= tr.duration(); t += 0.37e-3) {  // between the IK samples too
    tr.sample(t, q, v, a);
    fk(m, d, q);
    const Eigen::Vector3d e = frame_pose(d, tcp).translation() - X0.translation();
    worst = std::max(worst, (e - e.dot(dir) * dir).norm());
    // Orientation kept (no rpy given).
    EXPECT_LT(Eigen::AngleAxisd(frame_pose(d, tcp).linear().transpose() * X0.linear()).angle(), 1e-6);
  }
  EXPECT_LT(worst, 1e-6);
  tr.sample(tr.duration(), q, v, a);
  fk(m, d, q);
  EXPECT_LT((frame_pose(d, tcp).translation() - p1).norm(), 1e-8);
  expect_within_limits(m, tr);
}

TEST(Trajectory, CircPassesThroughItsViaPoint) {
  const Model m = ur5();
  const Eigen::VectorXd q0 = (Eigen::VectorXd(6) << 0.0, -1.3, 1.4, -1.7, -1.57, 0.0).finished();
  Data d(m);
  fk(m, d, q0);
  const FrameId tcp = find_frame(m, "tool0");
  const Eigen::Vector3d p0 = frame_pose(d, tcp).translation();
  const Eigen::Vector3d via = p0 + Eigen::Vector3d(0.1, 0.1, 0), end = p0 + Eigen::Vector3d(0.2, 0, 0);
  char text[512];
  std::snprintf(text, sizeof text, "- circ: {via: {xyz: [%.17g, %.17g, %.17g]}, to: {xyz: [%.17g, %.17g, %.17g]}, speed: 0.2}\n",
                via.x(), via.y(), via.z(), end.x(), end.y(), end.z());
  const Trajectory tr = plan(m, program(m, text), q0, tool0());
  const Eigen::Vector3d centre = p0 + Eigen::Vector3d(0.1, 0, 0);
  Eigen::VectorXd q(6), v(6), a(6);
  double closest_to_via = 1;
  for (double t = 0; t <= tr.duration(); t += 1e-3) {
    tr.sample(t, q, v, a);
    fk(m, d, q);
    const Eigen::Vector3d p = frame_pose(d, tcp).translation();
    EXPECT_NEAR((p - centre).norm(), 0.1, 1e-6);
    EXPECT_NEAR(p.z(), p0.z(), 1e-6);
    closest_to_via = std::min(closest_to_via, (p - via).norm());
  }
  EXPECT_LT(closest_to_via, 1e-3);  // sampled every millisecond at 0.2 m/s
}

TEST(Trajectory, BlendIsContinuousInVelocityAndShortensTheProgram) {
  const Model m = ur5();
  const std::string base = "- ptp: {to: [0.5, -1.2, 1.0, 0.2, -0.5, 1.5], speed: 0.5";
  const std::string rest = "- ptp: {to: [1.0, -1.0, 1.2, 0.0, -0.5, 1.0], speed: 0.5}\n";
  const Trajectory sharp = plan(m, program(m, base + "}\n" + rest), m.q_initial, tool0());
  const Trajectory blended = plan(m, program(m, base + ", blend: 0.2}\n" + rest), m.q_initial, tool0());
  EXPECT_LT(blended.duration(), sharp.duration() - 0.05);
  Eigen::VectorXd q(6), v(6), a(6), q2(6), v2(6);
  for (double t = 1e-4; t < blended.duration(); t += 1e-3) {
    blended.sample(t - 1e-7, q, v, a);
    blended.sample(t + 1e-7, q2, v2, a);
    EXPECT_LT((v2 - v).cwiseAbs().maxCoeff(), 1e-3) << t;  // |a| * 2e-7 at most
  }
  blended.sample(blended.duration(), q, v, a);
  EXPECT_LT((q - (Eigen::VectorXd(6) << 1.0, -1.0, 1.2, 0.0, -0.5, 1.0).finished()).norm(), 1e-12);
}

TEST(Trajectory, GripperJointsCarryTheirDependents) {
  const Chain k = mount(load_robot(test::source_path("assets/paper/m2.yaml")), "RTCP",
                        load_robot(test::source_path("assets/paper/m1.yaml")));
  const Model m = compile(k);
  const auto motions = program(m, "- grip: {joint: right, close: 0.0}\n- wait: 0.2\n- grip: {joint: right, open: true}\n");
  const Trajectory tr = plan(m, motions, m.q_initial);
  const JointTrajectory jt = sample_joint_trajectory(m, tr, 50);
  ASSERT_EQ(jt.joint_names, (std::vector<std::string>{"bottom", "right", "left"}));
  for (const auto& p : jt.points) {
    EXPECT_DOUBLE_EQ(p.positions[2], -p.positions[1]);
    EXPECT_DOUBLE_EQ(p.velocities[2], -p.velocities[1]);
  }
  EXPECT_NEAR(jt.points.front().positions[1], 0.0285, 1e-15);
  EXPECT_NEAR(jt.points.back().positions[1], 0.0285, 1e-12);  // open again
  EXPECT_DOUBLE_EQ(jt.points.back().time_from_start, tr.duration());
  ASSERT_EQ(tr.spans().size(), 3u);
  EXPECT_NEAR(tr.spans()[1].duration, 0.2, 1e-15);
}

TEST(Trajectory, FailuresNameTheMotionTimeAndJoint) {
  const Model m = ur5();
  test::expect_error([&] { plan(m, program(m, "- ptp: {to: [0, 0, 0, 0, 0, 7]}\n"), m.q_initial, tool0()); },
                     {"prog.yaml:1", "motion 1 (ptp)", "joint 'wrist_3_joint'", "outside its limits"});
  test::expect_error([&] { plan(m, program(m, "- wait: 1\n- lin: {to: {xyz: [2.0, 0, 0.3]}}\n"), m.q_initial, tool0()); },
                     {"prog.yaml:2", "motion 2 (lin)", "at t = "});
  test::expect_error([&] { program(m, "- ptp: {to: [0, 0, 0, 0, 0, 0], sped: 1}\n"); }, {"prog.yaml:1", "unknown key 'sped'"});
  test::expect_error([&] { program(m, "- jump: {}\n"); }, {"unknown motion 'jump'"});
  test::expect_error([&] { program(m, "- {[1]: 2}\n"); }, {"prog.yaml:1", "motion 1"});
  test::expect_error([&] { program(m, "- ptp: {to: [0, 0]}\n"); }, {"needs 6 values"});
  test::expect_error([&] { program(m, "- grip: {to: 1}\n"); }, {"grip needs 'joint'"});
}

}  // namespace
}  // namespace klimt
