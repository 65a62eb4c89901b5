// klimt's inverse dynamics against an independent peer: Orocos KDL's ChainIdSolver_RNE on the
// same URDF chains, to 1e-9.
#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include <random>

#include "klimt/dynamics.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

struct ChainCase {
  const char* urdf;
  const char* root;
  const char* tip;
};

TEST(KdlDynamics, RneaMatchesKdlTo1e9) {
  for (const ChainCase& c : {ChainCase{"ur5/ur_description/urdf/ur5.urdf", "base_link", "tool0"},
                             ChainCase{"franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf",
                                       "panda_link0", "panda_link8"},
                             ChainCase{"kuka_iiwa_bullet/kuka_iiwa/model.urdf", "lbr_iiwa_link_0", "lbr_iiwa_link_7"}}) {
    SCOPED_TRACE(c.urdf);
    const std::string path = test::robot_path(c.urdf);
    set_warning_handler([](const std::string&) {});
    const Chain chain = load_robot(path);
    set_warning_handler({});
    // The chain from the URDF root to the tip, as KDL's (theorem 4's simple open chain); KDL
    // reads no <dynamics>, so klimt's rigid bodies alone (the URDFs' damping is in klimt's rnea).
    const Model m = test::rigid(compile(simple_open_chain(chain, c.tip)));
    KDL::Tree tree;
    ASSERT_TRUE(kdl_parser::treeFromFile(path, tree));
    KDL::Chain kc;
    ASSERT_TRUE(tree.getChain(c.root, c.tip, kc));
    ASSERT_EQ(static_cast<int>(kc.getNrOfJoints()), m.nv);
    // KDL's joints by the child link's name, matched to klimt's independent coordinates.
    std::vector<int> iq;
    for (const KDL::Segment& s : kc.segments)
      if (s.getJoint().getType() != KDL::Joint::Fixed) iq.push_back(m.joints[m.bodies[m.body_index(s.getName())].joint].iv);
    KDL::ChainIdSolver_RNE solver(kc, KDL::Vector(kGravity.x(), kGravity.y(), kGravity.z()));
    Data d(m);
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    const unsigned n = kc.getNrOfJoints();
    for (int t = 0; t < 50; ++t) {
      Eigen::VectorXd q(m.nv), v(m.nv), a(m.nv), tau(m.nv);
      KDL::JntArray kq(n), kv(n), ka(n), ktau(n);
      for (unsigned k = 0; k < n; ++k) {
        kq(k) = q[iq[k]] = u(rng);
        kv(k) = v[iq[k]] = 2 * u(rng);
        ka(k) = a[iq[k]] = 3 * u(rng);
      }
      KDL::Wrenches none(kc.getNrOfSegments(), KDL::Wrench::Zero());
      ASSERT_GE(solver.CartToJnt(kq, kv, ka, none, ktau), 0);
      rnea(m, d, q, v, a, tau);
      for (unsigned k = 0; k < n; ++k) EXPECT_NEAR(tau[iq[k]], ktau(k), 1e-9 * (1 + std::abs(ktau(k)))) << "joint " << k;
    }
  }
}

}  // namespace
}  // namespace klimt
