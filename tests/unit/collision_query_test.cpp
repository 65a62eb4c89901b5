// sim::CollisionQuery: the simulation's collision shapes placed by klimt's kinematics, and the
// depths Bullet's narrow phase finds between them, against distances worked out by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "klimt/io.hpp"
#include "klimt/sim.hpp"
#include "sim/collision_query.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

// A unit cube on a slider along x and, on its own base 1.2 m away, a unit cube turning about z.
const char* kBoxes = R"(
name: boxes
links:
  - {name: slider, joint: {type: prismatic, axis: [1, 0, 0]}, inertial: {mass: 1, inertia: [0.1, 0.1, 0.1, 0, 0, 0]},
     collision: [{box: [1, 1, 1]}]}
  - {name: turner, joint: {type: revolute, axis: [0, 0, 1]}, inertial: {mass: 1, inertia: [0.1, 0.1, 0.1, 0, 0, 0]},
     collision: [{box: [1, 1, 1]}]}
bases: [{name: slider}, {name: turner, origin: {xyz: [1.2, 0, 0]}}]
)";

TEST(CollisionQuery, DepthsBetweenTwoRobotsAsWorkedByHand) {
  const Model m = compile(read_yaml_robot(kBoxes, "boxes.yaml"));
  sim::CollisionQuery::Pairs pairs;
  pairs.between_trees = true;
  sim::CollisionQuery q(m, pairs);
  const int slider = m.joints[m.joint_index("slider")].iq, turner = m.joints[m.joint_index("turner")].iq;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.nq);
  // Faces 0.2 m apart: nothing.
  q.set_configuration(x);
  EXPECT_TRUE(q.penetrations(0).empty());
  // Slid 0.3 m towards it: 0.1 m deep.
  x[slider] = 0.3;
  q.set_configuration(x);
  std::vector<sim::Penetration> p = q.penetrations(0);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(m.bodies[p[0].body_a].name, "slider");
  EXPECT_EQ(m.bodies[p[0].body_b].name, "turner");
  EXPECT_NEAR(p[0].depth, 0.1, 1e-6);
  // Back at 0 and the second cube turned 45 degrees: its edge reaches 0.5 sqrt(2) towards the
  // first, 0.5 + 0.5 sqrt(2) - 1.2 = 0.0071 m into it.
  x[slider] = 0;
  x[turner] = M_PI / 4;
  q.set_configuration(x);
  p = q.penetrations(0);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NEAR(p[0].depth, 0.5 + 0.5 * std::sqrt(2.0) - 1.2, 1e-6);
  // A tolerance above the depth reports nothing.
  EXPECT_TRUE(q.penetrations(0.01).empty());
}

// An upper arm on a base and a forearm that can fold back down onto the base.
const char* kFolder = R"(
name: folder
links:
  - {name: base, collision: [{box: [0.2, 0.2, 0.2], origin: {xyz: [0, 0, 0.1]}}], successors: [{name: upper, origin: {xyz: [0, 0, 0.2]}}]}
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 1, inertia: [0.1, 0.1, 0.1, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.3], origin: {xyz: [0, 0, 0.15]}}], successors: [{name: fore, origin: {xyz: [0, 0, 0.3]}}]}
  - {name: fore, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 0.5, com: [0, 0, 0.25], inertia: [0.01, 0.01, 0.001, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.5], origin: {xyz: [0, 0, 0.25]}}]}
bases: [{name: base}]
)";

// Self pairs, the parent and child that never collide, static objects and the ground.
TEST(CollisionQuery, SelfPairsObjectsAndTheGround) {
  const Model m = compile(read_yaml_robot(kFolder, "folder.yaml"));
  // Upright nothing touches but parent and child (left out); folded back onto itself, the
  // forearm reaches into the base.
  sim::CollisionQuery::Pairs self;
  self.self = true;
  sim::CollisionQuery q(m, self);
  EXPECT_TRUE(q.penetrations(0).empty());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.nq);
  // 172 degrees: the forearm hangs from the elbow (z 0.5) down to z 0.005, into the base.
  x[m.joints[m.joint_index("fore")].iq] = 3.0;
  q.set_configuration(x);
  const std::vector<sim::Penetration> p = q.penetrations(0);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(m.bodies[p[0].body_a].name, "base");
  EXPECT_EQ(m.bodies[p[0].body_b].name, "fore");
  // The pair is left out where it touches at rest: none of them touch upright, so only the two
  // pairs one joint apart are (both orders), and base and forearm are not.
  const std::vector<char> rest = sim::self_collision_exclusions(m, -1e-3);
  EXPECT_EQ(std::count(rest.begin(), rest.end(), 1), 4);
  const int n = static_cast<int>(m.bodies.size());
  EXPECT_EQ(rest[m.body_index("base") * n + m.body_index("upper")], 1);
  EXPECT_EQ(rest[m.body_index("upper") * n + m.body_index("fore")], 1);
  EXPECT_EQ(rest[m.body_index("base") * n + m.body_index("fore")], 0);
  // A table the upright arm's elbow sits in, and the ground the base stands on: the base does not
  // move, so only the table counts with moving_only.
  sim::CollisionQuery::Pairs around;
  around.objects = around.ground = around.moving_only = true;
  sim::CollisionQuery t(m, around);
  Geometry table;
  table.kind = Geometry::Kind::Box;
  table.size = Eigen::Vector3d(0.4, 0.4, 0.1);
  t.add_object("table", table, Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.5)));
  t.add_ground(0.05);
  const std::vector<sim::Penetration> hits = t.penetrations(0);
  ASSERT_EQ(hits.size(), 2u);  // upper (0.2 .. 0.5) and fore (0.5 .. 1.0) reach 0.05 into it
  for (const sim::Penetration& h : hits) {
    EXPECT_EQ(h.object, "table");
    EXPECT_FALSE(h.ground);
  }
  EXPECT_NEAR(hits[0].depth, 0.05, 1e-6);
}

// Bodies fixed to each other count as one for "one joint apart": a plate fixed to the base, well
// clear of the upper arm, is left out with it (Bullet alone leaves out only a link and its
// parent), and with the base; the forearm, two joints away, is not.
TEST(CollisionQuery, APlateFixedToTheBaseIsOneJointFromTheUpperArm) {
  const Model m = compile(read_yaml_robot(R"(
name: plated
links:
  - {name: base, collision: [{box: [0.2, 0.2, 0.2], origin: {xyz: [0, 0, 0.1]}}],
     successors: [{name: plate, origin: {xyz: [0.4, 0, 0.1]}}, {name: upper, origin: {xyz: [0, 0, 0.2]}}]}
  - {name: plate, collision: [{box: [0.05, 0.05, 0.05]}]}
  - {name: upper, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 1, inertia: [0.1, 0.1, 0.1, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.3], origin: {xyz: [0, 0, 0.15]}}], successors: [{name: fore, origin: {xyz: [0, 0, 0.3]}}]}
  - {name: fore, joint: {type: revolute, axis: [0, 1, 0]}, inertial: {mass: 0.5, com: [0, 0, 0.25], inertia: [0.01, 0.01, 0.001, 0, 0, 0]},
     collision: [{box: [0.1, 0.1, 0.5], origin: {xyz: [0, 0, 0.25]}}]}
bases: [{name: base}]
)", "plated.yaml"));
  const std::vector<char> out = sim::self_collision_exclusions(m, -1e-3);
  const int n = static_cast<int>(m.bodies.size());
  auto left_out = [&](const char* a, const char* b) {
    const int ia = m.body_index(a), ib = m.body_index(b);
    EXPECT_GE(ia, 0) << a;
    EXPECT_GE(ib, 0) << b;
    return out[ia * n + ib] == 1 && out[ib * n + ia] == 1;
  };
  EXPECT_TRUE(left_out("plate", "upper"));
  EXPECT_TRUE(left_out("plate", "base"));
  EXPECT_FALSE(left_out("plate", "fore"));
  EXPECT_FALSE(left_out("base", "fore"));
}

// In the simulation: with self-collision on (the default), the forearm folding down is stopped
// by the base; with it off, or the pair in self_collision_ignore, it swings through. A name that
// is no link is refused.
TEST(SelfCollision, TheBaseStopsTheFoldingForearmUnlessThePairIsIgnored) {
  const Model m = compile(read_yaml_robot(kFolder, "folder.yaml"));
  const int upper = m.joints[m.joint_index("upper")].iq, fore = m.joints[m.joint_index("fore")].iq;
  // The same joints in every model below (one file, its list of pairs added or not).
  auto fold = [&](const Model& model, const sim::WorldOptions& o) {
    sim::World w(model, o);
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(model.nv);
    tau[fore] = 2.0;  // folds the forearm over, down towards the base
    for (int k = 0; k < 1500; ++k) {
      // The upper arm held upright by a stiff PD.
      tau[upper] = -2000 * w.q()[upper] - 50 * w.v()[upper];
      w.set_torque(tau);
      w.step();
    }
    return w.q()[fore];
  };
  sim::WorldOptions o;
  o.ground = false;
  o.gravity.setZero();
  EXPECT_TRUE(o.self_collision);
  const double stopped = fold(m, o);
  o.self_collision = false;
  const double free = fold(m, o);
  o.self_collision = true;
  // The forearm, at phi = pi - q from hanging straight down from the elbow (z 0.5), crosses the
  // base's top (z 0.2) at 0.3 tan(phi) from the axis; it meets the base (half width 0.1, its own
  // 0.05) once that is below 0.15: tan(phi) < 0.5, q > pi - 0.46 = 2.68 rad (measured 2.66, the
  // boxes' margins).
  EXPECT_GT(free, 2.8);
  EXPECT_LT(stopped, 2.72);
  EXPECT_GT(stopped, 2.6);
  o.self_collision_ignore = {{"base", "fore"}};
  EXPECT_GT(fold(m, o), 2.8);
  sim::World counted(m, o);
  EXPECT_EQ(counted.stats().self_collision_ignored, 3);  // and the two pairs one joint apart
  o.self_collision_ignore = {{"base", "elbow"}};
  test::expect_error([&] { sim::World w(m, o); }, {"folder.yaml", "self_collision_ignore", "no link 'elbow'"});
  // The robot file's own list does the same, and survives writing the file back.
  Chain listed = read_yaml_robot(std::string(kFolder) + "collision: {ignore: [[fore, base]]}\n", "folder.yaml");
  listed = read_yaml_robot(write_yaml_robot(listed, ""), "written.yaml");
  const Model ml = compile(listed);
  ASSERT_EQ(ml.collision_ignore.size(), 1u);
  o.self_collision_ignore.clear();
  sim::World with_list(ml, o);
  EXPECT_EQ(with_list.stats().self_collision_ignored, 3);
  EXPECT_GT(fold(ml, o), 2.8);
}

}  // namespace
}  // namespace klimt
