// CAD models (issue 12): every model of ../shared/cad loads, and its facts hold (the README there),
// checked against computations written here from the files' numbers (not the readers' code).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

#include "io/mesh_file.hpp"
#include "klimt/cad.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "klimt/sim.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;

std::string cad(const std::string& rel) { return std::string(KLIMT_SHARED_CAD) + "/" + rel; }

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Loads quietly: the shared models' own inertia data trip klimt's physical checks (warnings).
Model load(const std::string& path, Chain* chain = nullptr) {
  const WarningHandler previous = set_warning_handler([](const std::string&) {});
  Chain c = load_robot(path);
  Model m = compile(c);
  set_warning_handler(previous);
  if (chain) *chain = c;
  return m;
}

Eigen::Vector3d position(const Model& m, Data& d, const std::string& link) {
  return d.X_WB[static_cast<std::size_t>(m.body_index(link))].translation();
}

const JointInfo& joint_of(const Model& m, const std::string& name) {
  for (const JointInfo& j : m.joints)
    if (j.name == name) return j;
  throw Error("no joint " + name);
}

TEST(CadPa10, JointsAxesAndFramesAgreeWithTheFile) {
  const Model m = load(cad("openhrp3_PA10/pa10.main.wrl"));
  // The file's Joint nodes, their types, axes and translations, scanned from the text.
  const std::string text = slurp(cad("openhrp3_PA10/pa10.main.wrl"));
  const std::regex joint_re(R"(DEF\s+(\w+)\s+Joint\s*\{([^{]*))");
  std::vector<std::string> names;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // the chain is serial, rotations all identity
  Data d(m);
  fk(m, d, Eigen::VectorXd::Zero(m.nq));
  for (auto it = std::sregex_iterator(text.begin(), text.end(), joint_re); it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[1], body = (*it)[2];
    names.push_back(name);
    std::smatch t, a, ty;
    ASSERT_TRUE(std::regex_search(body, t, std::regex(R"(translation\s+(\S+)\s+(\S+)\s+(\S+))"))) << name;
    ASSERT_TRUE(std::regex_search(body, ty, std::regex("\\n\\s*jointType\\s+\"(\\w+)\""))) << name;
    std::smatch rot;  // rotations, where written, turn by 0
    if (std::regex_search(body, rot, std::regex(R"(rotation\s+\S+\s+\S+\s+\S+\s+(\S+))"))) {
      EXPECT_EQ(std::stod(rot[1]), 0) << name;
    }
    // HAND_L and HAND_R hang from J7 (translation 0): same origin as J7.
    if (name != "HAND_R") p += Eigen::Vector3d(std::stod(t[1]), std::stod(t[2]), std::stod(t[3]));
    const std::string type = ty[1];
    EXPECT_LT((position(m, d, name) - p).norm(), 1e-12) << name;
    if (type == "fixed") {
      EXPECT_EQ(name, "BASE");
      continue;
    }
    const JointInfo& j = joint_of(m, name);
    EXPECT_EQ(to_string(j.type), std::string(type == "rotate" ? "revolute" : "prismatic")) << name;
    {
      ASSERT_TRUE(std::regex_search(body, a, std::regex(R"(jointAxis\s+(\S+)\s+(\S+)\s+(\S+))"))) << name;
      EXPECT_LT((j.axis - Eigen::Vector3d(std::stod(a[1]), std::stod(a[2]), std::stod(a[3]))).norm(), 1e-12) << name;
    }
  }
  EXPECT_EQ(names, (std::vector<std::string>{"BASE", "J1", "J2", "J3", "J4", "J5", "J6", "J7", "HAND_L", "HAND_R"}));
  // The README's facts.
  EXPECT_LT(position(m, d, "BASE").norm(), 1e-12);
  EXPECT_LT((position(m, d, "J1") - Eigen::Vector3d(0, 0, 0.2)).norm(), 1e-12);
  // Rotor inertia as armature: gearRatio^2 * rotorInertia (J1: rotorInertia 0.0003).
  std::smatch g;  // the file gives no gearRatio: the PROTO's default, 1
  const std::string after_j1 = text.substr(text.find("DEF J1 Joint"));
  EXPECT_FALSE(std::regex_search(after_j1, g, std::regex(R"(\n\s*gearRatio\s)")));
  const double gear = 1;
  EXPECT_NEAR(joint_of(m, "J1").armature, gear * gear * 0.0003, 1e-15);
}

TEST(CadPa10, MeshesHoldTheFilesTriangles) {
  // 17 IndexedFaceSets, 1,372 triangles in all (the README); every link's mesh is its Joint's
  // shapes, and together they are all of the file's.
  Chain chain;
  load(cad("openhrp3_PA10/pa10.main.wrl"), &chain);
  std::size_t triangles = 0, sets = 0;
  for (const Link& l : chain.links)
    for (const Geometry& g : l.ext.visual) triangles += io::read_mesh_file(g.mesh_path).triangles();
  for (const auto& e : fs::directory_iterator(cad("openhrp3_PA10"))) {
    const std::string t = slurp(e.path().string());
    const std::regex ifs(R"(IndexedFaceSet\s*\{)");
    sets += static_cast<std::size_t>(std::distance(std::sregex_iterator(t.begin(), t.end(), ifs), std::sregex_iterator()));
  }
  EXPECT_EQ(sets, 17u);
  EXPECT_EQ(triangles, 1372u);
  // The whole main file through the same loader: the same triangles.
  EXPECT_EQ(io::read_mesh_file(cad("openhrp3_PA10/pa10.main.wrl")).triangles(), 1372u);
}

TEST(CadSample1, ThirtyJointsWithTheirIds) {
  Chain chain;
  const Model m = load(cad("openhrp3_sample1/sample1.wrl"), &chain);
  ASSERT_EQ(chain.links.size(), 30u);
  EXPECT_EQ(chain.links[0].name, "WAIST");
  EXPECT_EQ(chain.links[0].joint.type, JointType::Floating);  // a free root
  std::vector<int> ids;
  for (const Link& l : chain.links) {
    if (&l == &chain.links[0]) continue;
    EXPECT_EQ(l.joint.type, JointType::Revolute) << l.name;
    ids.push_back(std::stoi(l.ext.extras.at("jointId")));
  }
  std::sort(ids.begin(), ids.end());
  for (int i = 0; i < 29; ++i) EXPECT_EQ(ids[static_cast<std::size_t>(i)], i);
  EXPECT_EQ(m.nv, 29 + 6);
  // All geometry is primitives (Box, Cylinder), tessellated by Coin: every link but the ones
  // without shapes has triangles.
  std::size_t with_mesh = 0;
  for (const Link& l : chain.links) with_mesh += !l.ext.visual.empty();
  EXPECT_GE(with_mesh, 25u);
}

TEST(CadClosedLink, LoopClosesWhereTheReadmeSays) {
  Chain chain;
  const Model m = load(cad("openhrp3_closedlink/closed-link-sample.wrl"), &chain);
  ASSERT_EQ(m.closures.size(), 1u);
  for (const char* j : {"J0", "J1", "J3"}) EXPECT_EQ(joint_of(m, j).type, JointType::Revolute) << j;
  Data d(m);
  fk(m, d, Eigen::VectorXd::Zero(m.nq));
  // J1-local (0.2, 0, 0) = J3-local (0, 0.1, 0) at zero, across the joint axis (type "xy", axis
  // z of J1): by hand from the file, J1 = J0 + (0, 0.1, 0.04) with J0 at (0, 0, 0.12), and J3 at
  // (0.2, 0, 0.12), all in WAIST's frame; the points are (0.2, 0.1, 0.16) and (0.2, 0.1, 0.12).
  const Eigen::Isometry3d& W = d.X_WB[static_cast<std::size_t>(m.body_index("WAIST"))];
  const Eigen::Vector3d a = W.inverse() * (d.X_WB[static_cast<std::size_t>(m.body_index("J1"))] * Eigen::Vector3d(0.2, 0, 0));
  const Eigen::Vector3d b = W.inverse() * (d.X_WB[static_cast<std::size_t>(m.body_index("J3"))] * Eigen::Vector3d(0, 0.1, 0));
  EXPECT_LT((a - Eigen::Vector3d(0.2, 0.1, 0.16)).norm(), 1e-6);
  EXPECT_LT((b - Eigen::Vector3d(0.2, 0.1, 0.12)).norm(), 1e-6);
  EXPECT_LT((a - b).head<2>().norm(), 1e-6);
}

TEST(CadClosedLink, SimulatesWithItsLoopHeld) {
  const Model m = load(cad("openhrp3_closedlink/closed-link-sample.wrl"));
  sim::WorldOptions o;
  o.ground = false;
  sim::World w(m, o);
  // The parallelogram hangs at rest at zero: start it swung by 0.3 rad, which keeps the loop
  // closed (cranks J0 and J3 turn alike, the coupler J1 back by as much).
  Eigen::VectorXd q = m.q_initial;
  q[joint_of(m, "J0").iq] = 0.3;
  q[joint_of(m, "J1").iq] = -0.3;
  q[joint_of(m, "J3").iq] = 0.3;
  w.set_state(q, Eigen::VectorXd::Zero(m.nv));
  EXPECT_LT(w.closure_residual(), 1e-12);
  double worst = 0, moved = 0;
  const Eigen::VectorXd q0 = w.q();
  while (w.time() < 1.0) {
    w.step();
    worst = std::max(worst, w.closure_residual());
    moved = std::max(moved, (w.q() - q0).cwiseAbs().maxCoeff());
  }
  std::cout << "closed-link sample: largest joint excursion " << moved << " rad\n";
  // The four-bar swings under gravity (it passes through zero); its loop is held by the closure row.
  EXPECT_GT(moved, 0.3);
  std::cout << "closed-link sample: largest loop residual over 1 s passive: " << worst << " m\n";
  EXPECT_LT(worst, 1e-6);
}

TEST(CadBarrettWam, ElbowAndWristWhereTheReadmeSays) {
  Chain chain;
  const Model m = load(cad("openrave_BarrettWAM/robots/barrettwam.robot.xml"), &chain);
  int hinges = 0, dependent = 0, fixed = 0;
  for (const Link& l : chain.links) {
    if (l.joint.name.empty()) continue;
    ++hinges;
    dependent += !l.depends.empty();
    fixed += l.joint.type == JointType::Fixed;
  }
  EXPECT_EQ(hinges, 16);
  EXPECT_EQ(dependent, 4);
  EXPECT_EQ(fixed, 1);  // dummyhand, disabled
  EXPECT_EQ(m.nv, 11);
  // The poses by hand from wam7.kinbody.xml: wam1 = wam0 * T(0.22 0.14 0.346) R_x(-90) with wam0 =
  // T(-0.22 -0.14 -0.346); wam2 = wam1 R_x(90); wam3 = wam2 T(0.045 0 0.55) R_x(-90) (OpenRAVE's
  // translation is in the parent's frame, the rotation pre-multiplies); the Elbow joint sits at
  // wam3's origin; wam4 = wam3 T(-0.045 0 0) R_x(90); wam5 = wam4 T(0 0 0.3) R_x(-90).
  auto Rx = [](double deg) { return Eigen::Matrix3d(Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitX())); };
  struct P {
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
  };
  auto then = [](const P& a, const Eigen::Vector3d& t, const Eigen::Matrix3d& R) { return P{a.R * R, a.t + a.R * t}; };
  const P wam0{Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.22, -0.14, -0.346)};
  const P wam1 = then(wam0, Eigen::Vector3d(0.22, 0.14, 0.346), Rx(-90));
  const P wam2 = then(wam1, Eigen::Vector3d::Zero(), Rx(90));
  const P wam3 = then(wam2, Eigen::Vector3d(0.045, 0, 0.55), Rx(-90));
  const P wam4 = then(wam3, Eigen::Vector3d(-0.045, 0, 0), Rx(90));
  const P wam5 = then(wam4, Eigen::Vector3d(0, 0, 0.3), Rx(-90));
  EXPECT_LT((wam3.t - Eigen::Vector3d(0.045, 0, 0.55)).norm(), 1e-12);  // README: the elbow
  EXPECT_NEAR(wam5.t.z(), 0.85, 1e-12);                                   // README: the wrist
  Data d(m);
  fk(m, d, m.q_initial);
  // The Elbow's link (wam4) has its frame on the joint's anchor, wam3's origin.
  EXPECT_LT((position(m, d, "wam4") - wam3.t).norm(), 1e-12);
  EXPECT_LT((position(m, d, "wam5") - wam4.t).norm(), 1e-12);
  EXPECT_NEAR(position(m, d, "wam6").z(), wam5.t.z(), 1e-12);
  // Axes: every arm joint turns about its offsetfrom body's z.
  const Eigen::Vector3d z3 = wam3.R.col(2);
  const auto& elbow = joint_of(m, "Elbow");
  const Eigen::Vector3d axis_W = d.X_WB[static_cast<std::size_t>(elbow.body)].linear() * elbow.axis;
  EXPECT_LT((axis_W - z3).norm(), 1e-12);
  // Finger geometry carries the file's scale factor 0.001.
  const Link* f = chain.find_link("Finger0-1");
  ASSERT_TRUE(f && !f->ext.visual.empty());
  EXPECT_DOUBLE_EQ(f->ext.visual[0].scale.x(), 0.001);
  // models/WAM/... resolve against the folder above robots/.
  EXPECT_EQ(chain.find_link("wam1")->ext.visual[0].mesh_path, fs::path(cad("openrave_BarrettWAM/models/WAM/wam1.iv")).lexically_normal().string());
}

TEST(CadPuma560, DhRowsInMillimetresAndDegrees) {
  const Model m = load(cad("graspit_Puma560/Puma560.xml"));
  ASSERT_EQ(m.nv, 6);
  // Standard DH, Rz(theta) Tz(d) Tx(a) Rx(alpha), the README's a2, d3, a3, d4 (mm) and the
  // file's alphas (90, 0, -90, 90, -90, 0 degrees).
  const double a[6] = {0, 431.8, 20.3, 0, 0, 0}, dd[6] = {0, 0, 149.0, 431.8, 0, 0},
               alpha[6] = {90, 0, -90, 90, -90, 0};
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(m, rng);
    Data d(m);
    fk(m, d, q);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 6; ++i) {
      // Joint i turns about z of frame i (the frame before its row).
      const std::string link = "puma" + std::to_string(i + 1);
      EXPECT_LT((position(m, d, link) - X.translation()).norm(), 1e-12) << link;
      X = X * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(0, 0, dd[i] / 1000) *
          Eigen::Translation3d(a[i] / 1000, 0, 0) * Eigen::AngleAxisd(alpha[i] * M_PI / 180, Eigen::Vector3d::UnitX());
    }
    EXPECT_LT((d.X_WF[0].matrix() - X.matrix()).norm(), 1e-12);
  }
  // Mass properties as GraspIt reads them (src/body.cpp, DynamicBody::loadFromXml and
  // computeDefaultInertiaMatrix, which "assumes unity mass"): <mass> in grams, <cog> in mm,
  // <inertia_matrix> per unit mass in mm^2 about the cog. puma1.xml: 13000 g, 35000 mm^2 on the
  // diagonal, so 13 kg and 13 * 0.035 = 0.455 kg m^2 (a radius of gyration of 187 mm).
  const Body& link1 = m.bodies[m.body_index("puma1")];
  EXPECT_NEAR(link1.mass, 13.0, 1e-12);
  EXPECT_NEAR(link1.inertia(0, 0), 0.455, 1e-12);
  EXPECT_NEAR(link1.inertia(2, 2), 0.455, 1e-12);
}

// klimt convert to URDF and back: the same FK to 1e-9.
class CadConvert : public ::testing::TestWithParam<const char*> {};
TEST_P(CadConvert, UrdfRoundTripKeepsFk) {
  Chain chain;
  const Model m = load(cad(GetParam()), &chain);
  test::TempDir dir("klimt-cad");
  const std::string urdf = (dir / "robot.urdf").string();
  save_robot(chain, urdf);
  const Model back = load(urdf);
  ASSERT_EQ(back.nv, m.nv);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(m, rng);
    Data a(m), b(back);
    fk(m, a, q);
    fk(back, b, q);
    for (const Link& l : chain.links) {
      const int ia = m.body_index(l.name), ib = back.body_index(l.name);
      ASSERT_GE(ib, 0) << l.name;
      EXPECT_LT((a.X_WB[static_cast<std::size_t>(ia)].matrix() - b.X_WB[static_cast<std::size_t>(ib)].matrix()).norm(), 1e-9)
          << l.name;
    }
  }
}
INSTANTIATE_TEST_SUITE_P(Models, CadConvert,
                         ::testing::Values("openhrp3_PA10/pa10.main.wrl", "openrave_BarrettWAM/robots/barrettwam.robot.xml",
                                           "graspit_Puma560/Puma560.xml"));

}  // namespace
}  // namespace klimt
