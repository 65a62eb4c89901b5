// The chain structure: definitions 2 and 3, theorem 4 and the M1-on-M2 example of section 3.3.
#include <gtest/gtest.h>

#include "klimt/chain.hpp"
#include "klimt/io.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using ChainTest = test::Fixture;

Chain m1() { return load_robot(test::source_path("assets/paper/m1.yaml")); }
Chain m2() { return load_robot(test::source_path("assets/paper/m2.yaml")); }
Chain yaml(const std::string& text) { return read_yaml_robot(text, "inline.yaml"); }

// Chains of figure 1, each as inline YAML.
const char* kSerial = R"(
name: serial
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b, origin: {xyz: [0, 0, 1]}}]}
  - {name: b, joint: {type: revolute}, successors: [{name: c, origin: {xyz: [0, 0, 1]}}]}
  - {name: c, joint: {type: revolute}}
bases: [{name: a}]
)";
const char* kTree = R"(
name: tree
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}, {name: c}]}
  - {name: b, joint: {type: revolute}}
  - {name: c, joint: {type: revolute}}
bases: [{name: a}]
)";
// Four-bar linkage: ground (two bases), crank a, coupler b, rocker c; b is attached twice.
const char* kFourBar = R"(
name: fourbar
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b, origin: {xyz: [0.3, 0, 0]}}]}
  - {name: b, joint: {type: revolute}}
  - {name: c, joint: {type: revolute}, successors: [{name: b, origin: {xyz: [0.3, 0, 0]}}]}
bases: [{name: a}, {name: c, origin: {xyz: [1, 0, 0]}}]
)";
// A loop (a, b, c) with a dangling link d.
const char* kPartly = R"(
name: partly
links:
  - {name: a, joint: {type: revolute}, successors: [{name: b}, {name: d}]}
  - {name: b, joint: {type: revolute}, successors: [{name: c}]}
  - {name: c, joint: {type: revolute}, successors: [{name: a}]}
  - {name: d, joint: {type: revolute}}
bases: [{name: a}]
)";

TEST_F(ChainTest, ClassifiesTheChainsOfFigure1) {
  const Classification serial = classify(yaml(kSerial));
  EXPECT_TRUE(serial.is_true && serial.connected && serial.simple && serial.open);
  EXPECT_FALSE(serial.closed || serial.partly_closed);

  const Classification tree = classify(yaml(kTree));
  EXPECT_TRUE(tree.connected && tree.open);
  EXPECT_FALSE(tree.simple);  // a is attached to the base, b and c
  EXPECT_FALSE(tree.closed || tree.partly_closed);

  const Classification four = classify(yaml(kFourBar));
  EXPECT_TRUE(four.is_true && four.connected && four.closed && four.simple);
  EXPECT_FALSE(four.open || four.partly_closed);

  const Classification partly = classify(yaml(kPartly));
  EXPECT_TRUE(partly.connected && partly.partly_closed);
  EXPECT_FALSE(partly.open || partly.closed || partly.simple);
}

TEST_F(ChainTest, M1IsNotATrueChainBecauseABaseCarriesAnEndEffector) {
  // Definition 3: true means every base is attached to exactly one link; M1's base VTCP
  // carries an end effector, and its links meet only through the bases.
  const Classification c = classify(m1());
  EXPECT_FALSE(c.is_true);
  EXPECT_FALSE(c.connected);
  const Classification c2 = classify(m2());
  EXPECT_TRUE(c2.is_true && c2.connected && c2.simple && c2.open);
}

TEST_F(ChainTest, DecomposesIntoShortestOpenChains) {
  const std::vector<OpenChain> four = decompose(yaml(kFourBar));
  ASSERT_EQ(four.size(), 3u);
  EXPECT_EQ(four[0].path, (std::vector<std::string>{"a", "a"}));  // base a, link a
  EXPECT_EQ(four[1].path, (std::vector<std::string>{"a", "a", "b"}));
  EXPECT_EQ(four[2].path, (std::vector<std::string>{"c", "c"}));
  const std::vector<OpenChain> serial = decompose(yaml(kSerial));
  EXPECT_EQ(serial[2].path, (std::vector<std::string>{"a", "a", "b", "c"}));
}

// The chain K of section 3.3, written out by hand.
Chain paper_k() {
  const Chain k1 = m1(), k2 = m2();
  Chain k;
  k.name = "m2";
  k.bases = k2.bases;
  Link bottom = *k2.find_link("bottom");
  const Attribute a_rtcp = bottom.successors[0].attribute;
  bottom.successors.clear();
  for (const Base& b : k1.bases) bottom.successors.push_back({b.name, Attribute::compose(a_rtcp, b.attribute)});
  k.links = {bottom, *k1.find_link("right"), *k1.find_link("left")};
  k.end_effectors = k1.end_effectors;  // VTCP; the RTCP is taken by the mount
  return k;
}

TEST_F(ChainTest, MountingM1OnM2GivesTheChainKOfSection33) {
  const Chain k = mount(m2(), "RTCP", m1());
  EXPECT_TRUE(equal(k, paper_k()));
  ASSERT_EQ(k.bases.size(), 1u);
  EXPECT_EQ(k.bases[0].name, "bottom");
  const Link* bottom = k.find_link("bottom");
  ASSERT_NE(bottom, nullptr);
  ASSERT_EQ(bottom->successors.size(), 3u);
  EXPECT_EQ(k.find_link("left")->depends.on, std::vector<std::string>{"right"});
  EXPECT_DOUBLE_EQ(k.find_link("right")->value, 0.0285);
  EXPECT_EQ(k.find_end_effector("RTCP"), nullptr);

  // Each attribute is a_RTCP followed by b_att: "right" sits 0.1 + 0.05 above the bottom link.
  const Eigen::Isometry3d X = bottom->successors[0].attribute.transform();
  EXPECT_NEAR(X.translation().z(), 0.15, 1e-15);
  EXPECT_NEAR(X.translation().y(), 0, 1e-15);

  const Classification c = classify(k);
  EXPECT_TRUE(c.is_true && c.connected && c.open);
  EXPECT_FALSE(c.simple);  // bottom is attached to its base, right and left
}

TEST_F(ChainTest, SeparateGivesTheTwoOriginalsBack) {
  const Chain k = mount(m2(), "RTCP", m1());
  const auto [host, guest] = separate(k, "m1");
  EXPECT_TRUE(equal(host, m2()));
  EXPECT_TRUE(equal(guest, m1()));
  EXPECT_FALSE(equal(host, k));
}

TEST_F(ChainTest, ClashingNamesGetThePrefixAndSeparateRestoresThem) {
  Chain host = m2();
  host.links[0].name = "right";  // clashes with M1's link
  host.bases[0].name = "right";
  const Chain k = mount(host, "RTCP", m1());
  ASSERT_NE(k.find_link("m1/right"), nullptr);
  ASSERT_NE(k.find_link("right"), nullptr);
  EXPECT_EQ(k.find_link("left")->depends.on, std::vector<std::string>{"m1/right"});
  const Model m = compile(k);
  EXPECT_EQ(m.nv, 2);  // the host joint and M1's right finger
  const auto [h, g] = separate(k, "m1");
  EXPECT_TRUE(equal(h, host));
  EXPECT_TRUE(equal(g, m1()));
}

// Two robots of one model in one chain (a work cell, an arm with a second gripper of its kind):
// joint names that the files give (URDF's, `joint: {name}`) clash too, and are prefixed with
// the links; separate() gives the originals back.
TEST_F(ChainTest, MountPrefixesClashingJointNames) {
  Chain host = m2();
  host.links[0].joint.name = "finger";
  Chain guest = m2();
  guest.name = "twin";
  guest.links[0].joint.name = "finger";
  host.end_effectors.push_back({"spot", EndEffectorKind::RTCP, 0});
  host.bases.push_back({"spot", Attribute{}, 0});
  const Chain k = mount(host, "spot", guest);
  const Model m = compile(k);
  const int a = m.joint_index("finger"), b = m.joint_index("twin/finger");
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  EXPECT_NE(a, b);
  const auto [h, g] = separate(k, "twin");
  EXPECT_EQ(g.links[0].joint.name, "finger");
  EXPECT_TRUE(equal(g, guest));
}

TEST_F(ChainTest, MountRejectsVtcpAndUnknownEndEffectors) {
  test::expect_error([] { mount(m1(), "VTCP", m2()); }, {"VTCP", "only be mounted on an RTCP"});
  test::expect_error([] { mount(m2(), "TCP", m1()); }, {"unknown end effector 'TCP'", "RTCP"});
  test::expect_error([] { separate(m2(), "m1"); }, {"no mounted chain named 'm1'"});
}

TEST_F(ChainTest, SubChainsAndJunction) {
  const Chain serial = yaml(kSerial);
  Chain prefix = serial;  // base a, links a and b
  prefix.links.pop_back();
  prefix.links[1].successors.clear();
  EXPECT_TRUE(is_sub_chain(prefix, serial));
  EXPECT_TRUE(is_true_sub_chain(prefix, serial));
  EXPECT_FALSE(is_sub_chain(serial, prefix));
  EXPECT_TRUE(has_link(serial, serial.links[2]));
  EXPECT_TRUE(has_base(serial, serial.bases[0]));

  Chain moved = prefix;
  moved.links[0].successors[0].attribute = Attribute::from_origin(Origin{{0, 0, 2}, {0, 0, 0}});
  EXPECT_FALSE(is_sub_chain(moved, serial));  // attribute differs

  // Not a chain: link b has no path to the base.
  Chain broken = serial;
  broken.links[0].successors.clear();
  EXPECT_FALSE(is_sub_chain(broken, serial));

  EXPECT_TRUE(equal(junction(prefix, serial), serial));
  Chain other = prefix;
  other.links[0].value = 1.0;
  test::expect_error([&] { junction(other, serial); }, {"link 'a' differs"});
}

TEST_F(ChainTest, SimpleOpenChainToALinkOrEndEffector) {
  const Chain tree = yaml(kTree);
  const Chain ab = simple_open_chain(tree, "b");
  EXPECT_TRUE(is_sub_chain(ab, tree));
  ASSERT_EQ(ab.links.size(), 2u);
  EXPECT_EQ(ab.links[0].successors.size(), 1u);  // a keeps only its successor b
  const Classification c = classify(ab);
  EXPECT_TRUE(c.simple && c.open);
  const Chain k = mount(m2(), "RTCP", m1());
  const Chain to_vtcp = simple_open_chain(k, "VTCP");
  EXPECT_EQ(to_vtcp.links.size(), 1u);  // bottom carries the VTCP
  ASSERT_EQ(to_vtcp.end_effectors.size(), 1u);
  EXPECT_EQ(compile(to_vtcp).nq, 1);
  test::expect_error([&] { simple_open_chain(tree, "zz"); }, {"no link or end effector named 'zz'"});
}

TEST_F(ChainTest, DhRowsFollowTheirConvention) {
  DhRow s{0.1, M_PI / 2, 0.2, 0.3, DhConvention::Standard};
  DhRow m{0.1, M_PI / 2, 0.2, 0.3, DhConvention::Modified};
  const Eigen::Isometry3d Xs = s.transform(), Xm = m.transform();
  // Standard: Rz(theta) Tz(d) Tx(a) Rx(alpha): origin at (a cos(theta), a sin(theta), d).
  EXPECT_NEAR((Xs.translation() - Eigen::Vector3d(0.1 * std::cos(0.3), 0.1 * std::sin(0.3), 0.2)).norm(), 0, 1e-15);
  // Modified: Rx(alpha) Tx(a) Rz(theta) Tz(d): z of the new frame is the old -y after Rx(pi/2).
  EXPECT_NEAR((Xm.translation() - Eigen::Vector3d(0.1, -0.2, 0)).norm(), 0, 1e-15);
  EXPECT_GT((Xs.matrix() - Xm.matrix()).norm(), 0.1);
}

TEST_F(ChainTest, OriginRpyRoundTrip) {
  for (const Eigen::Vector3d& rpy : {Eigen::Vector3d(0.1, -0.4, 2.9), Eigen::Vector3d(-3.0, 1.2, 0.5),
                                    Eigen::Vector3d(0.3, M_PI / 2, 0.0)}) {
    const Origin o{{1, 2, 3}, rpy};
    const Origin back = Origin::from_transform(o.transform());
    EXPECT_LT((back.transform().matrix() - o.transform().matrix()).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace klimt
