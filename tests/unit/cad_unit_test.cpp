// The CAD readers (issue 12) on small files written here: mass properties of closed meshes
// against closed forms, the scene-graph reader's errors, Inline files, gzip, import with a map,
// CAD nodes as visuals of a YAML robot.
#include <gtest/gtest.h>
#include <zlib.h>

#include <Eigen/Dense>
#include <cmath>
#include <fstream>
#include <cctype>

#include "io/mesh_file.hpp"
#include "klimt/cad.hpp"
#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/model.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;

void put(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// A box a x b x c centred at c0, as a VRML97 IndexedFaceSet (outward, counter-clockwise).
std::string box_ifs(double a, double b, double c, const Eigen::Vector3d& c0) {
  std::string pts;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d p = c0 + Eigen::Vector3d((i & 1 ? 0.5 : -0.5) * a, (i & 2 ? 0.5 : -0.5) * b, (i & 4 ? 0.5 : -0.5) * c);
    pts += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + ", ";
  }
  return "Shape { geometry IndexedFaceSet { coord Coordinate { point [ " + pts +
         " ] } coordIndex [ 0 2 3 1 -1, 4 5 7 6 -1, 0 1 5 4 -1, 2 6 7 3 -1, 0 4 6 2 -1, 1 3 7 5 -1 ] } }";
}

TEST(CadMass, BoxMatchesTheClosedForm) {
  test::TempDir dir("klimt-cad");
  // Edge lengths and centre exact in binary: the float storage loses nothing.
  const double a = 0.5, b = 0.25, c = 0.125, rho = 2700;
  put(dir / "box.wrl", "#VRML V2.0 utf8\n" + box_ifs(a, b, c, Eigen::Vector3d(0.25, -0.5, 1)));
  const io::MeshData m = io::read_mesh_file((dir / "box.wrl").string());
  ASSERT_TRUE(io::is_closed(m));
  const io::SolidProperties p = io::solid_properties(m, rho);
  const double mass = rho * a * b * c;
  EXPECT_NEAR(p.volume, a * b * c, 1e-9 * a * b * c);
  EXPECT_NEAR(p.mass, mass, 1e-9 * mass);
  EXPECT_LT((p.com - Eigen::Vector3d(0.25, -0.5, 1)).norm(), 1e-9);
  const Eigen::Vector3d I(mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.inertia(i, i), I[i], 1e-9 * I[i]) << i;
  EXPECT_LT(std::abs(p.inertia(0, 1)) + std::abs(p.inertia(0, 2)) + std::abs(p.inertia(1, 2)), 1e-9 * I.minCoeff());
}

TEST(CadMass, CylinderMeshMatchesThePrismClosedForm) {
  // A 48-sided cylinder mesh (radius 0.1, height 0.3, along z). The closed form is that of the
  // prism over the polygon the file holds (Green's theorem over its float-rounded corners), which
  // tends to the cylinder's as the sides grow: the mesh code integrates tetrahedra instead.
  test::TempDir dir("klimt-cad");
  const int n = 48;
  const double r = 0.1, h = 0.3, rho = 1000;
  std::vector<Eigen::Vector2d> poly;
  std::string pts, idx;
  for (int k = 0; k < n; ++k) {
    const float x = static_cast<float>(r * std::cos(2 * M_PI * k / n)), y = static_cast<float>(r * std::sin(2 * M_PI * k / n));
    poly.emplace_back(x, y);
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g, %.9g %.9g %.9g, ", x, y, -h / 2, x, y, h / 2);
    pts += buf;
  }
  for (int k = 0; k < n; ++k) {
    const int k1 = (k + 1) % n;
    idx += std::to_string(2 * k) + " " + std::to_string(2 * k1) + " " + std::to_string(2 * k1 + 1) + " " + std::to_string(2 * k + 1) + " -1, ";
  }
  std::string top, bottom;
  for (int k = 0; k < n; ++k) top += std::to_string(2 * k + 1) + " ";
  for (int k = n - 1; k >= 0; --k) bottom += std::to_string(2 * k) + " ";
  put(dir / "cyl.wrl", "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ " + pts +
                           " ] } coordIndex [ " + idx + top + "-1, " + bottom + "-1 ] } }");
  const io::MeshData m = io::read_mesh_file((dir / "cyl.wrl").string());
  ASSERT_TRUE(io::is_closed(m));
  const io::SolidProperties p = io::solid_properties(m, rho);
  // Polygon area, centroid and second moments (Ixx = int y^2, Iyy = int x^2, Ixy = int xy).
  double A = 0, cx = 0, cy = 0, Sxx = 0, Syy = 0, Sxy = 0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector2d& u = poly[static_cast<std::size_t>(k)];
    const Eigen::Vector2d& v = poly[static_cast<std::size_t>((k + 1) % n)];
    const double cr = u.x() * v.y() - v.x() * u.y();
    A += cr / 2;
    cx += (u.x() + v.x()) * cr / 6;
    cy += (u.y() + v.y()) * cr / 6;
    Syy += (u.x() * u.x() + u.x() * v.x() + v.x() * v.x()) * cr / 12;
    Sxx += (u.y() * u.y() + u.y() * v.y() + v.y() * v.y()) * cr / 12;
    Sxy += (u.x() * v.y() + 2 * u.x() * u.y() + 2 * v.x() * v.y() + v.x() * u.y()) * cr / 24;
  }
  cx /= A;
  cy /= A;
  const double hd = static_cast<float>(h / 2) * 2.0;  // the file's height (float corners)
  const double mass = rho * A * hd;
  // About the centroid: parallel axes in the plane, the height's own term along z.
  const double sxx = Sxx - A * cy * cy, syy = Syy - A * cx * cx, sxy = Sxy - A * cx * cy;
  const double Ixx = rho * (hd * sxx + A * hd * hd * hd / 12), Iyy = rho * (hd * syy + A * hd * hd * hd / 12),
               Izz = rho * hd * (sxx + syy), Ixy = -rho * hd * sxy;
  EXPECT_NEAR(p.mass, mass, 1e-9 * mass);
  EXPECT_NEAR(p.inertia(0, 0), Ixx, 1e-9 * Ixx);
  EXPECT_NEAR(p.inertia(1, 1), Iyy, 1e-9 * Iyy);
  EXPECT_NEAR(p.inertia(2, 2), Izz, 1e-9 * Izz);
  EXPECT_NEAR(p.inertia(0, 1), Ixy, 1e-9 * Izz);
  // And the cylinder's own closed form, to the polygon's approximation (1 - sin(2pi/n)/(2pi/n)).
  EXPECT_NEAR(p.mass, rho * M_PI * r * r * h, 3e-3 * p.mass);
  EXPECT_NEAR(p.inertia(2, 2), p.mass * r * r / 2, 3e-3 * p.inertia(2, 2));
}

TEST(CadReader, SyntaxErrorNamesFileLineAndColumn) {
  test::TempDir dir("klimt-cad");
  put(dir / "bad.wrl", "#VRML V2.0 utf8\nTransform {\n  children [\n    Shape { geometry Box { size 1 1 } }\n  ]\n}\n");
  test::expect_error([&] { io::read_mesh_file((dir / "bad.wrl").string()); }, {(dir / "bad.wrl").string() + ":4:"});
  try {
    io::read_mesh_file((dir / "bad.wrl").string());
  } catch (const Error& e) {
    // FILE:4:COLUMN: (no std::regex here: GCC 12 warns inside <regex> under the sanitizers)
    const std::string msg = e.what();
    const std::size_t at = msg.find(":4:");
    ASSERT_NE(at, std::string::npos) << msg;
    std::size_t i = at + 3;
    while (i < msg.size() && std::isdigit(static_cast<unsigned char>(msg[i]))) ++i;
    EXPECT_GT(i, at + 3) << msg;
    EXPECT_EQ(msg.compare(i, 2, ": "), 0) << msg;
  }
}

TEST(CadReader, InlinesHeaderlessGzipAndCycles) {
  test::TempDir dir("klimt-cad");
  fs::create_directories(dir / "parts");
  // A headerless part (as the PA10's), in a subfolder, reached through a relative Inline; the
  // same DEF name in both files (each file its own scope).
  put(dir / "parts" / "p.wrl", "DEF A Transform { translation 1 0 0 children [ " + box_ifs(1, 1, 1, Eigen::Vector3d::Zero()) + " ] }");
  put(dir / "main.wrl", "#VRML V2.0 utf8\nDEF A Transform { translation 0 0 5 children [ Inline { url \"parts/p.wrl\" } ] }\n");
  const io::MeshData all = io::read_mesh_file((dir / "main.wrl").string());
  EXPECT_EQ(all.triangles(), 12u);
  Eigen::AlignedBox3f box;
  for (const auto& p : all.positions) box.extend(p);
  EXPECT_LT((box.center() - Eigen::Vector3f(1, 0, 5)).norm(), 1e-6);
  // main.wrl#A: the node's own frame (its children's): the inner translation only.
  const io::MeshData a = io::read_mesh_file((dir / "main.wrl").string() + "#A");
  box.setEmpty();
  for (const auto& p : a.positions) box.extend(p);
  EXPECT_LT((box.center() - Eigen::Vector3f(1, 0, 0)).norm(), 1e-6);
  // gzip-compressed.
  {
    const std::string text = "#VRML V2.0 utf8\n" + box_ifs(2, 2, 2, Eigen::Vector3d::Zero());
    gzFile f = gzopen((dir / "z.wrl.gz").c_str(), "wb");
    gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
    gzclose(f);
  }
  EXPECT_EQ(io::read_mesh_file((dir / "z.wrl.gz").string()).triangles(), 12u);
  // A missing Inline and a cycle name the chain of files.
  put(dir / "missing.wrl", "#VRML V2.0 utf8\nInline { url \"nothere.wrl\" }\n");
  test::expect_error([&] { io::read_mesh_file((dir / "missing.wrl").string()); },
                     {"missing.wrl:2: Inline 'nothere.wrl' not found", "missing.wrl -> "});
  put(dir / "c1.wrl", "#VRML V2.0 utf8\nInline { url \"c2.wrl\" }\n");
  put(dir / "c2.wrl", "#VRML V2.0 utf8\nInline { url \"c1.wrl\" }\n");
  test::expect_error([&] { io::read_mesh_file((dir / "c1.wrl").string()); },
                     {"Inline cycle: ", "c1.wrl -> ", "c2.wrl -> ", "c1.wrl"});
  // VRML 1.0's WWWInline: read as Inline is (relative to the including file, missing files and
  // cycles named with the chain of files).
  put(dir / "parts" / "cube1.wrl", "#VRML V1.0 ascii\nSeparator { Cube { width 2 height 2 depth 2 } }\n");
  put(dir / "v1.wrl", "#VRML V1.0 ascii\nSeparator { Translation { translation 0 3 0 }\n  WWWInline { name \"parts/cube1.wrl\" } }\n");
  const io::MeshData v1 = io::read_mesh_file((dir / "v1.wrl").string());
  EXPECT_EQ(v1.triangles(), 12u);
  box.setEmpty();
  for (const auto& p : v1.positions) box.extend(p);
  EXPECT_LT((box.center() - Eigen::Vector3f(0, 3, 0)).norm(), 1e-6);
  EXPECT_LT((box.sizes() - Eigen::Vector3f(2, 2, 2)).norm(), 1e-6);
  put(dir / "v1missing.wrl", "#VRML V1.0 ascii\nSeparator {\n WWWInline { name \"gone.wrl\" } }\n");
  test::expect_error([&] { io::read_mesh_file((dir / "v1missing.wrl").string()); },
                     {"v1missing.wrl:3: Inline 'gone.wrl' not found", "v1missing.wrl -> "});
  put(dir / "w1.wrl", "#VRML V1.0 ascii\nSeparator { WWWInline { name \"w2.wrl\" } }\n");
  put(dir / "w2.wrl", "#VRML V1.0 ascii\nSeparator { WWWInline { name \"w1.wrl\" } }\n");
  test::expect_error([&] { io::read_mesh_file((dir / "w1.wrl").string()); }, {"Inline cycle: ", "w1.wrl -> ", "w2.wrl -> "});
  // Inventor's File {} (read by Coin itself): Units apply; a cycle is refused before Coin follows it.
  put(dir / "mm.iv", "#Inventor V2.1 ascii\nSeparator { Units { units MILLIMETERS } DEF C Cube { width 10 height 20 depth 30 } }\n");
  put(dir / "inv.iv", "#Inventor V2.1 ascii\nSeparator { File { name \"mm.iv\" } }\n");
  box.setEmpty();
  for (const auto& p : io::read_mesh_file((dir / "inv.iv").string()).positions) box.extend(p);
  EXPECT_LT((box.sizes() - Eigen::Vector3f(0.01f, 0.02f, 0.03f)).norm(), 1e-7);
  put(dir / "f1.iv", "#Inventor V2.1 ascii\nSeparator { File { name \"f2.iv\" } }\n");
  put(dir / "f2.iv", "#Inventor V2.1 ascii\nSeparator { File { name \"f1.iv\" } }\n");
  test::expect_error([&] { io::read_mesh_file((dir / "f1.iv").string()); }, {"f2.iv:2: File cycle: ", "f1.iv -> ", "f2.iv -> "});
  // An unknown node name.
  test::expect_error([&] { io::read_mesh_file((dir / "main.wrl").string() + "#B"); }, {"no node named 'B'"});
}

// A minimal OpenHRP file: the PROTOs the loaders match by name, then a Humanoid.
std::string openhrp(const std::string& body, const std::string& extra = "") {
  return R"(#VRML V2.0 utf8
PROTO Joint [ exposedField SFVec3f translation 0 0 0 exposedField SFRotation rotation 0 0 1 0
  exposedField MFNode children [] exposedField SFString jointType "" exposedField SFVec3f jointAxis 0 0 1
  exposedField MFFloat ulimit [] exposedField MFFloat llimit [] exposedField SFInt32 jointId -1
  exposedField SFFloat gearRatio 1 exposedField SFFloat rotorInertia 0 ]
{ Transform { translation IS translation rotation IS rotation children IS children } }
PROTO Segment [ exposedField SFFloat mass 0 exposedField SFVec3f centerOfMass 0 0 0
  exposedField MFFloat momentsOfInertia [ 0 0 0 0 0 0 0 0 0 ] exposedField MFNode children [] ]
{ Group { children IS children } }
PROTO Humanoid [ exposedField MFNode humanoidBody [] ] { Group { children IS humanoidBody } }
PROTO ExtraJoint [ exposedField SFString link1Name "" exposedField SFString link2Name ""
  exposedField SFVec3f link1LocalPos 0 0 0 exposedField SFVec3f link2LocalPos 0 0 0
  exposedField SFString jointType "xyz" exposedField SFVec3f jointAxis 1 0 0 ] { Group {} }
DEF R Humanoid { humanoidBody [
)" + body + "\n] }\n" + extra;
}

TEST(CadOpenHrp, SegmentsSumWithTheParallelAxisTheorem) {
  test::TempDir dir("klimt-cad");
  put(dir / "r.wrl", openhrp(R"(DEF ROOT Joint { jointType "fixed" children [
    DEF ARM Joint { jointType "rotate" jointAxis 0 1 0 translation 0 0 1 ulimit [ 1.5 2 ] llimit [ -1 ]
      gearRatio 100 rotorInertia 2e-5 children [
      DEF S1 Segment { mass 2 centerOfMass 0.1 0 0 momentsOfInertia [ 0.01 0 0 0 0.02 0 0 0 0.03 ] }
      Transform { translation 0 0 0.5 rotation 0 0 1 1.5707963267948966 children [
        DEF S2 Segment { mass 1 centerOfMass 0 0 0 momentsOfInertia [ 0.004 0 0 0 0.005 0 0 0 0.006 ] } ] }
    ] } ] })"));
  const Chain c = load_robot((dir / "r.wrl").string());
  const Link* arm = c.find_link("ARM");
  ASSERT_TRUE(arm);
  EXPECT_EQ(arm->joint.type, JointType::Revolute);
  EXPECT_EQ(*arm->ext.limits.upper, 1.5);
  EXPECT_EQ(*arm->ext.limits.lower, -1);
  EXPECT_NEAR(arm->joint.dynamics.armature, 100 * 100 * 2e-5, 1e-7 * 0.2);
  ASSERT_TRUE(arm->ext.inertial);
  const Inertial& in = *arm->ext.inertial;
  // By hand: m = 3, com = (2*(0.1,0,0) + 1*(0,0,0.5))/3; S2 turned 90 deg about z swaps its x, y.
  EXPECT_DOUBLE_EQ(in.mass, 3);
  const Eigen::Vector3d com(0.2 / 3, 0, 0.5 / 3);
  EXPECT_LT((in.origin.xyz - com).norm(), 1e-7);
  const Eigen::Vector3d d1 = Eigen::Vector3d(0.1, 0, 0) - com, d2 = Eigen::Vector3d(0, 0, 0.5) - com;
  auto pa = [](double m, const Eigen::Vector3d& d) { return Eigen::Matrix3d(m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose())); };
  const Eigen::Matrix3d I = Eigen::Vector3d(0.01, 0.02, 0.03).asDiagonal().toDenseMatrix() + pa(2, d1) +
                            Eigen::Vector3d(0.005, 0.004, 0.006).asDiagonal().toDenseMatrix() + pa(1, d2);
  // VRML's fields are single precision: the file's numbers as floats.
  EXPECT_NEAR(in.inertia[0], I(0, 0), 1e-7 * I(0, 0));
  EXPECT_NEAR(in.inertia[1], I(1, 1), 1e-7 * I(1, 1));
  EXPECT_NEAR(in.inertia[2], I(2, 2), 1e-7 * I(2, 2));
  EXPECT_NEAR(in.inertia[4], I(0, 2), 1e-7 * I(0, 0));
}

TEST(CadOpenHrp, ChoreonoidSurfaceSplitsVisualAndCollision) {
  test::TempDir dir("klimt-cad");
  // Choreonoid's Surface PROTO: the body holds the visual shapes, `collision` is a field apart.
  const std::string surface = "PROTO Surface [ exposedField MFNode visual [] exposedField MFNode collision [] ]\n"
                              "{ Group { children IS visual } }\n";
  std::string text = openhrp(R"(DEF ROOT Joint { jointType "fixed" children [
    DEF S Segment { mass 1 children [ Surface { visual [ )" + box_ifs(1, 1, 1, Eigen::Vector3d::Zero()) +
                             R"( ] collision [ Transform { translation 0 0 1 children [ )" +
                             box_ifs(2, 2, 2, Eigen::Vector3d::Zero()) + R"( ] } ] } ] } ] })");
  text.insert(text.find("DEF R Humanoid"), surface);
  put(dir / "s.wrl", text);
  const Chain c = load_robot((dir / "s.wrl").string());
  const Link& root = c.links.at(0);
  ASSERT_EQ(root.ext.visual.size(), 1u);
  ASSERT_EQ(root.ext.collision.size(), 1u);
  auto box_of = [](const Geometry& g) {
    Eigen::AlignedBox3f b;
    for (const auto& p : io::read_mesh_file(g.mesh_path).positions) b.extend(p);
    return b;
  };
  EXPECT_LT((box_of(root.ext.visual[0]).sizes() - Eigen::Vector3f(1, 1, 1)).norm(), 1e-6);
  const Eigen::AlignedBox3f col = box_of(root.ext.collision[0]);
  EXPECT_LT((col.sizes() - Eigen::Vector3f(2, 2, 2)).norm(), 1e-6);
  EXPECT_LT((col.center() - Eigen::Vector3f(0, 0, 1)).norm(), 1e-6);
}

TEST(CadReader, ExternProtoFromALocalFile) {
  test::TempDir dir("klimt-cad");
  put(dir / "protos.wrl", "#VRML V2.0 utf8\nPROTO Box2 [ field SFVec3f size 1 1 1 ] { Shape { geometry Box { size IS size } } }\n");
  put(dir / "use.wrl", "#VRML V2.0 utf8\nEXTERNPROTO Box2 [ field SFVec3f size ] \"protos.wrl#Box2\"\n"
                       "DEF B Transform { children [ Box2 { size 2 4 6 } ] }\n");
  Eigen::AlignedBox3f b;
  for (const auto& p : io::read_mesh_file((dir / "use.wrl").string() + "#B").positions) b.extend(p);
  EXPECT_LT((b.sizes() - Eigen::Vector3f(2, 4, 6)).norm(), 1e-6);
}

TEST(CadOpenHrp, LocatedErrors) {
  test::TempDir dir("klimt-cad");
  put(dir / "t.wrl", openhrp(R"(DEF ROOT Joint { jointType "fixed" children [
    Transform { translation 0 0 1 children [ DEF ARM Joint { jointType "rotate" } ] } ] })"));
  test::expect_error([&] { load_robot((dir / "t.wrl").string()); },
                     {"t.wrl:16: Joint 'ARM' is not in a correct place"});
  put(dir / "u.wrl", openhrp(R"(DEF ROOT Joint { jointType "fixed" children [ DEF ARM Joint { jointType "twist" } ] })"));
  test::expect_error([&] { load_robot((dir / "u.wrl").string()); }, {"u.wrl:15: Joint 'ARM': unknown jointType 'twist'"});
  put(dir / "e.wrl", openhrp(R"(DEF ROOT Joint { jointType "fixed" children [ DEF ARM Joint { jointType "rotate" } ] })",
                             "DEF L ExtraJoint { link1Name \"ARM\" link2Name \"ARN\" }\n"));
  test::expect_error([&] { load_robot((dir / "e.wrl").string()); },
                     {"e.wrl:17: ExtraJoint 'L': no link named 'ARN'", "ARM"});
  // A declaration that swallows the rest of the file leaves TinyXML a document without a root
  // element (the cad fuzz target's finding: a null element in the GraspIt reader).
  put(dir / "hand.xml", "<?xml versiy>1.0</defaultVelocity>\n<dof type=\"r\"></dof>\n");
  test::expect_error([&] { cad::read_graspit((dir / "hand.xml").string()); }, {"hand.xml: no XML element in the file"});
  test::expect_error([&] { cad::read_openrave((dir / "hand.xml").string()); }, {"hand.xml: no XML element in the file"});
}

// OpenRAVE joints of several degrees of freedom and a closed loop, on kinbodies written here;
// the expected poses are worked by hand in the comments.
TEST(CadOpenRave, UniversalSphericalAndAClosedLoop) {
  test::TempDir dir("klimt-cad");
  const std::string mass = "<Mass type=\"custom\"><total>1</total><inertia>0.01 0 0 0 0.01 0 0 0 0.01</inertia></Mass>";
  // A universal joint at (0 0 1): axis1 z (in the base), axis2 y (carried by the first turn).
  // The arm's origin is 1 m along x from the anchor.
  put(dir / "u.xml", "<KinBody name=\"u\"><Body name=\"base\"/>"
                     "<Body name=\"arm\"><offsetfrom>base</offsetfrom><Translation>1 0 1</Translation>" + mass + "</Body>"
                     "<Joint name=\"U\" type=\"universal\"><Body>base</Body><Body>arm</Body><offsetfrom>base</offsetfrom>"
                     "<anchor>0 0 1</anchor><axis1>0 0 1</axis1><axis2>0 1 0</axis2><limitsdeg>-90 90 -45 45</limitsdeg></Joint>"
                     "</KinBody>");
  const Model u = compile(cad::read_openrave((dir / "u.xml").string()));
  ASSERT_EQ(u.nv, 2);
  const JointInfo& u1 = u.joints[u.joint_index("U_1")];
  const JointInfo& u2 = u.joints[u.joint_index("U_2")];
  EXPECT_NEAR(u1.upper, M_PI / 2, 1e-12);
  EXPECT_NEAR(u2.lower, -M_PI / 4, 1e-12);
  Data d(u);
  auto arm_at = [&](double a, double b) {
    Eigen::VectorXd q(2);
    q << a, b;
    fk(u, d, q);
    // The link's frame sits on the joint's anchor with the body's orientation (as for every
    // OpenRAVE hinge): the body's own origin is 1 m along the link's x.
    return Eigen::Vector3d(d.X_WB[u.body_index("arm")] * Eigen::Vector3d(1, 0, 0));
  };
  EXPECT_LT((arm_at(0, 0) - Eigen::Vector3d(1, 0, 1)).norm(), 1e-12);
  // A quarter turn about z: the arm points along y.
  EXPECT_LT((arm_at(M_PI / 2, 0) - Eigen::Vector3d(0, 1, 1)).norm(), 1e-12);
  // A quarter turn about y: x goes to -z, so the arm hangs below the anchor.
  EXPECT_LT((arm_at(0, M_PI / 2) - Eigen::Vector3d(0, 0, 0)).norm(), 1e-12);
  // Both: the second axis is carried by the first turn (y -> -x); the arm's direction is
  // R_z(90) R_y(90) x = R_z(90) (0 0 -1) = (0 0 -1): below the anchor again.
  EXPECT_LT((arm_at(M_PI / 2, M_PI / 2) - Eigen::Vector3d(0, 0, 0)).norm(), 1e-12);
  // A spherical joint: three hinges about the offsetfrom body's x, y, z.
  put(dir / "s.xml", "<KinBody name=\"s\"><Body name=\"base\"/>"
                     "<Body name=\"arm\"><offsetfrom>base</offsetfrom><Translation>0 0 1</Translation>" + mass + "</Body>"
                     "<Joint name=\"S\" type=\"spherical\"><Body>base</Body><Body>arm</Body><offsetfrom>base</offsetfrom>"
                     "<anchor>0 0 0</anchor></Joint></KinBody>");
  const Model sph = compile(cad::read_openrave((dir / "s.xml").string()));
  ASSERT_EQ(sph.nv, 3);
  Data ds(sph);
  Eigen::VectorXd q(3);
  q << M_PI / 2, 0, 0;  // about x: z goes to -y
  fk(sph, ds, q);
  EXPECT_LT((ds.X_WB[sph.body_index("arm")] * Eigen::Vector3d(0, 0, 1) - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  q << 0, M_PI / 2, 0;  // about y: z goes to x
  fk(sph, ds, q);
  EXPECT_LT((ds.X_WB[sph.body_index("arm")] * Eigen::Vector3d(0, 0, 1) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
  // A parallelogram: two cranks on the base at x = 0 and x = 1, a coupler hinged to the first at
  // z = 1 and closed by a hinge to the second there.
  auto body = [&](const std::string& name, const std::string& t) {
    return "<Body name=\"" + name + "\"><offsetfrom>base</offsetfrom><Translation>" + t + "</Translation>" + mass + "</Body>";
  };
  auto hinge = [](const std::string& name, const std::string& a, const std::string& b, const std::string& anchor) {
    return "<Joint name=\"" + name + "\" type=\"hinge\"><Body>" + a + "</Body><Body>" + b +
           "</Body><offsetfrom>base</offsetfrom><anchor>" + anchor + "</anchor><axis>0 1 0</axis></Joint>";
  };
  put(dir / "p.xml", "<KinBody name=\"p\"><Body name=\"base\"/>" + body("crank1", "0 0 0.5") + body("crank2", "1 0 0.5") +
                         body("coupler", "0.5 0 1") + hinge("J1", "base", "crank1", "0 0 0") +
                         hinge("J2", "base", "crank2", "1 0 0") + hinge("J3", "crank1", "coupler", "0 0 1") +
                         hinge("J4", "crank2", "coupler", "1 0 1") + "</KinBody>");
  std::vector<std::string> warnings;
  const WarningHandler old = set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
  const Model pm = compile(cad::read_openrave((dir / "p.xml").string()));
  set_warning_handler(old);
  ASSERT_EQ(pm.closures.size(), 1u);
  EXPECT_EQ(pm.nv, 3);
  Data dp(pm);
  fk(pm, dp, Eigen::VectorXd::Zero(pm.nq));
  EXPECT_LT(loop_closure_residual(pm, dp, 0), 1e-12);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("joint 'J4' closes a loop"), std::string::npos) << warnings[0];
  // A slider cannot close a loop: one located message.
  put(dir / "bad.xml", "<KinBody name=\"b\"><Body name=\"base\"/>" + body("a", "0 0 1") +
                           hinge("J1", "base", "a", "0 0 0") +
                           "<Joint name=\"J2\" type=\"slider\"><Body>base</Body><Body>a</Body></Joint></KinBody>");
  test::expect_error([&] { cad::read_openrave((dir / "bad.xml").string()); },
                     {"bad.xml:1: joint 'J2': body 'a' already has a parent joint"});
}

TEST(CadImport, PartsWithAMapGiveTheChain) {
  test::TempDir dir("klimt-cad");
  // Two parts and a marker: the arm turns about the marker's x axis at (0, 0, 0.25).
  put(dir / "parts.wrl", "#VRML V2.0 utf8\nDEF BASE Transform { children [ " + box_ifs(0.5, 0.5, 0.25, Eigen::Vector3d(0, 0, 0.125)) +
                             " ] }\nDEF ARM_PART Transform { translation 0 0 0.25 children [ " +
                             box_ifs(0.125, 0.125, 0.5, Eigen::Vector3d(0, 0, 0.25)) +
                             " ] }\nDEF J1_MARK Transform { translation 0 0 0.25 rotation 0 1 0 1.5707963267948966 }\n");
  put(dir / "map.yaml", R"(name: two
density: 1000
links:
  - {name: base, nodes: [BASE]}
  - name: arm
    nodes: ["ARM_*"]
    joint: {type: revolute, marker: J1_MARK}
    limits: {lower: -1, upper: 1}
)");
  const std::string out = (dir / "two.yaml").string();
  const Chain c = cad::import_cad((dir / "parts.wrl").string(), (dir / "map.yaml").string(), out);
  ASSERT_EQ(c.links.size(), 2u);
  EXPECT_TRUE(fs::exists(dir / "two_base.stl"));
  EXPECT_TRUE(fs::exists(dir / "two_arm.stl"));
  // Read back as an ordinary robot.
  const Model m = compile(load_robot(out));
  ASSERT_EQ(m.nv, 1);
  Data d(m);
  fk(m, d, Eigen::VectorXd::Zero(1));
  const Eigen::Isometry3d& arm = d.X_WB[static_cast<std::size_t>(m.body_index("arm"))];
  EXPECT_LT((arm.translation() - Eigen::Vector3d(0, 0, 0.25)).norm(), 1e-9);
  // The marker's z axis (rotated 90 deg about y) is the world's x: the joint turns about x.
  const Eigen::Vector3d axis_W = arm.linear() * m.joints[static_cast<std::size_t>(m.bodies[static_cast<std::size_t>(m.body_index("arm"))].joint)].axis;
  EXPECT_LT((axis_W - Eigen::Vector3d::UnitX()).norm(), 1e-6);
  // Mass properties from the closed part meshes: the arm box 0.125 x 0.125 x 0.5 at 1000 kg/m^3,
  // its centre 0.25 up the arm (in the marker's frame: along z of the link, i.e. x after the turn).
  const Link* a = c.find_link("arm");
  ASSERT_TRUE(a->ext.inertial);
  const double mass = 1000 * 0.125 * 0.125 * 0.5;
  EXPECT_NEAR(a->ext.inertial->mass, mass, 1e-9 * mass);
  const Eigen::Vector3d com_W = arm * a->ext.inertial->origin.xyz;
  EXPECT_LT((com_W - Eigen::Vector3d(0, 0, 0.5)).norm(), 1e-6);
  // Without a map the node tree lists the parts with their triangles.
  const std::vector<cad::Node> nodes = cad::list_nodes((dir / "parts.wrl").string());
  ASSERT_EQ(nodes.size(), 3u);
  EXPECT_EQ(nodes[0].name, "BASE");
  EXPECT_EQ(nodes[0].triangles, 12u);
  // A map naming a node the file lacks: the map's line.
  put(dir / "bad.yaml", "links:\n  - {name: base, nodes: [BASX]}\n");
  test::expect_error([&] { cad::import_cad((dir / "parts.wrl").string(), (dir / "bad.yaml").string(), out); },
                     {"bad.yaml:2: link 'base' nodes: no node named 'BASX'"});
}

TEST(CadVisual, YamlRobotTakesACadNodeAsItsVisual) {
  test::TempDir dir("klimt-cad");
  put(dir / "parts.wrl", "#VRML V2.0 utf8\nDEF UPPER Transform { translation 5 5 5 children [ " +
                             box_ifs(0.5, 0.25, 0.125, Eigen::Vector3d::Zero()) + " ] }\n");
  put(dir / "r.yaml", R"(name: r
links:
  - name: a
    joint: {type: revolute}
    visual: [{cad: parts.wrl, node: UPPER, origin: {xyz: [0, 0, 0.1]}}]
)");
  const Chain c = load_robot((dir / "r.yaml").string());
  const Geometry& g = c.links[0].ext.visual.at(0);
  EXPECT_EQ(g.kind, Geometry::Kind::Mesh);
  EXPECT_EQ(g.mesh_path, fs::path(dir / "parts.wrl").lexically_normal().string() + "#UPPER");
  const io::MeshData m = io::read_mesh_file(g.mesh_path);
  EXPECT_EQ(m.triangles(), 12u);
  // In the node's own frame: the box about its centre (the node's translation is above it).
  Eigen::AlignedBox3f box;
  for (const auto& p : m.positions) box.extend(p);
  EXPECT_LT(box.center().norm(), 1e-6);
  // Written back and read again.
  save_robot(c, (dir / "out.yaml").string());
  EXPECT_EQ(load_robot((dir / "out.yaml").string()).links[0].ext.visual.at(0).mesh_path, g.mesh_path);
}

}  // namespace
}  // namespace klimt

namespace klimt {
namespace {

TEST(CadGraspIt, CoupledDofIsADependentJoint) {
  test::TempDir dir("klimt-cad");
  put(dir / "palm.xml", "<root><mass>1000</mass><cog>0 0 10</cog><inertia_matrix>100 0 0 0 100 0 0 0 100</inertia_matrix></root>");
  put(dir / "l1.xml", "<root/>");
  put(dir / "l2.xml", "<root/>");
  put(dir / "Hand.xml", R"(<robot type="Hand"><palm>palm.xml</palm><dof type="r"/>
<chain><transform><translation>0 0 100</translation></transform>
<joint type="Revolute"><theta>d0</theta><d>0</d><a>50</a><alpha>0</alpha><minValue>0</minValue><maxValue>90</maxValue></joint>
<joint type="Revolute"><theta>d0*0.5+10</theta><d>0</d><a>30</a><alpha>0</alpha><minValue>0</minValue><maxValue>90</maxValue></joint>
<link dynamicJointType="Revolute">l1.xml</link><link dynamicJointType="Revolute">l2.xml</link></chain></robot>)");
  const Chain c = load_robot((dir / "Hand.xml").string());
  const Model m = compile(c);
  ASSERT_EQ(m.nv, 1);
  const Link* l2 = c.find_link("l2");
  ASSERT_TRUE(l2);
  EXPECT_EQ(l2->depends.on, std::vector<std::string>{"l1"});
  EXPECT_DOUBLE_EQ(l2->depends.multiplier, 0.5);
  // The palm: 1000 g at (0, 0, 10) mm, inertia 100 mm^2 per unit mass.
  ASSERT_TRUE(c.links[0].ext.inertial);
  EXPECT_DOUBLE_EQ(c.links[0].ext.inertial->mass, 1.0);
  EXPECT_NEAR(c.links[0].ext.inertial->origin.xyz.z(), 0.01, 1e-15);
  EXPECT_NEAR(c.links[0].ext.inertial->inertia[0], 1.0 * 100e-6, 1e-15);
  // By hand: the tip at q = 0.6 rad lies at z 0.1, x 0.05 cos(0.6) + 0.03 cos(0.6 + 0.3 + 10 deg).
  Data d(m);
  fk(m, d, Eigen::VectorXd::Constant(1, 0.6));
  const double a2 = 0.6 + 0.5 * 0.6 + 10 * M_PI / 180;
  const Eigen::Vector3d tip(0.05 * std::cos(0.6) + 0.03 * std::cos(a2), 0.05 * std::sin(0.6) + 0.03 * std::sin(a2), 0.1);
  EXPECT_LT((d.X_WF[0].translation() - tip).norm(), 1e-12);
}

}  // namespace
}  // namespace klimt
