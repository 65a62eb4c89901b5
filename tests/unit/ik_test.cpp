// Inverse kinematics: round trips on every shared robot, unreachable targets, singular targets,
// coupled joints, redundancy, several targets at once.
#include <gtest/gtest.h>

#include <random>

#include "klimt/ik.hpp"
#include "klimt/io.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

struct Case {
  std::string name, path;
  std::vector<std::string> frames;  ///< several: solved together, position only
};

Model load_quiet(const std::string& path) {
  set_warning_handler([](const std::string&) {});
  Model m = compile(load_robot(path));
  set_warning_handler({});
  return m;
}

Eigen::VectorXd random_q(const IkSolver& s, const Model& m, std::mt19937& rng) {
  Eigen::VectorXd q = m.q_initial;
  for (int ji : m.independent) {
    const JointInfo& j = m.joints[ji];
    if (j.nq != 1) continue;
    const double lo = std::isfinite(s.lower()[j.iq]) ? s.lower()[j.iq] : -M_PI;
    const double hi = std::isfinite(s.upper()[j.iq]) ? s.upper()[j.iq] : M_PI;
    q[j.iq] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

void expect_inside_limits(const Model& m, const Data& d) {
  for (const JointInfo& j : m.joints) {
    const double v = d.q_all[j.iq_all];
    if (j.nq != 1) continue;
    EXPECT_GE(v, j.lower - 1e-12) << j.name;
    EXPECT_LE(v, j.upper + 1e-12) << j.name;
  }
}

TEST(Ik, RoundTripsOnEverySharedRobot) {
  const std::vector<Case> cases = {
      {"ur5", test::robot_path("ur5/ur_description/urdf/ur5.urdf"), {"tool0"}},
      {"panda", test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"), {"panda_link8"}},
      {"iiwa", test::robot_path("kuka_iiwa_bullet/kuka_iiwa/model.urdf"), {"lbr_iiwa_link_7"}},
      {"irb120", test::robot_path("abb_irb120/abb_irb120_support/urdf/irb120_3_58.urdf"), {"tool0"}},
      {"robotiq", test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"),
       {"left_inner_finger_pad"}},
      {"allegro", test::robot_path("allegro_right/example-robot-data/robots/allegro_hand_description/urdf/allegro_right_hand.urdf"),
       {"link_3.0_tip", "link_7.0_tip", "link_11.0_tip", "link_15.0_tip"}},
      {"minitaur", test::robot_path("minitaur/quadruped/minitaur.urdf"), {"lower_leg_front_rightR_link", "lower_leg_back_leftL_link"}},
      {"puma560", test::source_path("assets/robots/puma560.yaml"), {"tool0"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Model m = load_quiet(c.path);
    IkSolver solver(m);
    Data d(m), check(m);
    std::mt19937 rng(17);
    int solved = 0;
    const int trials = 40;
    for (int t = 0; t < trials; ++t) {
      fk(m, d, random_q(solver, m, rng));
      std::vector<IkTarget> targets;
      for (const std::string& name : c.frames) {
        IkTarget target;
        target.frame = find_frame(m, name);
        ASSERT_TRUE(target.frame.valid()) << name;
        target.X_WT = frame_pose(d, target.frame);
        target.position_only = c.frames.size() > 1 || c.name == "robotiq";  // hands: fingertip positions
        targets.push_back(target);
      }
      // Bounded by restarts, not by time, so that slow (sanitizer) builds see the same search.
      IkOptions opt;
      opt.time_budget = 60;
      opt.max_restarts = 200;
      const IkResult r = solver.solve(targets, m.q_initial, opt);
      // Whatever the outcome: inside the limits, and the errors reported are the true ones.
      fk(m, check, r.q);
      expect_inside_limits(m, check);
      double pos = 0;
      for (const IkTarget& target : targets)
        pos = std::max(pos, (frame_pose(check, target.frame).translation() - target.X_WT.translation()).norm());
      EXPECT_NEAR(pos, r.pos_error, 1e-12);
      if (r.success) {
        ++solved;
        EXPECT_LE(r.pos_error, opt.tolerance_position);
        EXPECT_LE(r.rot_error, opt.tolerance_orientation);
      }
    }
    EXPECT_GE(solved, trials - 1) << c.name;
  }
}

const std::string kUr5 = test::robot_path("ur5/ur_description/urdf/ur5.urdf");

TEST(Ik, UnreachableTargetGivesTheBestApproximationAndAReason) {
  const Model m = load_quiet(kUr5);
  IkSolver solver(m);
  IkTarget t;
  t.frame = find_frame(m, "tool0");
  t.X_WT.translation() = Eigen::Vector3d(3, 0, 0.5);  // UR5 reach is 0.85 m
  IkOptions opt;
  opt.time_budget = 0.02;
  const IkResult r = solver.solve({t}, m.q_initial, opt);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.reason.empty());
  EXPECT_NEAR(r.pos_error, 3 - 0.95, 0.15);  // stretched towards it
  EXPECT_LT(r.time_us, 1e5);
  Data d(m);
  fk(m, d, r.q);
  expect_inside_limits(m, d);
}

TEST(Ik, TargetsAtSingularities) {
  const Model m = load_quiet(kUr5);
  IkSolver solver(m);
  Data d(m);
  const FrameId tool = find_frame(m, "tool0");
  // Wrist aligned (q5 = 0: axes 4 and 6 parallel) and arm stretched (elbow straight).
  for (const Eigen::VectorXd& q : {(Eigen::VectorXd(6) << 0.3, -1.0, 1.2, 0.4, 0.0, 0.5).finished(),
                                   (Eigen::VectorXd(6) << -0.5, -0.7, 0.0, 0.3, 1.0, -0.2).finished()}) {
    fk(m, d, q);
    IkTarget t;
    t.frame = tool;
    t.X_WT = frame_pose(d, tool);
    IkOptions opt;
    opt.time_budget = 60;
    opt.max_restarts = 200;
    const IkResult r = solver.solve({t}, m.q_initial, opt);
    EXPECT_TRUE(r.success) << r.reason << " pos " << r.pos_error << " rot " << r.rot_error;
  }
}

TEST(Ik, CoupledJointsNeverBreakTheirCoupling) {
  const Model m = load_quiet(
      test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"));
  IkSolver solver(m);
  Data d(m);
  const FrameId pad = find_frame(m, "right_inner_finger_pad");
  fk(m, d, Eigen::VectorXd::Constant(1, 0.5));
  IkTarget t;
  t.frame = pad;
  t.X_WT = frame_pose(d, pad);
  const IkResult r = solver.solve({t}, Eigen::VectorXd::Zero(1));
  ASSERT_TRUE(r.success) << r.reason;
  EXPECT_NEAR(r.q[0], 0.5, 1e-5);
  fk(m, d, r.q);
  for (const Coupling& c : m.couplings)
    EXPECT_NEAR(d.q_all[m.joints[c.joint].iq_all], c.multiplier * r.q[0] + c.offset, 1e-15);
  expect_inside_limits(m, d);
}

TEST(Ik, NullSpaceKeepsARedundantArmNearTheSeed) {
  const Model m = load_quiet(test::robot_path("kuka_iiwa_bullet/kuka_iiwa/model.urdf"));
  IkSolver solver(m);
  Data d(m);
  const FrameId tip = find_frame(m, "lbr_iiwa_link_7");
  std::mt19937 rng(5);
  double dist_none = 0, dist_seed = 0;
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd seed = random_q(solver, m, rng);
    Eigen::VectorXd goal = seed;
    for (int i = 0; i < 7; ++i) goal[i] += 0.3 * std::uniform_real_distribution<double>(-1, 1)(rng);
    goal = goal.cwiseMax(solver.lower()).cwiseMin(solver.upper());
    fk(m, d, goal);
    IkTarget t;
    t.frame = tip;
    t.X_WT = frame_pose(d, tip);
    IkOptions opt;
    opt.max_restarts = 0;
    const IkResult a = solver.solve({t}, seed, opt);
    opt.null_space = NullSpace::Seed;
    const IkResult b = solver.solve({t}, seed, opt);
    if (!a.success || !b.success) continue;
    dist_none += (a.q - seed).norm();
    dist_seed += (b.q - seed).norm();
  }
  EXPECT_LT(dist_seed, dist_none);
}

TEST(Ik, TolerancesAreSettable) {
  const Model m = load_quiet(kUr5);
  IkSolver solver(m);
  Data d(m);
  fk(m, d, (Eigen::VectorXd(6) << 0.1, -1.2, 1.0, -0.5, 0.7, 0.2).finished());
  IkTarget t;
  t.frame = find_frame(m, "tool0");
  t.X_WT = frame_pose(d, t.frame);
  IkOptions loose;
  loose.tolerance_position = 1e-2;
  loose.tolerance_orientation = 1e-1;
  IkOptions tight;
  tight.tolerance_position = 1e-10;
  tight.tolerance_orientation = 1e-10;
  const IkResult a = solver.solve({t}, m.q_initial, loose), b = solver.solve({t}, m.q_initial, tight);
  ASSERT_TRUE(a.success && b.success);
  EXPECT_LE(b.pos_error, 1e-10);
  EXPECT_LT(a.iterations, b.iterations);
}

}  // namespace
}  // namespace klimt
