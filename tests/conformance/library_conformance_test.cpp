// The catalogue's arms that also exist in ../shared/robots: their flange (or last joint frame)
// agrees with the maker's URDF at random configurations to 1 mm, after the two base frames are
// aligned by a rigid fit (the URDFs put their base frames where their authors liked).
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/library.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

struct Pair {
  std::string entry, entry_frame, urdf, urdf_frame;
};
// How ctest names the cases (gtest would print the struct's bytes).
void PrintTo(const Pair& p, std::ostream* os) { *os << p.entry << " vs " << p.urdf; }

// The rigid transform X (rotation R, translation t) that minimises sum |R a_i + t - b_i|^2
// (Kabsch/Horn: the SVD of the cross-covariance of the centred point sets).
Eigen::Isometry3d fit(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) ca += a[i], cb += b[i];
  ca /= static_cast<double>(a.size());
  cb /= static_cast<double>(b.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) H += (a[i] - ca) * (b[i] - cb).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;  // no reflection
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = svd.matrixV() * D * svd.matrixU().transpose();
  X.translation() = cb - X.linear() * ca;
  return X;
}

class LibraryVsUrdf : public ::testing::TestWithParam<Pair> {};

TEST_P(LibraryVsUrdf, FlangeAgreesToOneMillimetre) {
  const Pair& p = GetParam();
  const Model lib = compile(load_robot("library:" + p.entry));
  const Model urdf = compile(load_robot(test::robot_path(p.urdf)));
  const FrameId fl = require_frame(lib, p.entry_frame), fu = require_frame(urdf, p.urdf_frame);
  Data dl(lib), du(urdf);
  std::mt19937 rng(11);
  std::vector<Eigen::Vector3d> a, b;
  // The same joint values in the same order (the arm's joints come first in both; the URDF's
  // extra joints, such as the Panda's fingers, keep their initial values).
  for (int s = 0; s < 60; ++s) {
    const Eigen::VectorXd q = test::random_configuration(lib, rng);
    Eigen::VectorXd qu = urdf.q_initial;
    qu.head(lib.nq) = q;
    fk(lib, dl, q);
    fk(urdf, du, qu);
    a.push_back(frame_pose(dl, fl).translation());
    b.push_back(frame_pose(du, fu).translation());
  }
  // Fit on the first half, check on the second: a fit cannot hide a wrong kinematic table.
  const std::vector<Eigen::Vector3d> a_fit(a.begin(), a.begin() + 30), b_fit(b.begin(), b.begin() + 30);
  const Eigen::Isometry3d X = fit(a_fit, b_fit);
  double worst = 0;
  for (std::size_t i = 30; i < a.size(); ++i) worst = std::max(worst, (X * a[i] - b[i]).norm());
  EXPECT_LT(worst, 1e-3) << p.entry << " vs " << p.urdf;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", worst);
  RecordProperty("worst_m", buf);
}

INSTANTIATE_TEST_SUITE_P(
    Shared, LibraryVsUrdf,
    ::testing::Values(Pair{"ur5", "flange", "ur5/ur_description/urdf/ur5.urdf", "tool0"},
                      Pair{"panda", "flange", "franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf",
                           "panda_link8"},
                      Pair{"iiwa14", "link7", "kuka_iiwa_bullet/kuka_iiwa/model.urdf", "lbr_iiwa_link_7"},
                      Pair{"irb120", "flange", "abb_irb120/abb_irb120_support/urdf/irb120_3_58.urdf", "link_6"}),
    [](const ::testing::TestParamInfo<Pair>& i) { return i.param.entry; });

// The fit is not free to explain anything: the UR5e's table against the UR5's URDF is off by
// centimetres.
TEST(LibraryVsUrdfFit, SeesADifferentRobot) {
  const Model lib = compile(load_robot("library:ur5e"));
  const Model urdf = compile(load_robot(test::robot_path("ur5/ur_description/urdf/ur5.urdf")));
  Data dl(lib), du(urdf);
  std::mt19937 rng(11);
  std::vector<Eigen::Vector3d> a, b;
  for (int s = 0; s < 40; ++s) {
    const Eigen::VectorXd q = test::random_configuration(lib, rng);
    fk(lib, dl, q);
    fk(urdf, du, q);
    a.push_back(frame_pose(dl, require_frame(lib, "flange")).translation());
    b.push_back(frame_pose(du, require_frame(urdf, "tool0")).translation());
  }
  const Eigen::Isometry3d X = fit(a, b);
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, (X * a[i] - b[i]).norm());
  EXPECT_GT(worst, 0.01);
}

}  // namespace
}  // namespace klimt
