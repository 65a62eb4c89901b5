// Checked entry points: a vector of the wrong size, an invalid FrameId, an index out of range or
// a Data of another model throw klimt::Error naming the function, the argument and both sizes;
// the checked name lookups suggest the nearest names; classes that keep a reference to a Model
// refuse a temporary one.
#include <gtest/gtest.h>

#include <type_traits>

#include "klimt/dynamics.hpp"
#include "klimt/ik.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/trajectory.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

// IkSolver keeps a reference to its Model: `IkSolver s(compile(c));` would dangle, so it does
// not compile.
static_assert(std::is_constructible_v<IkSolver, const Model&>);
static_assert(std::is_constructible_v<IkSolver, Model&>);
static_assert(!std::is_constructible_v<IkSolver, Model&&>);
static_assert(!std::is_constructible_v<IkSolver, Model>);
static_assert(!std::is_constructible_v<IkSolver, const Model&&>);

Model load_quiet(const std::string& path) {
  set_warning_handler([](const std::string&) {});
  Model m = compile(load_robot(path));
  set_warning_handler({});
  return m;
}

Model panda() {
  return load_quiet(test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf"));
}

Model robotiq() {
  return load_quiet(
      test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"));
}

// A model with a floating joint and one revolute joint: nq = 8, nv = 7.
Model floating() {
  return compile(read_yaml_robot(R"(
name: f
links:
  - {name: b, joint: {type: floating}, successors: [{name: c}], inertial: {mass: 1, inertia: [1, 1, 1, 0, 0, 0]}}
  - {name: c, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 1, inertia: [1, 1, 1, 0, 0, 0]}}
bases: [{name: b}]
)",
                                 "f.yaml"));
}

std::string name_of(const Model& m) { return "the model '" + m.name + "'"; }

class Checks : public test::Fixture {};

TEST_F(Checks, ForwardKinematicsNamesTheArgumentAndBothSizes) {
  const Model m = panda();  // 7 arm joints and a finger that the other finger follows
  ASSERT_EQ(m.nq, 8);
  ASSERT_EQ(m.nq_all, 9);
  Data d(m);
  const Eigen::VectorXd q7 = Eigen::VectorXd::Zero(7), q9 = Eigen::VectorXd::Zero(9);
  test::expect_error([&] { fk(m, d, q7); }, {"fk: q has 7 entries, the model 'panda' has nq = 8"});
  test::expect_error([&] { fk(m, d, q9); }, {"fk: q has 9 entries", "nq = 8"});
  test::expect_error([&] { expand_dependent(m, d, q7); }, {"expand_dependent: q has 7 entries", "nq = 8"});
  // A Data made for another model.
  const Model g = robotiq();
  Data other(g);
  test::expect_error([&] { fk(m, other, m.q_initial); }, {"fk", "Data was made for another model", "Data(model)"});
  test::expect_error([&] { fk_from_all(m, other); }, {"fk_from_all", "another model"});
  test::expect_error([&] { coupling_jacobian(m, other); }, {"coupling_jacobian", "another model"});
  // The right sizes still work.
  fk(m, d, m.q_initial);
  fk_from_all(m, d);
}

TEST_F(Checks, DependentJointsExpandOnlyFromTheIndependentCoordinates) {
  const Model m = robotiq();
  ASSERT_EQ(m.nq, 1);
  ASSERT_GT(m.nq_all, 1);
  Data d(m);
  // All coordinates are not the independent ones.
  const Eigen::VectorXd all = Eigen::VectorXd::Zero(m.nq_all);
  test::expect_error([&] { expand_dependent(m, d, all); },
                     {"expand_dependent: q has " + std::to_string(m.nq_all) + " entries", "nq = 1"});
  test::expect_error([&] { evaluate_coupling(m, d, static_cast<int>(m.couplings.size())); },
                     {"evaluate_coupling", "coupling " + std::to_string(m.couplings.size()) + " does not exist"});
  test::expect_error([&] { evaluate_coupling(m, d, -1); }, {"coupling -1 does not exist"});
}

TEST_F(Checks, JacobiansCheckTheirFrameAndSizes) {
  const Model m = panda();
  Data d(m);
  fk(m, d, m.q_initial);
  const FrameId tip = require_frame(m, "panda_link8");
  Eigen::Matrix<double, 6, Eigen::Dynamic> J7(6, 7), J(6, m.nv), J_all(6, m.nv_all);
  test::expect_error([&] { jacobian(m, d, tip, Expressed::World, J7); },
                     {"jacobian: J has 7 columns, " + name_of(m) + " has nv = 8"});
  test::expect_error([&] { jacobian(m, d, tip, Expressed::World, J_all); }, {"jacobian: J has 9 columns", "nv = 8"});
  test::expect_error([&] { jacobian_all(m, d, tip, Expressed::World, J); },
                     {"jacobian_all: J has 8 columns", "nv_all = 9"});
  test::expect_error([&] { frame_velocity(m, d, tip, Expressed::World, Eigen::VectorXd::Zero(9)); },
                     {"frame_velocity: v has 9 entries", "nv = 8"});
  // An invalid FrameId (a name find_frame did not find) must not index -1.
  const FrameId none = find_frame(m, "nowhere");
  ASSERT_FALSE(none.valid());
  test::expect_error([&] { jacobian(m, d, none, Expressed::World, J); }, {"jacobian", "the frame is invalid"});
  test::expect_error([&] { jacobian_all(m, d, none, Expressed::Local, J_all); },
                     {"jacobian_all", "the frame is invalid"});
  test::expect_error([&] { frame_velocity(m, d, none, Expressed::World, Eigen::VectorXd::Zero(8)); },
                     {"frame_velocity", "the frame is invalid"});
  test::expect_error([&] { frame_pose(d, none); }, {"frame_pose", "the frame is invalid"});
  // A FrameId of another model, out of this one's range.
  const FrameId far{static_cast<int>(m.bodies.size()), -1};
  test::expect_error([&] { jacobian(m, d, far, Expressed::World, J); },
                     {"jacobian: frame names body " + std::to_string(m.bodies.size()), "bodies"});
  test::expect_error([&] { frame_pose(d, far); }, {"frame_pose", "body " + std::to_string(m.bodies.size())});
  const FrameId far_ee{-1, static_cast<int>(m.frames.size())};
  test::expect_error([&] { jacobian(m, d, far_ee, Expressed::World, J); }, {"jacobian: frame names end effector"});
  test::expect_error([&] { loop_closure_residual(m, d, 0); }, {"loop_closure_residual", "closure 0 does not exist"});
  // The right sizes still work.
  jacobian(m, d, tip, Expressed::World, J);
  jacobian_all(m, d, tip, Expressed::World, J_all);
  frame_velocity(m, d, tip, Expressed::World, Eigen::VectorXd::Zero(8));
}

TEST_F(Checks, DynamicsNameTheArgumentAndBothSizes) {
  const Model m = panda();
  Data d(m);
  const Eigen::VectorXd q = m.q_initial, z8 = Eigen::VectorXd::Zero(8), z7 = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd tau(8), tau7(7), a(8);
  Eigen::MatrixXd M(8, 8), M7(7, 8);
  const std::string has8 = name_of(m) + " has nv = 8";
  test::expect_error([&] { rnea(m, d, z7, z8, z8, tau); }, {"rnea: q has 7 entries, " + name_of(m) + " has nq = 8"});
  test::expect_error([&] { rnea(m, d, q, z7, z8, tau); }, {"rnea: v has 7 entries, " + has8});
  test::expect_error([&] { rnea(m, d, q, z8, z7, tau); }, {"rnea: a has 7 entries, " + has8});
  test::expect_error([&] { rnea(m, d, q, z8, z8, tau7); }, {"rnea: tau has 7 entries, " + has8});
  test::expect_error([&] { crba(m, d, z7, M); }, {"crba: q has 7 entries", "nq = 8"});
  test::expect_error([&] { crba(m, d, q, M7); }, {"crba: M is 7 x 8, " + name_of(m) + " needs 8 x 8 (nv = 8)"});
  test::expect_error([&] { nonlinear_effects(m, d, z7, z8, tau); }, {"nonlinear_effects: q has 7 entries"});
  test::expect_error([&] { nonlinear_effects(m, d, q, z7, tau); }, {"nonlinear_effects: v has 7 entries", has8});
  test::expect_error([&] { nonlinear_effects(m, d, q, z8, tau7); }, {"nonlinear_effects: h has 7 entries", has8});
  test::expect_error([&] { forward_dynamics(m, d, z7, z8, z8, a); }, {"forward_dynamics: q has 7 entries"});
  test::expect_error([&] { forward_dynamics(m, d, q, z7, z8, a); }, {"forward_dynamics: v has 7 entries", has8});
  test::expect_error([&] { forward_dynamics(m, d, q, z8, z7, a); }, {"forward_dynamics: tau has 7 entries", has8});
  test::expect_error([&] { forward_dynamics(m, d, q, z8, z8, tau7); }, {"forward_dynamics: a has 7 entries", has8});
  const Model g = robotiq();
  Data other(g);
  test::expect_error([&] { rnea(m, other, q, z8, z8, tau); }, {"rnea", "another model"});
  // The right sizes still work.
  rnea(m, d, q, z8, z8, tau);
  crba(m, d, q, M);
  forward_dynamics(m, d, q, z8, tau, a);
}

TEST_F(Checks, FloatingJointsCountSevenPositionsAndSixVelocities) {
  const Model m = floating();
  ASSERT_EQ(m.nq, 8);
  ASSERT_EQ(m.nv, 7);
  Data d(m);
  // Eight velocities where there are seven: the size check comes before the floating joint's.
  Eigen::VectorXd tau(7);
  test::expect_error([&] { rnea(m, d, m.q_initial, Eigen::VectorXd::Zero(8), Eigen::VectorXd::Zero(7), tau); },
                     {"rnea: v has 8 entries", "nv = 7"});
  test::expect_error([&] { fk(m, d, Eigen::VectorXd::Zero(7)); }, {"fk: q has 7 entries", "nq = 8"});
}

TEST_F(Checks, RequireLookupsSuggestTheNearestNames) {
  const Model m = compile(mount(load_robot(test::source_path("assets/paper/m2.yaml")), "RTCP",
                                load_robot(test::source_path("assets/paper/m1.yaml"))));
  ASSERT_GE(m.frame_index("VTCP"), 0);
  EXPECT_EQ(require_frame(m, "VTCP").frame, m.frame_index("VTCP"));
  test::expect_error([&] { require_frame(m, "VTPC"); }, {"no link or end effector named 'VTPC'", "nearest: ", "VTCP"});
  test::expect_error([&] { require_frame(m, "VTPC", "scene.yaml:3"); }, {"scene.yaml:3: no link or end effector"});
  const std::string link = m.bodies.back().name;
  EXPECT_EQ(require_body(m, link), static_cast<int>(m.bodies.size()) - 1);
  std::string typo = link;
  typo.back() = typo.back() == 'x' ? 'y' : 'x';
  test::expect_error([&] { require_body(m, typo); }, {"no link named '" + typo + "'", link});
  const std::string joint = m.joints.front().name;
  EXPECT_EQ(require_joint(m, joint), 0);
  test::expect_error([&] { require_joint(m, joint + "_"); }, {"no joint named '" + joint + "_'", joint});
}

TEST_F(Checks, RequireCoordinateRefusesDependentAndFloatingJoints) {
  const Model g = robotiq();
  const JointInfo& dependent = g.joints[g.couplings.front().joint];
  test::expect_error([&] { require_coordinate(g, dependent.name); }, {"'" + dependent.name + "'", "depends on others"});
  EXPECT_EQ(require_coordinate(g, g.joints[g.independent.front()].name), 0);
  const Model f = floating();
  test::expect_error([&] { require_coordinate(f, "b"); }, {"'b'", "floating"});
  EXPECT_EQ(require_coordinate(f, "c"), 7);
  test::expect_error([&] { require_coordinate(f, "d"); }, {"no joint named 'd'"});
}

TEST_F(Checks, IkRefusesASeedOfTheWrongSize) {
  const Model m = panda();
  IkSolver solver(m);
  IkTarget t;
  t.frame = require_frame(m, "panda_link8");
  test::expect_error([&] { solver.solve({t}, Eigen::VectorXd::Zero(7)); },
                     {"IkSolver::solve: seed has 7 entries, " + name_of(m) + " has nq = 8"});
  // An empty seed is no longer read as "start from q_initial".
  test::expect_error([&] { solver.solve({t}, Eigen::VectorXd()); }, {"seed has 0 entries"});
  IkTarget bad;
  test::expect_error([&] { solver.solve({t, bad}, m.q_initial); }, {"IkSolver::solve", "the frame is invalid"});
}

TEST_F(Checks, IkStatusSaysWhetherAndWhyNot) {
  const Model m = panda();
  IkSolver solver(m);
  Data d(m);
  const FrameId tip = require_frame(m, "panda_link8");
  Eigen::VectorXd goal = m.q_initial;
  goal << 0.3, -0.4, 0.2, -2.0, 0.1, 1.6, 0.5, 0.02;
  fk(m, d, goal);
  IkTarget t;
  t.frame = tip;
  t.X_WT = frame_pose(d, tip);
  IkOptions opt;
  opt.time_budget = 1;
  const IkResult ok = solver.solve({t}, m.q_initial, opt);
  ASSERT_TRUE(ok.success) << ok.reason;
  EXPECT_EQ(ok.status, IkStatus::Solved);
  EXPECT_TRUE(ok.reason.empty());
  EXPECT_STREQ(to_string(ok.status), "solved");
  // Ten metres away: out of reach, whatever the budget.
  t.X_WT.translation() = Eigen::Vector3d(10, 0, 0);
  opt.max_restarts = 3;
  const IkResult far = solver.solve({t}, m.q_initial, opt);
  EXPECT_FALSE(far.success);
  EXPECT_NE(far.status, IkStatus::Solved);
  EXPECT_EQ(far.status, IkStatus::IterationLimit) << far.reason;
  EXPECT_NE(far.reason.find("out of reach"), std::string::npos) << far.reason;
  // No time at all: the budget is spent before the tolerance is reached.
  opt.time_budget = 0;
  opt.max_restarts = 1000;
  const IkResult hurried = solver.solve({t}, m.q_initial, opt);
  EXPECT_EQ(hurried.status, IkStatus::OutOfTime) << hurried.reason;
  EXPECT_STREQ(to_string(hurried.status), "out-of-time");
}

TEST_F(Checks, PlanNamesAnUnknownFrameAndAStartOfTheWrongSize) {
  const Model m = panda();
  PlanOptions o;
  o.frame = "panda_lnk8";
  test::expect_error([&] { plan(m, {}, m.q_initial, o); },
                     {"plan: no link or end effector named 'panda_lnk8'", "nearest: panda_link8"});
  test::expect_error([&] { plan(m, {}, Eigen::VectorXd::Zero(7)); },
                     {"plan: start configuration has 7 values, the model 'panda' has nq = 8"});
}

TEST_F(Checks, PayloadNamesAnUnknownFrameAndItsNearestNames) {
  Model m = panda();
  Payload p;
  p.mass = 1;
  test::expect_error([&] { add_payload(m, "panda_hnd", p); },
                     {"payload", "no link or end effector named 'panda_hnd'", "panda_hand"});
}

TEST_F(Checks, TrajectorySamplesIntoVectorsOfItsSize) {
  const Model m = panda();
  const Trajectory tr = plan(m, {}, m.q_initial);
  Eigen::VectorXd q(8), v(8), a(8), q7(7);
  tr.sample(0, q, v, a);
  test::expect_error([&] { tr.sample(0, q7, v, a); }, {"Trajectory::sample: q has 7 entries, the trajectory has 8"});
  test::expect_error([&] { tr.sample(0, q, q7, a); }, {"Trajectory::sample: v has 7 entries"});
  test::expect_error([&] { tr.sample(0, q, v, q7); }, {"Trajectory::sample: a has 7 entries"});
}

}  // namespace
}  // namespace klimt
