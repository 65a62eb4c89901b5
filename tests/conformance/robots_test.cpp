// Conformance: every real robot listed in ../shared/robots/README.md loads, compiles, has the
// independent dof and couplings the table gives, and every mesh it names resolves to a file.
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "klimt/chain.hpp"
#include "klimt/error.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

#ifndef KLIMT_SHARED_ROBOTS
#error "KLIMT_SHARED_ROBOTS must name the shared robots folder (see tests/CMakeLists.txt)"
#endif

namespace {

namespace fs = std::filesystem;

struct RobotRow {
  std::string name;
  std::string urdf;  ///< relative to KLIMT_SHARED_ROBOTS
  int dof = 0;       ///< revolute, continuous and prismatic joints, mimic ones included
  int mimic = 0;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

/// The rows of the README's table: | robot | URDF | dof | mimic | meshes | what to watch |
std::vector<RobotRow> read_table() {
  std::vector<RobotRow> rows;
  std::ifstream in(std::string(KLIMT_SHARED_ROBOTS) + "/README.md");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("|", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) cells.push_back(trim(cell));
    if (cells.size() < 4 || cells[1].size() < 5 ||
        cells[1].compare(cells[1].size() - 5, 5, ".urdf") != 0) {
      continue;  // the header and the separator
    }
    try {
      rows.push_back(RobotRow{cells[0], cells[1], std::stoi(cells[2]), std::stoi(cells[3])});
    } catch (const std::exception&) {
      ADD_FAILURE() << "README row not understood: " << line;
    }
  }
  return rows;
}

/// Keeps the (expected) warnings of real files out of the test output.
class QuietWarnings {
 public:
  QuietWarnings()
      : previous_(klimt::set_warning_handler([this](const std::string& m) { list.push_back(m); })) {
  }
  ~QuietWarnings() { klimt::set_warning_handler(previous_); }
  std::vector<std::string> list;

 private:
  klimt::WarningHandler previous_;
};

class Robots : public testing::TestWithParam<RobotRow> {};

TEST(RobotsTable, ListsTheRobots) {
  const std::vector<RobotRow> rows = read_table();
  EXPECT_GE(rows.size(), 7u) << "README table of " << KLIMT_SHARED_ROBOTS;
}

TEST_P(Robots, LoadsCompilesAndResolvesMeshes) {
  const RobotRow& row = GetParam();
  const std::string path = std::string(KLIMT_SHARED_ROBOTS) + "/" + row.urdf;
  ASSERT_TRUE(fs::is_regular_file(path)) << path;
  QuietWarnings warnings;

  klimt::Chain chain;
  try {
    chain = klimt::load_robot(path);
  } catch (const klimt::Error& e) {
    FAIL() << e.what();
  }
  EXPECT_EQ(chain.source, path);
  ASSERT_EQ(chain.bases.size(), 1u);

  int dof = 0, dependent = 0;
  for (const klimt::Link& l : chain.links) {
    if (klimt::is_scalar(l.joint.type)) ++dof;
    if (!l.depends.empty()) ++dependent;
  }
  EXPECT_EQ(dof, row.dof);
  EXPECT_EQ(dependent, row.mimic);

  klimt::Model model;
  try {
    model = klimt::compile(chain);
  } catch (const klimt::Error& e) {
    FAIL() << e.what();
  }
  EXPECT_EQ(model.nv, row.dof - row.mimic);
  EXPECT_EQ(static_cast<int>(model.couplings.size()), row.mimic);
  EXPECT_EQ(model.nv_all, row.dof);

  int meshes = 0;
  for (const klimt::Link& l : chain.links) {
    for (const auto* list : {&l.ext.visual, &l.ext.collision}) {
      for (const klimt::Geometry& g : *list) {
        if (g.kind != klimt::Geometry::Kind::Mesh) continue;
        ++meshes;
        EXPECT_FALSE(g.mesh_path.empty()) << l.name << ": " << g.mesh_uri;
        EXPECT_TRUE(fs::path(g.mesh_path).is_absolute()) << g.mesh_path;
        EXPECT_TRUE(fs::is_regular_file(g.mesh_path))
            << l.name << ": " << g.mesh_uri << " -> " << g.mesh_path;
      }
    }
  }
  EXPECT_GT(meshes, 0);
}

// URDF -> Chain -> URDF gives an equal chain and the same FK at random configurations.
TEST_P(Robots, UrdfRoundTripKeepsChainAndFk) {
  const RobotRow& row = GetParam();
  QuietWarnings warnings;
  const std::string path = std::string(KLIMT_SHARED_ROBOTS) + "/" + row.urdf;
  const klimt::Chain chain = klimt::load_robot(path);
  const std::string text = klimt::write_urdf(chain, fs::path(path).parent_path().string());
  const klimt::Chain back = klimt::read_urdf(text, path);
  EXPECT_TRUE(klimt::equal(chain, back));
  EXPECT_EQ(klimt::write_urdf(back, fs::path(path).parent_path().string()), text);  // stable
  const klimt::Model a = klimt::compile(chain), b = klimt::compile(back);
  ASSERT_EQ(a.nq, b.nq);
  klimt::Data da(a), db(b);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = klimt::test::random_configuration(a, rng);
    klimt::fk(a, da, q);
    klimt::fk(b, db, q);
    for (size_t k = 0; k < a.bodies.size(); ++k)
      ASSERT_LT((da.X_WB[k].matrix() - db.X_WB[k].matrix()).cwiseAbs().maxCoeff(), 1e-12) << a.bodies[k].name;
  }
}

// Facts of particular files that the reader must get right.
TEST(RobotFacts, AbbEffortZeroMeansNoEffortLimit) {
  QuietWarnings warnings;
  const klimt::Chain c = klimt::load_robot(std::string(KLIMT_SHARED_ROBOTS) +
                                           "/abb_irb120/abb_irb120_support/urdf/irb120_3_58.urdf");
  int joints = 0;
  for (const klimt::Link& l : c.links) {
    if (!klimt::is_scalar(l.joint.type)) continue;
    ++joints;
    EXPECT_FALSE(l.ext.limits.effort.has_value()) << l.joint_name();
    EXPECT_TRUE(l.ext.limits.velocity.has_value()) << l.joint_name();
    EXPECT_TRUE(l.ext.limits.lower && l.ext.limits.upper) << l.joint_name();
  }
  EXPECT_EQ(joints, 6);
  EXPECT_FALSE(warnings.list.empty());  // each degenerate effort is reported
}

TEST(RobotFacts, MinitaurKneesHaveNoPositionLimits) {
  QuietWarnings warnings;
  const klimt::Chain c =
      klimt::load_robot(std::string(KLIMT_SHARED_ROBOTS) + "/minitaur/quadruped/minitaur.urdf");
  int knees = 0;
  for (const klimt::Link& l : c.links) {
    if (l.joint_name().rfind("knee_", 0) != 0) continue;
    ++knees;
    EXPECT_EQ(l.joint.type, klimt::JointType::Revolute);
    EXPECT_FALSE(l.ext.limits.lower || l.ext.limits.upper) << l.joint_name();
  }
  EXPECT_EQ(knees, 8);
}

TEST(RobotFacts, PandaFingerMimicsTheOther) {
  QuietWarnings warnings;
  const klimt::Chain c = klimt::load_robot(
      std::string(KLIMT_SHARED_ROBOTS) +
      "/franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf");
  const klimt::Link* finger2 = c.find_joint("panda_finger_joint2");
  ASSERT_NE(finger2, nullptr);
  ASSERT_EQ(finger2->depends.on.size(), 1u);
  const klimt::Link* finger1 = c.find_link(finger2->depends.on[0]);
  ASSERT_NE(finger1, nullptr);
  EXPECT_EQ(finger1->joint_name(), "panda_finger_joint1");
  EXPECT_EQ(finger2->depends.multiplier, 1.0);
  EXPECT_EQ(finger2->depends.offset, 0.0);
}

// Printed in test logs instead of the row's bytes.
void PrintTo(const RobotRow& row, std::ostream* os) { *os << row.name; }

std::string test_name(const testing::TestParamInfo<RobotRow>& info) {
  std::string n = info.param.name;
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(SharedRobots, Robots, testing::ValuesIn(read_table()), test_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(Robots);

}  // namespace

// The DH facts of ../shared/robots/README.md, through both the maker's URDF and klimt's
// dh_table file, at random configurations inside the limits (fixed seed).
namespace {

struct DhFact {
  const char* name;
  const char* urdf;
  const char* dh_file;
  const char* from;  ///< URDF link the DH base frame is
  const char* to;    ///< URDF link the DH end effector is
  const char* ee;
};

void PrintTo(const DhFact& fact, std::ostream* os) { *os << fact.name; }

class DhFacts : public testing::TestWithParam<DhFact> {};

TEST_P(DhFacts, UrdfAndDhTableAgreeTo1e9) {
  const DhFact& f = GetParam();
  klimt::set_warning_handler([](const std::string&) {});
  const klimt::Model urdf = klimt::compile(klimt::load_robot(std::string(KLIMT_SHARED_ROBOTS) + "/" + f.urdf));
  const klimt::Model dh = klimt::compile(klimt::load_robot(std::string(KLIMT_SOURCE_DIR) + "/" + f.dh_file));
  klimt::set_warning_handler({});
  const int from = urdf.body_index(f.from), to = urdf.body_index(f.to), ee = dh.frame_index(f.ee);
  ASSERT_GE(from, 0);
  ASSERT_GE(to, 0);
  ASSERT_GE(ee, 0);
  klimt::Data du(urdf), dd(dh);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd qd = klimt::test::random_configuration(dh, rng);
    // The same arm joints, by position in the chain, in the URDF (fingers keep their values).
    Eigen::VectorXd qu = urdf.q_initial;
    for (int i = 0; i < dh.nq; ++i) qu[i] = qd[i];
    klimt::fk(urdf, du, qu);
    klimt::fk(dh, dd, qd);
    const Eigen::Isometry3d X_urdf = du.X_WB[from].inverse() * du.X_WB[to];
    const Eigen::Isometry3d X_dh = dd.X_WF[ee];
    EXPECT_LT((X_urdf.matrix() - X_dh.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(
    SharedRobots, DhFacts,
    testing::Values(DhFact{"ur5", "ur5/ur_description/urdf/ur5.urdf", "assets/robots/ur5_dh.yaml", "base", "tool0", "tool0"},
                    DhFact{"panda", "franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf",
                           "assets/robots/panda_dh.yaml", "panda_link0", "panda_link8", "flange"}),
    [](const testing::TestParamInfo<DhFact>& info) { return std::string(info.param.name); });

}  // namespace
