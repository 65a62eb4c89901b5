// Hot paths do not allocate: every malloc in the process is counted while fk() and
// coupling_jacobian() run. (Not built with the sanitizers, which own malloc.)
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>

#include "klimt/dynamics.hpp"
#include "klimt/ik.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/profiles.hpp"
#include "klimt/sim.hpp"
#include "klimt/trajectory.hpp"
#include "sim/world_access.hpp"
#include "test_support.hpp"

extern "C" void* __libc_malloc(size_t size);
extern "C" void* __libc_calloc(size_t n, size_t size);
extern "C" void* __libc_realloc(void* p, size_t size);

namespace {
std::atomic<long> g_allocations{0};
}

// Every allocation, operator new and Eigen's included, goes through these.
extern "C" void* malloc(size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
extern "C" void* calloc(size_t n, size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}

namespace klimt {
namespace {

long allocations() { return g_allocations.load(); }

// Allocations during 100 calls of fk and coupling_jacobian, after one warm-up call.
long allocations_of_fk(const Model& m) {
  Data d(m);
  Eigen::VectorXd q = m.q_initial;
  fk(m, d, q);
  const long before = allocations();
  for (int i = 0; i < 100; ++i) {
    q[0] += 1e-3;
    fk(m, d, q);
    coupling_jacobian(m, d);
  }
  return allocations() - before;
}

TEST(NoAlloc, CounterSeesAllocations) {
  const long before = allocations();
  // Through a volatile pointer, so that the compiler cannot elide the allocation.
  static std::vector<double>* volatile escape = nullptr;
  escape = new std::vector<double>(100);
  delete escape;
  Eigen::VectorXd v = Eigen::VectorXd::Zero(static_cast<int>(allocations() % 7) + 50);
  EXPECT_GE(allocations() - before, 3);  // the vector object, its buffer, Eigen's buffer
  EXPECT_EQ(v.size() >= 50, true);
}

TEST(NoAlloc, FkAndCouplingJacobian) {
  set_warning_handler([](const std::string&) {});
  for (const std::string& path :
       {test::source_path("assets/robots/ur5_dh.yaml"),
        test::robot_path("robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf"),
        test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf")}) {
    SCOPED_TRACE(path);
    EXPECT_EQ(allocations_of_fk(compile(load_robot(path))), 0);
  }
  // An expression dependency (muparser) evaluates without allocating too.
  const Model m = compile(read_yaml_robot(R"(
name: expr
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}]}
  - {name: b, joint: {type: revolute}, depends: {on: [a], fn: "sin(x)*0.5 + x^2"}}
bases: [{name: a}]
)", "expr.yaml"));
  EXPECT_EQ(allocations_of_fk(m), 0);
  set_warning_handler({});
}

TEST(NoAlloc, Dynamics) {
  set_warning_handler([](const std::string&) {});
  const Model m = compile(load_robot(
      test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf")));
  set_warning_handler({});
  Data d(m);
  const Eigen::VectorXd q = m.q_initial, v = Eigen::VectorXd::Constant(m.nv, 0.3), a = Eigen::VectorXd::Constant(m.nv, -0.2);
  Eigen::VectorXd tau(m.nv), h(m.nv), acc(m.nv);
  Eigen::MatrixXd M(m.nv, m.nv);
  rnea(m, d, q, v, a, tau);  // warm up
  const long before = allocations();
  for (int i = 0; i < 50; ++i) {
    rnea(m, d, q, v, a, tau);
    crba(m, d, q, M);
    nonlinear_effects(m, d, q, v, h);
    forward_dynamics(m, d, q, v, tau, acc);
  }
  EXPECT_EQ(allocations() - before, 0);
  EXPECT_LT((acc - a).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(NoAlloc, JacobianAndIkIterations) {
  set_warning_handler([](const std::string&) {});
  const Model m = compile(load_robot(
      test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf")));
  set_warning_handler({});
  Data d(m);
  const FrameId tip = find_frame(m, "panda_link8");
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv);
  fk(m, d, m.q_initial);
  long before = allocations();
  for (int i = 0; i < 100; ++i) jacobian(m, d, tip, Expressed::World, J);
  EXPECT_EQ(allocations() - before, 0);

  // An unreachable target keeps the solver iterating and restarting: the allocations of a
  // solve (its result) must not grow with the number of iterations.
  IkSolver solver(m);
  IkTarget t;
  t.frame = tip;
  t.X_WT.translation() = Eigen::Vector3d(2, 0, 0.5);
  const std::vector<IkTarget> targets{t};
  IkOptions few, many;
  few.max_restarts = 0;
  few.max_iterations = 3;
  many.max_restarts = 40;
  many.time_budget = 1.0;
  solver.solve(targets, m.q_initial, few);  // sizes the workspace for this target layout
  before = allocations();
  const IkResult a = solver.solve(targets, m.q_initial, few);
  const long for_few = allocations() - before;
  before = allocations();
  const IkResult b = solver.solve(targets, m.q_initial, many);
  const long for_many = allocations() - before;
  EXPECT_GT(b.iterations, a.iterations + 10);
  EXPECT_EQ(for_many, for_few);
  EXPECT_LE(for_few, 3);  // the result's q and reason
}

TEST(NoAlloc, ProfileSampleAndStretch) {
  for (ProfileKind k : {ProfileKind::Trapezoidal, ProfileKind::DoubleS, ProfileKind::Quintic}) {
    SyncProfile s(k, {0, 1, -2}, {1, 0.5, 2}, {{1, 2, 10}, {0.5, 1, 3}, {2, 4, 20}});
    Profile p = s.axis(0);
    AxisState out[3];
    const double T = s.duration();
    const long before = allocations();
    double sum = 0;
    for (int i = 0; i <= 100; ++i) {
      s.sample(T * i / 100, out);
      sum += out[2].p + p.sample(T * i / 100).v;
    }
    s.stretch_to(2 * T);
    p.stretch_to(3 * T);
    EXPECT_EQ(allocations() - before, 0);
    EXPECT_TRUE(std::isfinite(sum));
  }
}

}  // namespace
}  // namespace klimt

namespace klimt {
namespace {

// A simulation step of the Panda with its hand (gear-coupled fingers, limit rows) under computed
// torque along a PTP: the controller, Bullet's step and the state read-back, after warm-up.
// With self-collision on (the default), pairs of the arm's links begin and end as their boxes
// meet and part, and so do their children's pairs; the link pairs' algorithms are klimt's, kept
// for the world's life (sim/kept_pairs.hpp), so the step allocates nothing for them. Bullet's
// arrays of the step's manifolds (its islands', its solver's) grow, doubling, the first time
// more manifolds exist than ever before, and keep their room: the arm goes out and back once,
// then the same round trip is measured (before KeptPairs it allocated 96 times in 500 steps,
// every time two links' boxes met).
TEST(NoAlloc, SimulationStepOfThePanda) {
  set_warning_handler([](const std::string&) {});
  const Model m =
      compile(load_robot(test::robot_path("franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf")));
  set_warning_handler({});
  sim::WorldOptions wo;
  wo.ground = false;
  ASSERT_TRUE(wo.self_collision);
  sim::World w(m, wo);
  EXPECT_GT(w.stats().self_collision_ignored, 0);
  Eigen::VectorXd q0 = m.q_initial, q1 = m.q_initial;
  q0.head(7) << 0, -0.3, 0, -2.0, 0, 1.6, 0.8;
  q1.head(7) << 0.8, 0.2, -0.4, -1.2, 0.5, 2.2, -0.3;
  w.set_state(q0, Eigen::VectorXd::Zero(m.nv));
  Motion out, back;
  for (int k = 0; k < m.nq; ++k) {
    out.joints.emplace_back(k, q1[k]);
    back.joints.emplace_back(k, q0[k]);
  }
  const Trajectory t = plan(m, {out, back}, q0);
  const double period = t.duration();
  const sim::Simulation::ReferenceFunction round_trip = [&](double time, Eigen::Ref<Eigen::VectorXd> q,
                                                             Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a) {
    t.sample(std::fmod(time, period), q, v, a);
  };
  sim::SimulationOptions so;
  so.record_rate = 1e-3;  // the recording appends vectors: no sample after the first
  sim::Simulation s(w, so);
  s.follow(&round_trip);
  const int steps = static_cast<int>(std::ceil(period / wo.dt));
  for (int i = 0; i < steps; ++i) s.step();
  const long before = allocations();
  int least = 1 << 30, most = 0;
  for (int i = 0; i < steps; ++i) {
    s.step();
    least = std::min(least, sim::WorldAccess::overlapping_pairs(w));
    most = std::max(most, sim::WorldAccess::overlapping_pairs(w));
  }
  EXPECT_EQ(allocations() - before, 0);
  EXPECT_LT(least, most) << "no pair of links began or ended: the test shows nothing";
  EXPECT_LT((w.q() - q0).head(7).norm(), 0.05);  // the round trip came back
}

// The loop of a response test: an elastic joint (a motor link and its spring pair), computed
// torque measuring the motor, a reference computed from time and an external force J' F at the
// TCP every step.
TEST(NoAlloc, SimulationStepOfAnElasticLoopWithReferenceFunctionAndExternalForce) {
  const Model m = compile(read_yaml_robot(R"(
name: elastic_arm
links:
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0], elastic: {stiffness: 3000, damping: 2, motor_inertia: 0.2}},
     inertial: {mass: 3, com: [0.3, 0, 0], inertia: [0.05, 0.09, 0.09, 0, 0, 0]}, successors: [{name: fore, origin: {xyz: [0.6, 0, 0]}}]}
  - {name: fore, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 2, com: [0.25, 0, 0], inertia: [0.02, 0.04, 0.04, 0, 0, 0]},
     successors: [{name: hand, origin: {xyz: [0.5, 0, 0]}}]}
bases: [{name: upper, origin: {xyz: [0, 0, 1]}}]
end_effectors: [{name: hand, kind: RTCP}]
)", "elastic_arm.yaml"));
  sim::WorldOptions wo;
  wo.ground = false;
  sim::World w(m, wo);
  sim::SimulationOptions so;
  so.record_rate = 0.5;
  so.controller.kind = sim::ControllerKind::ComputedTorque;
  sim::Simulation s(w, so);
  const sim::Simulation::ReferenceFunction reference = [](double t, Eigen::Ref<Eigen::VectorXd> q,
                                                           Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a) {
    q.setConstant(0.01 * std::sin(10 * t));
    v.setConstant(0.1 * std::cos(10 * t));
    a.setConstant(-std::sin(10 * t));
  };
  Data d(m);
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, m.nv);
  const FrameId hand = find_frame(m, "hand");
  const sim::Simulation::ExternalForce force = [&](double t, const Eigen::VectorXd& q, const Eigen::VectorXd&,
                                                    Eigen::Ref<Eigen::VectorXd> actuator, Eigen::Ref<Eigen::VectorXd> link) {
    fk(m, d, q);
    jacobian(m, d, hand, Expressed::World, J);
    link = std::sin(3 * t) * J.row(2).transpose();
    actuator[0] = 0.5;
  };
  s.follow(&reference);
  s.set_external_force(&force);
  for (int i = 0; i < 50; ++i) s.step();
  const long before = allocations();
  for (int i = 0; i < 500; ++i) s.step();
  EXPECT_EQ(allocations() - before, 0);
  // Klimt's own elastic dynamics too.
  const Eigen::VectorXd q = w.q(), v = w.v(), theta = w.motor_q(), theta_dot = w.motor_v(), tau = Eigen::VectorXd::Ones(m.nv);
  Eigen::VectorXd a(m.nv), th(1);
  elastic_forward_dynamics(m, d, q, v, theta, theta_dot, tau, a, th);
  const long before2 = allocations();
  for (int i = 0; i < 100; ++i) elastic_forward_dynamics(m, d, q, v, theta, theta_dot, tau, a, th);
  EXPECT_EQ(allocations() - before2, 0);
}

}  // namespace
}  // namespace klimt
