// The frame description without GL (render/frame.cpp, camera.cpp, mesh.cpp, primitives.cpp):
// which meshes and primitives a model becomes and where, mesh files of every format, scales,
// up-axes and mirroring, generated geometry, cameras, and the video/sequence naming helpers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "klimt/io.hpp"
#include "klimt/kinematics.hpp"
#include "klimt/render.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace klimt;
using Eigen::Isometry3d;
using Eigen::Vector3d;

const std::string kPanda = "franka_panda/example-robot-data/robots/panda_description/urdf/panda.urdf";
const std::string kUr5 = "ur5/ur_description/urdf/ur5.urdf";
const std::string kRobotiq = "robotiq_2f85/robotiq_2f_85_gripper_visualization/urdf/robotiq_arg2f_85_model.urdf";
const std::string kRobotiqMeshes = "robotiq_2f85/robotiq_2f_85_gripper_visualization/meshes/";
const std::string kIiwa = "kuka_iiwa_bullet/kuka_iiwa/model.urdf";

class RenderFrame : public test::Fixture {};

// A folder of its own for the files a test writes, removed afterwards.
struct Scratch {
  fs::path path;
  explicit Scratch(const std::string& name)
      : path(fs::temp_directory_path() / ("klimt_render_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string write(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

std::string file_name(const render::Item& item) {
  return item.mesh ? fs::path(item.mesh->path).filename().string() : std::string();
}

void expect_pose_near(const Isometry3d& a, const Isometry3d& b, double tol = 1e-9) {
  EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tol) << "\n" << a.matrix() << "\nvs\n" << b.matrix();
}

// Signed volume of a mesh (positive when its triangles face outward).
double volume(const render::Mesh& m) {
  double v = 0;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    auto p = [&](std::size_t k) {
      const float* q = m.vertices[m.indices[t + k]].position;
      return Vector3d(q[0], q[1], q[2]);
    };
    v += p(0).dot(p(1).cross(p(2))) / 6;
  }
  return v;
}

// Fraction of triangles whose winding agrees with their vertex normals.
double winding_agrees(const render::Mesh& m) {
  std::size_t agree = 0, n = 0;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const render::Vertex* v[3] = {&m.vertices[m.indices[t]], &m.vertices[m.indices[t + 1]], &m.vertices[m.indices[t + 2]]};
    auto p = [](const render::Vertex* x) { return Vector3d(x->position[0], x->position[1], x->position[2]); };
    const Vector3d face = (p(v[1]) - p(v[0])).cross(p(v[2]) - p(v[0]));
    if (face.norm() < 1e-18) continue;
    Vector3d normal = Vector3d::Zero();
    for (const auto* x : v) normal += Vector3d(x->normal[0], x->normal[1], x->normal[2]);
    ++n;
    if (face.dot(normal) > 0) ++agree;
  }
  return n ? static_cast<double>(agree) / n : 0;
}

TEST_F(RenderFrame, PandaIsItsVisualMeshesAtTheLinkPoses) {
  const Model m = compile(load_robot(test::robot_path(kPanda)));
  Data d(m);
  fk(m, d, m.q_initial);
  const render::Frame frame = render::build_frame(m, d);
  std::size_t visuals = 0;
  for (const auto& v : m.visual) visuals += v.size();
  ASSERT_EQ(frame.items.size(), visuals);  // link8 and hand_tcp are massless frames: nothing generated
  std::map<std::string, std::string> mesh_of;
  for (const render::Item& item : frame.items) {
    ASSERT_EQ(item.shape, render::Shape::Mesh) << item.name;
    EXPECT_EQ(item.source, render::Source::Visual);
    ASSERT_GE(item.body, 0);
    expect_pose_near(item.X_WG, d.X_WB[item.body] * item.X_BG);
    mesh_of[m.bodies[item.body].name] = file_name(item);
  }
  EXPECT_EQ(mesh_of["panda_link0"], "link0.dae");
  EXPECT_EQ(mesh_of["panda_link4"], "link4.dae");
  EXPECT_EQ(mesh_of["panda_hand"], "hand.dae");
  EXPECT_EQ(mesh_of["panda_leftfinger"], "finger.dae");
  EXPECT_EQ(mesh_of.count("panda_link8"), 0u);
  // Franka's table at q = 0: link4's frame at (0.0825, 0, 0.649), the flange 0.107 above link7.
  for (const render::Item& item : frame.items) {
    if (m.bodies[item.body].name == "panda_link4") {
      EXPECT_LT((item.X_WG.translation() - Vector3d(0.0825, 0, 0.649)).norm(), 1e-9);
    }
  }
  // Meshes are shared: both fingers draw the one finger.dae.
  const render::Item* fingers[2] = {nullptr, nullptr};
  for (const render::Item& item : frame.items) {
    if (m.bodies[item.body].name == "panda_leftfinger") fingers[0] = &item;
    if (m.bodies[item.body].name == "panda_rightfinger") fingers[1] = &item;
  }
  ASSERT_TRUE(fingers[0] && fingers[1]);
  EXPECT_EQ(fingers[0]->mesh.get(), fingers[1]->mesh.get());
  // The right finger's visual is turned by pi about z in its link.
  expect_pose_near(fingers[1]->X_BG, Isometry3d(Eigen::AngleAxisd(M_PI, Vector3d::UnitZ())));
  // Its own DAE materials are kept: link0 has white and dark parts.
  for (const render::Item& item : frame.items)
    if (m.bodies[item.body].name == "panda_link0") {
      ASSERT_GT(item.mesh->parts.size(), 1u);
      for (const auto& part : item.mesh->parts) EXPECT_TRUE(part.has_color);
    }
}

TEST_F(RenderFrame, Ur5VisualsCarryTheirOriginsAndFollowTheJoints) {
  const Model m = compile(load_robot(test::robot_path(kUr5)));
  Data d(m);
  Eigen::VectorXd q(6);
  q << 0.3, -1.1, 1.4, -0.7, 0.5, 0.2;
  fk(m, d, q);
  render::Frame frame = render::build_frame(m, d);
  ASSERT_EQ(frame.items.size(), 7u);
  for (const render::Item& item : frame.items) {
    EXPECT_EQ(fs::path(item.mesh->path).extension(), ".dae");
    expect_pose_near(item.X_WG, d.X_WB[item.body] * item.X_BG);
    if (m.bodies[item.body].name == "upper_arm_link") {
      EXPECT_EQ(file_name(item), "upperarm.dae");
      Origin o;
      o.xyz = Vector3d(0, 0, 0.13585);
      o.rpy = Vector3d(M_PI / 2, 0, -M_PI / 2);
      expect_pose_near(item.X_BG, o.transform(), 1e-9);
    }
  }
  // New poses: update_poses moves every item as a fresh build would place it.
  q << -0.8, -0.4, 0.9, 1.2, -1.0, 2.0;
  fk(m, d, q);
  render::update_poses(frame, m, d);
  const render::Frame fresh = render::build_frame(m, d);
  ASSERT_EQ(fresh.items.size(), frame.items.size());
  for (std::size_t i = 0; i < frame.items.size(); ++i) expect_pose_near(frame.items[i].X_WG, fresh.items[i].X_WG);
}

TEST_F(RenderFrame, MeshScaleIsCarriedAndYUpColladaStaysUpright) {
  const Model m = compile(load_robot(test::robot_path(kRobotiq)));
  take_warnings();  // the Robotiq's links lack inertials: expected
  Data d(m);
  fk(m, d, m.q_initial);
  const render::Frame frame = render::build_frame(m, d);
  int meshes = 0;
  for (const render::Item& item : frame.items) {
    if (item.shape != render::Shape::Mesh) continue;
    ++meshes;
    EXPECT_EQ(item.mesh->scale, Vector3d::Constant(0.001)) << item.mesh->path;
    EXPECT_LT(item.mesh->bounds.diagonal().norm(), 0.2) << item.mesh->path;  // millimetres became metres
  }
  EXPECT_EQ(meshes, 9);
  // The same part as a Z_UP visual and a Y_UP collision mesh: read as ROS tools read them (the
  // up-axis rotation not applied), both have the same extents along the same axes.
  for (const std::string part : {"robotiq_arg2f_85_outer_finger", "robotiq_arg2f_85_inner_finger"}) {
    SCOPED_TRACE(part);
    const auto visual = render::load_mesh(test::robot_path(kRobotiqMeshes + "visual/" + part + ".dae"), Vector3d::Constant(0.001));
    const auto collision = render::load_mesh(test::robot_path(kRobotiqMeshes + "collision/" + part + ".dae"), Vector3d::Constant(0.001));
    const Vector3d a = visual->bounds.sizes(), b = collision->bounds.sizes();
    EXPECT_GT(std::abs(a.y() - a.z()), 0.005);  // a rotation about x would show
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 0.002) << a.transpose() << " vs " << b.transpose();
    EXPECT_LT((visual->bounds.center() - collision->bounds.center()).norm(), 0.003);
  }
}

TEST_F(RenderFrame, ColladaUpAxisIsNotApplied) {
  // One triangle in a Y_UP file: its vertices come out as written, in metres per <unit>.
  const Scratch scratch("collada");
  const fs::path& dir = scratch.path;
  const std::string dae = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimetre" meter="0.01"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 10 0 0 0 20 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">
    <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>)";
  const auto mesh = render::load_mesh(write(dir / "tri.dae", dae));
  ASSERT_EQ(mesh->triangles(), 1u);
  EXPECT_LT((mesh->bounds.min() - Vector3d(0, 0, 0)).norm(), 1e-6);
  EXPECT_LT((mesh->bounds.max() - Vector3d(0.1, 0.2, 0)).norm(), 1e-6);  // y stays y
}

TEST_F(RenderFrame, NegativeScaleMirrorsAndKeepsTrianglesFacingOut) {
  const std::string stl = test::robot_path("ur5/ur_description/meshes/ur5/collision/forearm.stl");
  const auto plain = render::load_mesh(stl);
  const auto mirrored = render::load_mesh(stl, Vector3d(-1, 1, 1));
  const auto twice = render::load_mesh(stl, Vector3d(-1, -1, 1));  // a rotation, no mirror
  EXPECT_TRUE(plain->closed);
  EXPECT_TRUE(mirrored->closed);
  EXPECT_TRUE(mirrored->solid);
  EXPECT_NEAR(mirrored->bounds.min().x(), -plain->bounds.max().x(), 1e-6);
  EXPECT_NEAR(mirrored->bounds.max().x(), -plain->bounds.min().x(), 1e-6);
  const double v = volume(*plain);
  EXPECT_GT(v, 0);
  EXPECT_NEAR(volume(*mirrored), v, 1e-6 * std::abs(v) + 1e-12);
  EXPECT_NEAR(volume(*twice), v, 1e-6 * std::abs(v) + 1e-12);
  EXPECT_GT(winding_agrees(*plain), 0.99);
  EXPECT_GT(winding_agrees(*mirrored), 0.99);
  EXPECT_GT(winding_agrees(*twice), 0.99);
  // A scaled mesh is another mesh; the same scale is the same shared one.
  render::MeshCache cache;
  EXPECT_EQ(cache.get(stl).get(), cache.get(stl, Vector3d::Ones()).get());
  EXPECT_NE(cache.get(stl).get(), cache.get(stl, Vector3d(-1, 1, 1)).get());
  EXPECT_EQ(cache.size(), 2u);
}

TEST_F(RenderFrame, EveryMeshFormatWithItsColours) {
  const Scratch scratch("formats");
  const fs::path& dir = scratch.path;
  // OBJ with an MTL colour.
  write(dir / "red.mtl", "newmtl red\nKd 0.8 0.1 0.1\n");
  const auto obj = render::load_mesh(write(dir / "quad.obj",
                                           "mtllib red.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl red\nf 1 2 3 4\n"));
  EXPECT_EQ(obj->triangles(), 2u);
  ASSERT_EQ(obj->parts.size(), 1u);
  EXPECT_TRUE(obj->parts[0].has_color);
  EXPECT_NEAR(obj->parts[0].color[0], 0.8f, 1e-6);
  EXPECT_EQ(obj->vertices[0].rgba[0], 204);
  // ASCII STL: no colour of its own (the item's colour applies).
  const auto stl = render::load_mesh(write(dir / "tri.stl",
                                           "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                           "vertex 0 1 0\nendloop\nendfacet\nendsolid t\n"));
  EXPECT_EQ(stl->triangles(), 1u);
  EXPECT_FALSE(stl->parts[0].has_color);
  // PLY with vertex colours.
  const auto ply = render::load_mesh(write(dir / "tri.ply",
                                           "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                           "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                                           "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                           "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n"));
  EXPECT_EQ(ply->triangles(), 1u);
  EXPECT_TRUE(ply->parts[0].vertex_colors);
  int reds = 0;
  for (const auto& v : ply->vertices) reds += v.rgba[0] == 255 && v.rgba[1] == 0;
  EXPECT_GE(reds, 1);
  // glTF 2.0 with an embedded buffer and a base colour.
  const std::string gltf = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
  "meshes":[{"primitives":[{"attributes":{"POSITION":0},"material":0}]}],
  "materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.1,0.6,0.2,1.0]}}],
  "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
  "bufferViews":[{"buffer":0,"byteLength":36}],
  "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}]})";
  const auto gl = render::load_mesh(write(dir / "tri.gltf", gltf));
  EXPECT_EQ(gl->triangles(), 1u);
  EXPECT_TRUE(gl->parts[0].has_color);
  EXPECT_NEAR(gl->parts[0].color[1], 0.6f, 1e-6);
  // X3D.
  const auto x3d = render::load_mesh(write(dir / "quad.x3d", R"(<?xml version="1.0" encoding="UTF-8"?>
<X3D profile="Interchange" version="3.2"><Scene><Shape>
  <Appearance><Material diffuseColor="0.2 0.3 0.9"/></Appearance>
  <IndexedFaceSet coordIndex="0 1 2 3 -1"><Coordinate point="0 0 0 1 0 0 1 1 0 0 1 0"/></IndexedFaceSet>
</Shape></Scene></X3D>)"));
  EXPECT_EQ(x3d->triangles(), 2u);
  EXPECT_NEAR(x3d->bounds.max().x(), 1.0, 1e-6);
  // OBJ + MTL of a real robot: the iiwa's links keep their materials.
  const Model iiwa = compile(load_robot(test::robot_path(kIiwa)));
  Data d(iiwa);
  fk(iiwa, d, iiwa.q_initial);
  const render::Frame frame = render::build_frame(iiwa, d);
  bool coloured = false;
  for (const render::Item& item : frame.items)
    if (item.mesh && fs::path(item.mesh->path).extension() == ".obj")
      for (const auto& part : item.mesh->parts) coloured = coloured || part.has_color;
  EXPECT_TRUE(coloured);
}

TEST_F(RenderFrame, BadMeshFilesAreErrorsNamingTheFile) {
  const Scratch scratch("bad");
  const fs::path& dir = scratch.path;
  test::expect_error([&] { render::load_mesh((dir / "missing.stl").string()); }, {"missing.stl", "not found"});
  const std::string junk = write(dir / "junk.dae", "this is not collada");
  test::expect_error([&] { render::load_mesh(junk); }, {"junk.dae", "cannot read"});
  test::expect_error([&] { render::load_mesh(test::robot_path(kRobotiqMeshes + "collision/robotiq_arg2f_base_link.stl"), Vector3d(1, 0, 1)); },
                     {"robotiq_arg2f_base_link.stl", "scale"});
}

// Distance from p to the triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

TEST_F(RenderFrame, LevelsOfDetailStayWithinTheirErrorOfTheFullMesh) {
  const std::string dir = "franka_panda/example-robot-data/robots/panda_description/meshes/visual/";
  const auto mesh = render::load_mesh(test::robot_path(dir + "link1.dae"));
  ASSERT_GE(mesh->lods.size(), 3u);
  std::size_t previous = mesh->triangles();
  double previous_error = 0;
  auto position = [&](std::uint32_t i) {
    const float* q = mesh->vertices[i].position;
    return Vector3d(q[0], q[1], q[2]);
  };
  for (const render::Mesh::Lod& lod : mesh->lods) {
    EXPECT_LT(lod.triangles(), previous * 9 / 10 + 1);  // each level saves a tenth at least
    EXPECT_GE(lod.error, previous_error);
    ASSERT_EQ(lod.parts.size(), mesh->parts.size());
    std::uint32_t covered = 0;
    for (const auto& [first, count] : lod.parts) {
      EXPECT_EQ(first, covered);
      covered += count;
    }
    EXPECT_EQ(covered, lod.indices.size());
    for (std::uint32_t i : lod.indices) ASSERT_LT(i, mesh->vertices.size());
    previous = lod.triangles();
    previous_error = lod.error;
  }
  // The first level is below a millimetre on a 20 cm link, and leaves out most triangles.
  EXPECT_LT(mesh->lods.front().error, 1e-3);
  EXPECT_LT(mesh->lods.front().triangles(), mesh->triangles() / 3);
  // Checked by brute force (every triangle of the level for every 7th vertex of the full mesh):
  // no vertex lies farther from the simplified surface than the stated error.
  const render::Mesh::Lod& lod = mesh->lods[1];
  double worst = 0;
  for (std::size_t v = 0; v < mesh->vertices.size(); v += 7) {
    const Vector3d p = position(static_cast<std::uint32_t>(v));
    double nearest = 1e9;
    for (std::size_t t = 0; t + 2 < lod.indices.size(); t += 3)
      nearest = std::min(nearest, point_triangle_distance(p, position(lod.indices[t]), position(lod.indices[t + 1]),
                                                          position(lod.indices[t + 2])));
    worst = std::max(worst, nearest);
  }
  EXPECT_GT(worst, 0.5 * lod.error) << "stated error " << lod.error;  // not overly cautious
  EXPECT_LE(worst, lod.error * (1 + 1e-9)) << "stated error " << lod.error;
  // Small meshes get no levels.
  const auto finger = render::load_mesh(test::robot_path(dir + "finger.dae"));
  EXPECT_TRUE(finger->lods.empty());
}

TEST_F(RenderFrame, GeneratedGeometryFollowsTheKinematicParameters) {
  const Model m = compile(load_robot(test::source_path("assets/robots/industrial6.yaml")));
  Data d(m);
  fk(m, d, m.q_initial);
  // Auto: industrial6 has visuals, so nothing is generated.
  for (const render::Item& item : render::build_frame(m, d).items) EXPECT_EQ(item.source, render::Source::Visual);

  render::FrameOptions options;
  options.geometry = render::GeometrySource::Generated;
  const render::Frame frame = render::build_frame(m, d, options);
  const double reach = render::chain_reach(m);
  // base 0.2 + shoulder |(0.15, 0, 0.25)| + 0.6 + |(0.2, 0, 0.12)| + 0.42 + 0.08 + 0.01 (flange)
  EXPECT_NEAR(reach, 0.2 + std::hypot(0.15, 0.25) + 0.6 + std::hypot(0.2, 0.12) + 0.42 + 0.08 + 0.01, 1e-9);
  // The file's comments: at q = 0 the shoulder (a2) is at (0.15, 0, 0.45), the elbow (a3) at
  // (0.15, 0, 1.05), the wrist centre (a5) at (0.77, 0, 1.17); a2, a3, a5 turn about y, a4, a6 about x.
  struct Expect {
    std::string link;
    Vector3d at, axis;
  };
  const std::vector<Expect> joints = {{"link1", {0, 0, 0.2}, Vector3d::UnitZ()},
                                      {"link2", {0.15, 0, 0.45}, Vector3d::UnitY()},
                                      {"link3", {0.15, 0, 1.05}, Vector3d::UnitY()},
                                      {"link4", {0.35, 0, 1.17}, Vector3d::UnitX()},
                                      {"link5", {0.77, 0, 1.17}, Vector3d::UnitY()},
                                      {"link6", {0.85, 0, 1.17}, Vector3d::UnitX()}};
  for (const Expect& e : joints) {
    SCOPED_TRACE(e.link);
    int found = 0;
    for (const render::Item& item : frame.items) {
      if (item.shape != render::Shape::Cylinder || item.body < 0 || m.bodies[item.body].name != e.link) continue;
      ++found;
      EXPECT_EQ(item.source, render::Source::Generated);
      EXPECT_LT((item.X_WG.translation() - e.at).norm(), 1e-9);
      EXPECT_GT(std::abs((item.X_WG.linear() * Vector3d::UnitZ()).dot(e.axis)), 1 - 1e-9);
      EXPECT_GT(item.size.x(), 0.01 * reach);
      EXPECT_LT(item.size.x(), 0.1 * reach);
    }
    EXPECT_EQ(found, 1);
  }
  // Links: capsules between successive joint frames, e.g. the upper arm from a2 to a3.
  int upper_arms = 0;
  for (const render::Item& item : frame.items) {
    if (item.shape != render::Shape::Capsule || m.bodies[item.body].name != "link2") continue;
    ++upper_arms;
    EXPECT_LT((item.X_WG.translation() - Vector3d(0.15, 0, 0.75)).norm(), 1e-9);
    EXPECT_NEAR(item.size.z(), 0.6, 1e-12);
    EXPECT_GT(std::abs((item.X_WG.linear() * Vector3d::UnitZ()).z()), 1 - 1e-9);
  }
  EXPECT_EQ(upper_arms, 1);
  // The last link reaches the flange (an end effector).
  bool to_flange = false;
  for (const render::Item& item : frame.items)
    if (item.shape == render::Shape::Capsule && m.bodies[item.body].name == "link6")
      to_flange = std::abs(item.size.z() - 0.01) < 1e-12;
  EXPECT_TRUE(to_flange);
}

TEST_F(RenderFrame, ModelsWithoutVisualsGetGeneratedGeometry) {
  const Model m = compile(load_robot(test::source_path("assets/robots/ur5_dh.yaml")));
  Data d(m);
  Eigen::VectorXd q(6);
  q << 0.4, -1.0, 1.1, -0.5, 0.7, 0.1;
  fk(m, d, q);
  const render::Frame frame = render::build_frame(m, d);
  int joints = 0, links = 0;
  for (const render::Item& item : frame.items) {
    EXPECT_EQ(item.source, render::Source::Generated);
    if (item.shape == render::Shape::Cylinder && item.body >= 0) {
      ++joints;
      // Joint cylinders lie on the joint axes (z of each DH link frame).
      const JointInfo& j = m.joints[m.bodies[item.body].joint];
      EXPECT_GT(std::abs((item.X_WG.linear() * Vector3d::UnitZ()).dot(d.X_WB[item.body].linear() * j.axis)), 1 - 1e-9);
      EXPECT_LT((item.X_WG.translation() - d.X_WB[item.body].translation()).norm(), 1e-9);
    }
    if (item.shape == render::Shape::Capsule) {
      ++links;
      // Each capsule joins its body's frame to the next joint frame (or the end effector).
      const Vector3d from = d.X_WB[item.body].translation();
      const Vector3d axis = item.X_WG.linear() * Vector3d::UnitZ();
      const Vector3d to = item.X_WG.translation() + 0.5 * item.size.z() * axis;
      EXPECT_LT((item.X_WG.translation() - 0.5 * item.size.z() * axis - from).norm(), 1e-9);
      double best = 1e9;
      for (const Isometry3d& X : d.X_WB) best = std::min(best, (X.translation() - to).norm());
      for (const Isometry3d& X : d.X_WF) best = std::min(best, (X.translation() - to).norm());
      EXPECT_LT(best, 1e-9);
    }
  }
  EXPECT_EQ(joints, 6);
  EXPECT_GE(links, 4);  // rows with a or d: all but the zero-length ones
}

TEST_F(RenderFrame, OverlaysAndTcps) {
  const Model panda = compile(load_robot(test::robot_path(kPanda)));
  const std::vector<FrameId> tcps = render::tcp_frames(panda);
  ASSERT_EQ(tcps.size(), 1u);
  EXPECT_EQ(panda.bodies[tcps[0].body].name, "panda_hand_tcp");
  const Model ur5 = compile(load_robot(test::robot_path(kUr5)));
  ASSERT_EQ(render::tcp_frames(ur5).size(), 1u);
  EXPECT_EQ(ur5.bodies[render::tcp_frames(ur5)[0].body].name, "tool0");
  const Model ind = compile(load_robot(test::source_path("assets/robots/industrial6.yaml")));
  ASSERT_EQ(render::tcp_frames(ind).size(), 1u);
  EXPECT_EQ(ind.frames[render::tcp_frames(ind)[0].frame].name, "flange");

  Data d(panda);
  fk(panda, d, panda.q_initial);
  render::FrameOptions options;
  options.tcp_axes = true;
  options.axes_frames = {"panda_link4"};
  options.joint_labels = true;
  render::Frame frame = render::build_frame(panda, d, options);
  ASSERT_EQ(frame.axes.size(), 2u);
  expect_pose_near(frame.axes[0].X_WF, d.X_WB[panda.body_index("panda_hand_tcp")]);
  EXPECT_EQ(frame.labels.size(), 8u);  // the independent joints (finger 2 follows finger 1)
  EXPECT_EQ(frame.labels[3].text, "panda_joint4");
  EXPECT_LT((frame.labels[3].p_W - Vector3d(0.0825, 0, 0.649)).norm(), 1e-9);
  options.axes_frames = {"no_such_link"};
  test::expect_error([&] { render::build_frame(panda, d, options); },
                     {"no_such_link", "axes: no link or end effector named"});

  // Objects, trails and contacts added by a caller, and the frame's bounds.
  render::Frame scene;
  EXPECT_TRUE(scene.bounds().isEmpty());
  Isometry3d X = Isometry3d::Identity();
  X.translation() = Vector3d(1, 0, 0.5);
  scene.add_box(Vector3d(0.2, 0.4, 1.0), X, {1, 0, 0, 1});
  scene.add_sphere(0.1, Vector3d(-1, 0, 0.1), {0, 1, 0, 1});
  scene.add_trail({Vector3d(0, 2, 0), Vector3d(0, 2, 1)});
  scene.add_contact(Vector3d(1, 0, 0), Vector3d(0, 0, 10));
  EXPECT_LT((scene.bounds().min() - Vector3d(-1.1, -0.2, 0)).norm(), 1e-12);
  EXPECT_LT((scene.bounds().max() - Vector3d(1.1, 2, 1)).norm(), 1e-12);
  EXPECT_EQ(scene.items[0].body, -1);
}

TEST_F(RenderFrame, CamerasLookAtTheirTargetAndFitTheFrame) {
  const render::Camera c = render::Camera::orbit(Vector3d(0.1, 0.2, 0.3), 2.0, 30, 20);
  EXPECT_NEAR(c.distance(), 2.0, 1e-12);
  EXPECT_NEAR(c.azimuth_deg(), 30, 1e-9);
  EXPECT_NEAR(c.elevation_deg(), 20, 1e-9);
  const auto centre = render::project(c, 640, 480, c.target);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 320, 1e-6);
  EXPECT_NEAR(centre->y(), 240, 1e-6);
  EXPECT_FALSE(render::project(c, 640, 480, c.position + (c.position - c.target)));  // behind
  // Up is up in the picture.
  const auto above = render::project(c, 640, 480, c.target + Vector3d(0, 0, 0.1));
  EXPECT_LT(above->y(), 240);
  const render::Camera moved = c.following(Vector3d(1, 1, 1));
  EXPECT_LT((moved.target - Vector3d(1, 1, 1)).norm(), 1e-12);
  EXPECT_LT(((moved.position - moved.target) - (c.position - c.target)).norm(), 1e-12);

  // Auto-framing: every corner of every item lands inside the picture, and the picture is used.
  const Model m = compile(load_robot(test::robot_path(kUr5)));
  Data d(m);
  fk(m, d, m.q_initial);
  const render::Frame frame = render::build_frame(m, d);
  for (const double aspect : {16.0 / 9.0, 1.0, 0.5}) {
    const int w = static_cast<int>(480 * aspect), h = 480;
    const render::Camera fitted = render::auto_frame(frame, aspect);
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    for (const render::Item& item : frame.items)
      for (const render::Vertex& v : item.mesh->vertices) {
        const auto p = render::project(fitted, w, h, item.X_WG * Vector3d(v.position[0], v.position[1], v.position[2]));
        ASSERT_TRUE(p);
        xmin = std::min(xmin, p->x()), xmax = std::max(xmax, p->x());
        ymin = std::min(ymin, p->y()), ymax = std::max(ymax, p->y());
      }
    EXPECT_GE(xmin, 0);
    EXPECT_LE(xmax, w);
    EXPECT_GE(ymin, 0);
    EXPECT_LE(ymax, h);
    EXPECT_GT(std::max((xmax - xmin) / w, (ymax - ymin) / h), 0.75);  // fills the frame
  }
}

TEST_F(RenderFrame, VideoFormatsAndSequenceNames) {
  EXPECT_EQ(render::video_format("a/b.mp4"), render::VideoFormat::Mp4);
  EXPECT_EQ(render::video_format("B.GIF"), render::VideoFormat::Gif);
  EXPECT_EQ(render::video_format("out/f_%04d.png"), render::VideoFormat::PngSequence);
  test::expect_error([] { render::video_format("clip.avi"); }, {"clip.avi", "unknown video format"});
  test::expect_error([] { render::video_format("still.png"); }, {"still.png"});
  EXPECT_EQ(render::sequence_path("out/f_%04d.png", 7), "out/f_0007.png");
  EXPECT_EQ(render::sequence_path("%d.png", 12345), "12345.png");
  EXPECT_EQ(render::sequence_path("100%%_%02d.png", 3), "100%_03.png");
  test::expect_error([] { render::sequence_path("f_%s.png", 1); }, {"%d"});
  test::expect_error([] { render::sequence_path("f_%d_%d.png", 1); }, {"%d"});
}

}  // namespace
