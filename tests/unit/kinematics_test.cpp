// Forward kinematics and dependent joints.
#include <gtest/gtest.h>

#include <random>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "kinematics/sincos.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using KinematicsTest = test::Fixture;

Model compile_yaml(const std::string& text) { return compile(read_yaml_robot(text, "robot.yaml")); }

// A planar 2R arm in the x-z plane: closed form p = (l1 c1 + l2 c12, 0, h - l1 s1 - l2 s12)
// for rotations about +y.
const char* k2R = R"(
name: planar
links:
  - {name: l1, joint: {type: revolute, axis: [0, 1, 0]}, successors: [{name: l2, origin: {xyz: [0.4, 0, 0]}}]}
  - {name: l2, joint: {type: revolute, axis: [0, 1, 0]}, successors: [{name: tcp, origin: {xyz: [0.3, 0, 0]}}]}
end_effectors: [{name: tcp, kind: RTCP}]
bases: [{name: l1, origin: {xyz: [0, 0, 0.5]}}]
)";

TEST_F(KinematicsTest, BatchedSinCosMatchesLibm) {
  std::mt19937 rng(1);
  std::vector<double> x(997), s(997), c(997);  // not a multiple of the vector width
  for (double range : {1.0, 4.0, 100.0, 99999.0, 1e7}) {
    std::uniform_real_distribution<double> u(-range, range);
    double worst = 0;
    for (int round = 0; round < 50; ++round) {
      for (double& v : x) v = u(rng);
      x[7] = 0;
      x[8] = M_PI / 4;
      x[9] = -M_PI / 2;
      detail::sincos_many(x.data(), s.data(), c.data(), static_cast<int>(x.size()));
      for (size_t i = 0; i < x.size(); ++i)
        worst = std::max({worst, std::abs(s[i] - std::sin(x[i])), std::abs(c[i] - std::cos(x[i]))});
    }
    EXPECT_LE(worst, 2.3e-16) << "range " << range;
  }
  double nan_in[2] = {std::nan(""), INFINITY}, so[2], co[2];
  detail::sincos_many(nan_in, so, co, 2);
  EXPECT_TRUE(std::isnan(so[0]) && std::isnan(co[1]));
}

TEST_F(KinematicsTest, PlanarArmMatchesClosedForm) {
  const Model m = compile_yaml(k2R);
  Data d(m);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int i = 0; i < 100; ++i) {
    const double q1 = u(rng), q2 = u(rng);
    fk(m, d, Eigen::Vector2d(q1, q2));
    const Eigen::Vector3d expect(0.4 * std::cos(q1) + 0.3 * std::cos(q1 + q2), 0,
                                 0.5 - 0.4 * std::sin(q1) - 0.3 * std::sin(q1 + q2));
    EXPECT_LT((d.X_WF[0].translation() - expect).norm(), 1e-14);
  }
}

TEST_F(KinematicsTest, M1FingersMoveSymmetricallyWhenMountedOnM2) {
  const Chain k = mount(load_robot(test::source_path("assets/paper/m2.yaml")), "RTCP",
                        load_robot(test::source_path("assets/paper/m1.yaml")));
  const Model m = compile(k);
  ASSERT_EQ(m.nq, 2);  // bottom and right; left depends on right
  Data d(m);
  for (double open : {0.0, 0.01, 0.0285, 0.04}) {
    fk(m, d, Eigen::Vector2d(0.7, open));
    const Eigen::Isometry3d X_WR = d.X_WB[m.body_index("right")], X_WL = d.X_WB[m.body_index("left")];
    const Eigen::Isometry3d X_WV = d.X_WF[m.frame_index("VTCP")];
    // In the VTCP's frame the fingers are mirror images across its x-z plane.
    const Eigen::Vector3d r = X_WV.inverse() * X_WR.translation(), l = X_WV.inverse() * X_WL.translation();
    EXPECT_NEAR(r.y(), open, 1e-15);
    EXPECT_NEAR(l.y(), -open, 1e-15);
    EXPECT_NEAR(r.x(), 0, 1e-15);
    EXPECT_NEAR(r.z(), -0.07, 1e-15);
    EXPECT_NEAR(l.z(), -0.07, 1e-15);
  }
}

TEST_F(KinematicsTest, CouplingJacobianMatchesFiniteDifferences) {
  const Model m = compile_yaml(R"(
name: coupled
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}]}
  - {name: b, joint: {type: prismatic}, successors: [{name: c}, {name: e}]}
  - {name: c, joint: {type: revolute}, depends: {on: [a, b], fn: "sin(x1) * x2 + a"}, successors: [{name: dd}]}
  - {name: dd, joint: {type: revolute}, depends: {on: [c], fn: "-0.5*x + 0.2"}}
  - {name: e, joint: {type: revolute}, depends: {on: [a], multiplier: 3, offset: 1}}
bases: [{name: a}]
)");
  ASSERT_EQ(m.nq, 2);
  ASSERT_EQ(m.couplings.size(), 3u);
  Data d(m);
  const Eigen::Vector2d q(0.3, 0.7);
  expand_dependent(m, d, q);
  EXPECT_NEAR(d.q_all[m.joints[m.joint_index("c")].iq_all], std::sin(0.3) * 0.7 + 0.3, 1e-15);
  EXPECT_NEAR(d.q_all[m.joints[m.joint_index("dd")].iq_all], -0.5 * (std::sin(0.3) * 0.7 + 0.3) + 0.2, 1e-15);
  EXPECT_NEAR(d.q_all[m.joints[m.joint_index("e")].iq_all], 1.9, 1e-15);
  coupling_jacobian(m, d);
  const Eigen::MatrixXd J = d.dqall_dq;
  Data d2(m);
  for (int k = 0; k < 2; ++k) {
    const double h = 1e-7;
    Eigen::Vector2d qp = q, qm = q;
    qp[k] += h;
    qm[k] -= h;
    expand_dependent(m, d2, qp);
    const Eigen::VectorXd fp = d2.q_all;
    expand_dependent(m, d2, qm);
    const Eigen::VectorXd fd = (fp - d2.q_all) / (2 * h);
    EXPECT_LT((J.col(k) - fd).cwiseAbs().maxCoeff(), 1e-7) << "column " << k;
  }
  // Exact for the linear coupling e = 3 a + 1.
  EXPECT_EQ(J(m.joints[m.joint_index("e")].iv_all, 0), 3.0);
}

TEST_F(KinematicsTest, FloatingBaseUsesQuaternionCoordinates) {
  const Model m = compile_yaml(R"(
name: mobile
links:
  - {name: body, joint: {type: floating}, successors: [{name: tip, origin: {xyz: [1, 0, 0]}}]}
end_effectors: [{name: tip, kind: VTCP}]
bases: [{name: body}]
)");
  ASSERT_EQ(m.nq, 7);
  ASSERT_EQ(m.nv, 6);
  EXPECT_EQ(m.q_initial[3], 1.0);
  Data d(m);
  Eigen::VectorXd q(7);
  const double c = std::cos(M_PI / 4), s = std::sin(M_PI / 4);
  q << 1, 2, 3, c, 0, 0, s;  // 90 degrees about z
  fk(m, d, q);
  EXPECT_LT((d.X_WF[0].translation() - Eigen::Vector3d(1, 3, 3)).norm(), 1e-15);
}

TEST_F(KinematicsTest, DhTableEqualsExplicitDhSuccessors) {
  for (const char* conv : {"standard", "modified"}) {
    SCOPED_TRACE(conv);
    const std::string table = std::string(R"(
name: t
dh_table:
  convention: )") + conv + R"(
  rows:
    - {name: j1, a: 0.1, alpha: pi/2, d: 0.3}
    - {name: j2, type: prismatic, a: 0.2, alpha: -pi/2, theta: 0.1}
    - {name: j3, a: 0.05, d: 0.02}
  end_effector: {name: tool0, origin: {xyz: [0, 0, 0.1]}}
)";
    const Model m = compile_yaml(table);
    Data d(m);
    const Eigen::Vector3d q(0.3, 0.25, -0.8);
    fk(m, d, q);
    // Hand-built product of the rows with the joint variables added to theta (revolute) or d.
    auto row = [&](double a, double alpha, double dd, double th) {
      return DhRow{a, alpha, dd, th, std::string(conv) == "standard" ? DhConvention::Standard : DhConvention::Modified}
          .transform();
    };
    Eigen::Isometry3d tip = row(0.1, M_PI / 2, 0.3, q[0]) * row(0.2, -M_PI / 2, q[1], 0.1) * row(0.05, 0, 0.02, q[2]);
    tip.translate(Eigen::Vector3d(0, 0, 0.1));
    EXPECT_LT((d.X_WF[0].matrix() - tip.matrix()).norm(), 1e-14);
  }
}

}  // namespace
}  // namespace klimt
