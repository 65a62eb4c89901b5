// compile(): validation of every kind of bad chain, and the shape of the Model.
#include <gtest/gtest.h>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using ModelTest = test::Fixture;

Model compile_yaml(const std::string& text) { return compile(read_yaml_robot(text, "robot.yaml")); }

const char* kArm = R"(
name: arm
links:
  - name: l1
    joint: {type: revolute, axis: [0, 0, 1]}
    limits: {lower: -1, upper: 1}
    successors: [{name: l2, origin: {xyz: [0, 0, 0.5]}}]
  - name: l2
    joint: {type: revolute, axis: [0, 1, 0]}
    successors: [{name: l3, origin: {xyz: [0.4, 0, 0]}}]
  - name: l3
    joint: {type: continuous, axis: [0, 1, 0]}
    depends: {on: [l2], fn: "2*x + 0.1"}
    successors: [{name: tcp, origin: {xyz: [0.3, 0, 0]}}]
end_effectors: [{name: tcp, kind: RTCP}]
bases: [{name: l1}]
)";

TEST_F(ModelTest, CompilesJointsCouplingsAndFrames) {
  const Model m = compile_yaml(kArm);
  ASSERT_EQ(m.bodies.size(), 3u);
  EXPECT_EQ(m.nq_all, 3);
  EXPECT_EQ(m.nq, 2);
  ASSERT_EQ(m.couplings.size(), 1u);
  EXPECT_TRUE(m.couplings[0].linear);  // "2*x + 0.1" is recognised as affine
  EXPECT_DOUBLE_EQ(m.couplings[0].multiplier, 2);
  EXPECT_DOUBLE_EQ(m.couplings[0].offset, 0.1);
  EXPECT_EQ(m.joints[2].iq, -1);
  EXPECT_EQ(m.joints[0].lower, -1);
  EXPECT_EQ(m.joints[1].lower, -kInf);
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_EQ(m.frames[0].body, 2);
  EXPECT_EQ(m.joint_index("l3"), 2);
  EXPECT_TRUE(m.closures.empty());
}

TEST_F(ModelTest, BodiesAreInDepthFirstTopologicalOrder) {
  const Model m = compile_yaml(R"(
name: tree
links:
  - {name: c, joint: {type: revolute}}
  - {name: b, joint: {type: revolute}, successors: [{name: c}]}
  - {name: a, joint: {type: revolute}, successors: [{name: b}, {name: d}]}
  - {name: d, joint: {type: revolute}}
bases: [{name: a}]
)");
  std::vector<std::string> names;
  for (const Body& b : m.bodies) names.push_back(b.name);
  EXPECT_EQ(names, (std::vector<std::string>{"a", "b", "c", "d"}));
  for (const Body& b : m.bodies) EXPECT_LT(b.parent, static_cast<int>(&b - &m.bodies[0]));
}

TEST_F(ModelTest, ALinkAttachedTwiceBecomesALoopClosure) {
  const Model m = compile_yaml(R"(
name: fourbar
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b, origin: {xyz: [0.3, 0, 0]}}]}
  - {name: b, joint: {type: revolute}}
  - {name: c, joint: {type: revolute}, successors: [{name: b, origin: {xyz: [-0.3, 0, 0]}, closure: point}]}
bases: [{name: a}, {name: c, origin: {xyz: [0.6, 0, 0]}}]
)");
  ASSERT_EQ(m.closures.size(), 1u);
  EXPECT_EQ(m.bodies[m.closures[0].body_a].name, "c");
  EXPECT_EQ(m.bodies[m.closures[0].body_b].name, "b");
  Data d(m);
  fk(m, d, m.q_initial);  // both pivots at x = 0.3 at the zero pose
  EXPECT_NEAR(loop_closure_residual(m, d, 0), 0, 1e-15);
  Eigen::VectorXd q = m.q_initial;
  q[0] = 0.2;
  fk(m, d, q);
  EXPECT_GT(loop_closure_residual(m, d, 0), 0.01);
  EXPECT_FALSE(m.classification.open);
}

struct BadCase {
  const char* what;
  const char* yaml;
  std::vector<std::string> message;
};

TEST_F(ModelTest, RejectsBadChainsNamingTheElement) {
  const std::vector<BadCase> cases = {
      {"unknown successor", R"(
name: x
links: [{name: a, joint: {type: revolute}, successors: [{name: bb}]}]
bases: [{name: a}]
)", {"robot.yaml:3", "link 'a'", "unknown successor 'bb'"}},
      {"no path to a base", R"(
name: x
links: [{name: a, joint: {type: revolute}}, {name: b, joint: {type: revolute}}]
bases: [{name: a}]
)", {"link 'b' has no path to a base"}},
      {"unknown dependency", R"(
name: x
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}]}
  - {name: b, joint: {type: revolute}, depends: {on: [aa], fn: "x"}}
bases: [{name: a}]
)", {"link 'b'", "unknown link 'aa'"}},
      {"dependency cycle", R"(
name: x
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}, {name: c}]}
  - {name: b, joint: {type: revolute}, depends: {on: [c], fn: "x"}}
  - {name: c, joint: {type: revolute}, depends: {on: [b], fn: "x"}}
bases: [{name: a}]
)", {"dependency cycle", "'b'", "'c'"}},
      {"expression syntax", R"(
name: x
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}]}
  - {name: b, joint: {type: revolute}, depends: {on: [a], fn: "2*(x+"}}
bases: [{name: a}]
)", {"link 'b'", "expression '2*(x+'"}},
      {"unknown variable", R"(
name: x
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}]}
  - {name: b, joint: {type: revolute}, depends: {on: [a], fn: "y*2"}}
bases: [{name: a}]
)", {"link 'b'", "expression 'y*2'"}},
      {"duplicate name", R"(
name: x
links: [{name: a, joint: {type: revolute}}, {name: a, joint: {type: revolute}}]
bases: [{name: a}]
)", {"duplicate link name 'a'"}},
      {"zero axis", R"(
name: x
links: [{name: a, joint: {type: revolute, axis: [0, 0, 0]}}]
bases: [{name: a}]
)", {"link 'a'", "joint axis is zero"}},
      {"nan", R"(
name: x
links: [{name: a, joint: {type: revolute}, successors: [{name: t, origin: {xyz: [0, .nan, 0]}}]}]
end_effectors: [{name: t, kind: VTCP}]
bases: [{name: a}]
)", {"link 'a'", "origin xyz[1] is nan"}},
      {"inf", R"(
name: x
links: [{name: a, joint: {type: revolute}, value: .inf}]
bases: [{name: a}]
)", {"link 'a'", "value is inf"}},
      {"negative mass", R"(
name: x
links: [{name: a, joint: {type: revolute}, inertial: {mass: -1}}]
bases: [{name: a}]
)", {"link 'a'", "negative mass -1"}},
      {"limits reversed", R"(
name: x
links: [{name: a, joint: {type: revolute}, limits: {lower: 1, upper: -1}}]
bases: [{name: a}]
)", {"link 'a'", "lower limit 1 is above upper limit -1"}},
      {"unknown base", R"(
name: x
links: [{name: a, joint: {type: revolute}}]
bases: [{name: q}]
)", {"base 'q'"}},
      {"no base", R"(
name: x
links: [{name: a, joint: {type: revolute}}]
)", {"has no base"}},
      {"ee unattached", R"(
name: x
links: [{name: a, joint: {type: revolute}}]
end_effectors: [{name: t, kind: RTCP}]
bases: [{name: a}]
)", {"end effector 't' is not attached"}},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    test::expect_error([&] { compile_yaml(c.yaml); }, c.message);
  }
  take_warnings();
}

TEST_F(ModelTest, WarnsForValuesOutsideLimits) {
  compile_yaml(R"(
name: x
links: [{name: a, joint: {type: revolute}, value: 2, limits: {lower: -1, upper: 1}}]
bases: [{name: a}]
)");
  const auto w = take_warnings();
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("outside its limits"), std::string::npos);
}

}  // namespace
}  // namespace klimt
