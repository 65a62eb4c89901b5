// The simulator's dynamics open loop against klimt's own, and klimt's mass matrix against an
// independent peer (Orocos KDL's ChainDynParam::JntToMass), on real arms with off-diagonal link
// inertias: the Panda with and without its hand (the fingers are a mimic pair, a gear
// constraint in Bullet), the iiwa, and both with a payload whose inertia is not diagonal.
//
// Bullet's semi-implicit Euler step is v1 = v0 + dt * ABA(q0, v0, tau), then q1 = q0 + dt v1. So
// one step under tau = rnea(q0, v0, a) must give (v1 - v0) / dt = a, whatever a is: a wrong
// principal-axis conversion of an inertia tensor, a centre of mass in the wrong frame or a
// gravity error shows up here, and not in a controller that holds a pose.
#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <random>
#include <tuple>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

const char* const kPanda = "franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf";
const char* const kIiwa = "kuka_iiwa_bullet/kuka_iiwa/model.urdf";
const char* const kRobotiq = "robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf";

// The shared URDFs draw warnings (a root inertia, mimic joints whose own limits cannot hold)
// that are not what these tests are about.
Chain quiet_chain(const std::string& path) {
  set_warning_handler([](const std::string&) {});
  Chain c = load_robot(path);
  set_warning_handler({});
  return c;
}
Model quiet_model(const Chain& chain) {
  set_warning_handler([](const std::string&) {});
  Model m = compile(chain);
  set_warning_handler({});
  return m;
}

// A payload whose centre of mass is off the flange axis and whose inertia has products.
Payload skewed_payload() {
  Payload p;
  p.mass = 1.5;
  p.com = Eigen::Vector3d(0.03, -0.02, 0.06);
  p.inertia << 0.004, 0.0007, -0.0005,  //
      0.0007, 0.003, 0.0004,            //
      -0.0005, 0.0004, 0.002;
  return p;
}

// Largest |(v1 - v0) / dt - a| / (1 + |a|) over random states, one Euler step of the world
// built on `m` each, under tau = rnea(q0, v0, a) of `believed` (the same model, or a perturbed
// copy to show what the check sees). Configurations stay clear of the joint limits by 10% of
// each range, so that no limit row acts.
double worst_open_loop_error(const Model& m, const Model& believed, int trials, unsigned seed) {
  sim::WorldOptions options;
  options.ground = false;
  // Random states put links inside each other; the rows self-collision adds would be part of
  // the step, and this compares the free dynamics.
  options.self_collision = false;
  sim::World w(m, options);
  Data d(believed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst = 0;
  for (int t = 0; t < trials; ++t) {
    Eigen::VectorXd q = m.q_initial, v(m.nv), a(m.nv), tau(m.nv);
    for (int ji : m.independent) {
      const JointInfo& j = m.joints[ji];
      const double lo = std::max(j.lower, -M_PI), hi = std::min(j.upper, M_PI);
      q[j.iq] = 0.5 * (lo + hi) + 0.4 * (hi - lo) * u(rng);
      // Speeds and accelerations scaled to the joint's range (the fingers move 4 cm).
      v[j.iv] = 0.5 * (hi - lo) * u(rng);
      a[j.iv] = 2.0 * (hi - lo) * u(rng);
    }
    rnea(believed, d, q, v, a, tau);
    w.set_state(q, v);
    w.set_torque(tau);
    w.step();
    const Eigen::VectorXd measured = (w.v() - v) / options.dt;
    for (int k = 0; k < m.nv; ++k) worst = std::max(worst, std::abs(measured[k] - a[k]) / (1 + std::abs(a[k])));
  }
  return worst;
}

// Measured (gcc 12, x86-64): Panda arm 1.8e-13, with its hand (a gear constraint) 4.1e-13, iiwa
// 4.7e-13, both with the payload 2.3e-13 and 6.0e-13, Robotiq 2F-85 (a mimic chain) 6.9e-14. The
// bound is the 1e-8; 1% more rotational inertia on the Panda's link 4 in the model that
// computes tau gives 2.3e-2 (asserted below, so that the check is known to see such an error).
TEST(SimDynamics, OneEulerStepUnderRneaTorquesGivesTheAccelerationAsked) {
  struct Case {
    const char* name;
    Model model;
  };
  std::vector<Case> cases;
  const Chain panda = quiet_chain(test::robot_path(kPanda));
  const Chain iiwa = quiet_chain(test::robot_path(kIiwa));
  // The rigid bodies alone: the URDFs' joint damping acts implicitly in the world (backward
  // Euler), in rnea explicitly, and is checked on its own in joint_dynamics_test.
  cases.push_back({"panda arm", test::rigid(compile(simple_open_chain(panda, "panda_link8")))});
  cases.push_back({"panda with hand", test::rigid(compile(panda))});
  cases.push_back({"iiwa", test::rigid(compile(iiwa))});
  cases.push_back({"panda arm + payload", test::rigid(compile(simple_open_chain(panda, "panda_link8")))});
  add_payload(cases.back().model, "panda_link8", skewed_payload());
  cases.push_back({"iiwa + payload", test::rigid(compile(iiwa))});
  add_payload(cases.back().model, "lbr_iiwa_link_7", skewed_payload());
  cases.push_back({"robotiq 2f-85", test::rigid(quiet_model(quiet_chain(test::robot_path(kRobotiq))))});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const double worst = worst_open_loop_error(c.model, c.model, 40, 5);
    // The Robotiq's fingers have no inertials: since their default mass sits at their geometry's
    // centre, off their joints, the mimic rows couple them and Bullet's 100 solver iterations
    // leave 2.9e-6 (6.9e-14 with the default at the joints, where the chain did not couple).
    EXPECT_LT(worst, std::string(c.name) == "robotiq 2f-85" ? 1e-5 : 1e-8);
  }
  // What the check detects: the Panda's link 4 with 1% more rotational inertia in the model that
  // computes the torques.
  Model off = cases[0].model;
  off.bodies[off.body_index("panda_link4")].inertia *= 1.01;
  const double seen = worst_open_loop_error(cases[0].model, off, 40, 5);
  EXPECT_GT(seen, 1e-5);
}

// klimt's crba against KDL's JntToMass on the same URDF chain, relative to the matrix's largest
// entry: measured below 1e-14 (passes at that bound), asserted to 1e-12.
TEST(SimDynamics, MassMatrixMatchesKdlJntToMass) {
  for (const auto& [urdf, root, tip] : {std::tuple{kPanda, "panda_link0", "panda_link8"},
                                        std::tuple{kIiwa, "lbr_iiwa_link_0", "lbr_iiwa_link_7"}}) {
    SCOPED_TRACE(urdf);
    const std::string path = test::robot_path(urdf);
    const Model m = compile(simple_open_chain(quiet_chain(path), tip));
    KDL::Tree tree;
    ASSERT_TRUE(kdl_parser::treeFromFile(path, tree));
    KDL::Chain kc;
    ASSERT_TRUE(tree.getChain(root, tip, kc));
    const unsigned n = kc.getNrOfJoints();
    ASSERT_EQ(static_cast<int>(n), m.nv);
    std::vector<int> iv;
    for (const KDL::Segment& s : kc.segments)
      if (s.getJoint().getType() != KDL::Joint::Fixed) iv.push_back(m.joints[m.bodies[m.body_index(s.getName())].joint].iv);
    KDL::ChainDynParam dyn(kc, KDL::Vector(kGravity.x(), kGravity.y(), kGravity.z()));
    Data d(m);
    Eigen::MatrixXd M(m.nv, m.nv);
    std::mt19937 rng(3);
    for (int t = 0; t < 30; ++t) {
      const Eigen::VectorXd q = test::random_configuration(m, rng);
      KDL::JntArray kq(n);
      for (unsigned k = 0; k < n; ++k) kq(k) = q[iv[k]];
      KDL::JntSpaceInertiaMatrix kM(n);
      ASSERT_GE(dyn.JntToMass(kq, kM), 0);
      crba(m, d, q, M);
      const double scale = M.cwiseAbs().maxCoeff();
      for (unsigned r = 0; r < n; ++r)
        for (unsigned c = 0; c < n; ++c) EXPECT_NEAR(M(iv[r], iv[c]), kM(r, c), 1e-12 * scale) << r << "," << c;
    }
  }
}

}  // namespace
}  // namespace klimt
