// The project's own robots and grippers: they load without any warning, survive a YAML round
// trip, and their kinematics holds published facts.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

using AssetsTest = test::Fixture;

std::vector<std::string> asset_files() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::source_path("assets")))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

TEST_F(AssetsTest, EveryAssetLoadsWithoutWarningsAndRoundTrips) {
  const std::vector<std::string> files = asset_files();
  EXPECT_GE(files.size(), 9u);
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const Chain c = load_robot(f);
    const Model m = compile(c);
    EXPECT_GT(m.nv, 0);
    const Chain back = read_yaml_robot(write_yaml_robot(c, std::filesystem::path(f).parent_path().string()), f);
    EXPECT_TRUE(equal(c, back));
    const Model mb = compile(back);
    Data da(m), db(mb);
    std::mt19937 rng(5);
    for (int t = 0; t < 10; ++t) {
      const Eigen::VectorXd q = test::random_configuration(m, rng);
      fk(m, da, q);
      fk(mb, db, q);
      for (size_t k = 0; k < m.frames.size(); ++k)
        EXPECT_LT((da.X_WF[k].matrix() - db.X_WF[k].matrix()).norm(), 1e-12);
    }
  }
}

TEST_F(AssetsTest, Puma560MatchesItsDhTable) {
  const Model m = compile(load_robot(test::source_path("assets/robots/puma560.yaml")));
  ASSERT_EQ(m.nq, 6);
  Data d(m);
  const int tool = m.frame_index("tool0");
  ASSERT_GE(tool, 0);
  // q = 0: x = a2 + a3, y = -d3, z = d4 (Corke's toolbox, "qz" pose).
  fk(m, d, Eigen::VectorXd::Zero(6));
  EXPECT_LT((d.X_WF[tool].translation() - Eigen::Vector3d(0.4318 + 0.0203, -0.15005, 0.4318)).norm(), 1e-12);
  // The "qr" pose (0, pi/2, -pi/2, 0, 0, 0): arm straight up.
  Eigen::VectorXd qr(6);
  qr << 0, M_PI / 2, -M_PI / 2, 0, 0, 0;
  fk(m, d, qr);
  EXPECT_LT((d.X_WF[tool].translation() - Eigen::Vector3d(0.0203, -0.15005, 0.4318 + 0.4318)).norm(), 1e-12);
}

TEST_F(AssetsTest, FourFingerGripperHasOneIndependentJoint) {
  const Model m = compile(load_robot(test::source_path("assets/grippers/four_finger.yaml")));
  EXPECT_EQ(m.nq, 1);
  EXPECT_EQ(m.couplings.size(), 7u);
  for (const Coupling& c : m.couplings) EXPECT_TRUE(c.linear);
  ASSERT_GE(m.frame_index("grasp_center"), 0);
  EXPECT_EQ(m.frames[m.frame_index("grasp_center")].kind, EndEffectorKind::VTCP);
}

TEST_F(AssetsTest, ArmsCarryTheGripperOnTheirRtcp) {
  const Chain gripper = load_robot(test::source_path("assets/grippers/four_finger.yaml"));
  for (const auto& [file, rtcp] : std::vector<std::pair<std::string, std::string>>{
           {"assets/robots/industrial6.yaml", "flange"},
           {"assets/robots/puma560.yaml", "tool0"},
           {"assets/robots/seven_dof.yaml", "tool0"},
           {"assets/robots/mobile_manipulator.yaml", "tool0"}}) {
    SCOPED_TRACE(file);
    const Chain arm = load_robot(test::source_path(file));
    const Model ma = compile(arm);
    const Model k = compile(mount(arm, rtcp, gripper));
    EXPECT_EQ(k.nq, ma.nq + 1);
    Data da(ma), dk(k);
    fk(ma, da, ma.q_initial);
    fk(k, dk, k.q_initial);
    // The gripper's palm sits exactly at the arm's RTCP.
    EXPECT_LT((dk.X_WB[k.body_index("palm")].matrix() - da.X_WF[ma.frame_index(rtcp)].matrix()).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace klimt
