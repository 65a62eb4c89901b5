// Mesh colliders made of convex pieces (issue 11): a cup decomposes into pieces that fill its
// volume and not its hull's, a convex mesh stays one hull, a ball dropped into the cup in a world
// rests inside it (on top of it with the switch at `hull`), the cache gives the same pieces back
// and rebuilds files that are corrupt, truncated or for another key, and bad switch values are
// refused with their place.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

#include "io/mesh_file.hpp"
#include "klimt/io.hpp"
#include "klimt/scene.hpp"
#include "klimt/sim.hpp"
#include "sim/decompose.hpp"
#include "test_support.hpp"

namespace klimt {
namespace {

namespace fs = std::filesystem;
using Cell = std::array<int, 3>;

// The closed surface of a union of cubic cells of edge h, moved by `shift`: a quad, counter-clockwise from
// outside, on every face between a filled cell and an empty one. The cells must not touch along
// an edge alone (the surface stays a manifold).
std::string cells_obj(const std::set<Cell>& cells, double h, const Eigen::Vector3d& shift = Eigen::Vector3d::Zero()) {
  std::map<Cell, int> index;
  std::ostringstream v, f;
  auto vertex = [&](Cell c) {
    const auto [it, fresh] = index.emplace(c, static_cast<int>(index.size()) + 1);
    if (fresh) v << "v " << c[0] * h + shift.x() << ' ' << c[1] * h + shift.y() << ' ' << c[2] * h + shift.z() << '\n';
    return it->second;
  };
  for (const Cell& c : cells)
    for (int axis = 0; axis < 3; ++axis)
      for (int side : {0, 1}) {
        Cell n = c;
        n[axis] += side ? 1 : -1;
        if (cells.count(n)) continue;
        const int u = (axis + 1) % 3, w = (axis + 2) % 3;
        std::array<int, 4> q;
        const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
        for (int k = 0; k < 4; ++k) {
          Cell p = c;
          p[axis] += side;
          p[u] += du[k];
          p[w] += dw[k];
          q[k] = vertex(p);
        }
        // e_u x e_w = e_axis: this order faces +axis; the other side turns it.
        if (side) f << "f " << q[0] << ' ' << q[1] << ' ' << q[2] << ' ' << q[3] << '\n';
        else f << "f " << q[3] << ' ' << q[2] << ' ' << q[1] << ' ' << q[0] << '\n';
      }
  return v.str() + f.str();
}

// A square cup of 5 x 5 x 4 cells of 2 cm, centred on the z axis: 10 cm wide, 8 cm high, walls
// and bottom 2 cm, a cavity 6 x 6 x 6 cm open at the top. Volume 8e-4 - 2.16e-4 = 5.84e-4 m^3;
// its hull's 8e-4.
std::set<Cell> cup_cells() {
  std::set<Cell> cells;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 4; ++k)
        if (k == 0 || i == 0 || i == 4 || j == 0 || j == 4) cells.insert({i - 2, j - 2, k});
  return cells;
}
constexpr double kCell = 0.02, kCupVolume = 5.84e-4, kCupHull = 8e-4, kRim = 0.08, kCupFloor = 0.02;

// A sphere of radius r, 12 rings of 24 segments.
std::string sphere_obj(double r) {
  std::ostringstream s;
  const int rings = 12, segments = 24;
  s << "v 0 0 " << r << '\n';
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      s << "v " << r * std::sin(th) * std::cos(ph) << ' ' << r * std::sin(th) * std::sin(ph) << ' ' << r * std::cos(th) << '\n';
    }
  s << "v 0 0 " << -r << '\n';
  auto at = [&](int i, int j) { return 2 + (i - 1) * segments + (j % segments); };
  const int bottom = 2 + (rings - 1) * segments;
  for (int j = 0; j < segments; ++j) {
    s << "f 1 " << at(1, j) << ' ' << at(1, j + 1) << '\n';
    for (int i = 1; i + 1 < rings; ++i)
      s << "f " << at(i, j) << ' ' << at(i + 1, j) << ' ' << at(i + 1, j + 1) << ' ' << at(i, j + 1) << '\n';
    s << "f " << at(rings - 1, j) << ' ' << bottom << ' ' << at(rings - 1, j + 1) << '\n';
  }
  return s.str();
}

void write(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

double total_volume(const sim::MeshPieces& m) {
  double v = 0;
  for (const sim::ConvexPiece& p : m.pieces) v += p.volume;
  return v;
}

bool same_pieces(const sim::MeshPieces& a, const sim::MeshPieces& b) {
  if (a.pieces.size() != b.pieces.size() || a.decomposed != b.decomposed) return false;
  for (std::size_t i = 0; i < a.pieces.size(); ++i)
    if (a.pieces[i].points != b.pieces[i].points || a.pieces[i].volume != b.pieces[i].volume) return false;
  return true;
}

// Every test has a cache folder of its own (KLIMT_CACHE_DIR), and the meshes in a temp folder.
class Decompose : public test::Fixture {
 protected:
  void SetUp() override {
    test::Fixture::SetUp();
    const char* old = std::getenv("KLIMT_CACHE_DIR");
    if (old) previous_ = old;
    had_previous_ = old != nullptr;
    ::setenv("KLIMT_CACHE_DIR", (dir_ / "cache").c_str(), 1);
    cup_ = (dir_ / "cup.obj").string();
    write(cup_, cells_obj(cup_cells(), kCell, Eigen::Vector3d(-kCell / 2, -kCell / 2, 0)));
  }
  void TearDown() override {
    if (had_previous_) ::setenv("KLIMT_CACHE_DIR", previous_.c_str(), 1);
    else ::unsetenv("KLIMT_CACHE_DIR");
    test::Fixture::TearDown();
  }
  sim::MeshPieces load(const std::string& path, MeshCollider mode = MeshCollider::Auto) {
    return sim::mesh_pieces(path, Eigen::Vector3d::Ones(), mode, {}, "test");
  }
  std::string cache_file(const std::string& path) {
    return sim::collider_cache_file(path, Eigen::Vector3d::Ones(), MeshCollider::Auto, {});
  }

  test::TempDir dir_{"klimt-decompose"};
  std::string cup_;

 private:
  std::string previous_;
  bool had_previous_ = false;
};

TEST_F(Decompose, ACupBecomesSeveralPiecesThatFillItsVolumeNotItsHulls) {
  const sim::MeshPieces m = sim::decompose_mesh(io::read_mesh_file(cup_), MeshCollider::Auto, {}, "cup");
  EXPECT_NEAR(m.mesh_volume, kCupVolume, 1e-9);
  EXPECT_NEAR(m.hull_volume, kCupHull, 1e-9);
  ASSERT_TRUE(m.decomposed);
  EXPECT_GE(m.pieces.size(), 3u);  // a bottom and walls at the least
  EXPECT_LE(m.pieces.size(), 12u);
  // The pieces may overlap where walls meet and leave no gaps: within 15% of the cup's own
  // volume, and far below the 8e-4 of the single hull that a ball would rest on.
  const double v = total_volume(m);
  EXPECT_NEAR(v, kCupVolume, 0.15 * kCupVolume) << "pieces: " << m.pieces.size();
  EXPECT_LT(v, 0.85 * kCupHull);
  // No piece spans the cavity: a point in the middle of the hollow lies outside every piece.
  for (const sim::ConvexPiece& p : m.pieces) {
    Eigen::Vector3d lo = p.points[0], hi = p.points[0];
    for (const Eigen::Vector3d& q : p.points) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    const Eigen::Vector3d hollow(0, 0, 0.05);
    EXPECT_FALSE((hollow.array() > lo.array() + 1e-6).all() && (hollow.array() < hi.array() - 1e-6).all())
        << "a piece spans the hollow: " << lo.transpose() << " .. " << hi.transpose();
  }
}

TEST_F(Decompose, AConvexMeshStaysOneHull) {
  const std::string sphere = (dir_ / "sphere.obj").string();
  write(sphere, sphere_obj(0.03));
  const sim::MeshPieces m = load(sphere);
  EXPECT_FALSE(m.decomposed);
  ASSERT_EQ(m.pieces.size(), 1u);
  // Bullet's hull computer rounds to a fixed-point grid: measured 1.0005.
  EXPECT_NEAR(m.mesh_volume / m.hull_volume, 1.0, 2e-3);
  EXPECT_LE(m.pieces[0].points.size(), 62u);  // reduced to Bullet's sample directions
  // A box of cells (coplanar faces) too.
  const std::string box = (dir_ / "box.obj").string();
  std::set<Cell> cells;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) cells.insert({i, j, 0});
  write(box, cells_obj(cells, 0.05));
  const sim::MeshPieces b = load(box);
  EXPECT_FALSE(b.decomposed);
  EXPECT_EQ(b.pieces.size(), 1u);
  EXPECT_NEAR(b.pieces[0].volume, 0.15 * 0.1 * 0.05, 1e-9);  // float vertices
}

TEST_F(Decompose, TheHullSwitchKeepsACupOneHull) {
  const sim::MeshPieces m = load(cup_, MeshCollider::Hull);
  EXPECT_FALSE(m.decomposed);
  ASSERT_EQ(m.pieces.size(), 1u);
  EXPECT_NEAR(m.pieces[0].volume, kCupHull, 1e-9);
}

// The cup as the collider of a fixed link, a ball of 1.5 cm radius dropped 12 cm above its rim.
std::string cup_robot(const std::string& mesh, const std::string& decompose) {
  return "name: cup_stand\n"
         "collision: {decompose: " + decompose + "}\n"
         "links:\n"
         "  - {name: cup, inertial: {mass: 1, inertia: [1e-3, 1e-3, 1e-3, 0, 0, 0]}, collision: [{mesh: " + mesh + "}]}\n"
         "bases: [{name: cup}]\n";
}

Eigen::Vector3d drop_ball(const Model& m) {
  sim::World w(m);
  sim::ObjectSpec ball;
  ball.name = "ball";
  ball.geometry.kind = Geometry::Kind::Sphere;
  ball.geometry.radius = 0.015;
  ball.mass = 0.05;
  ball.friction = 0.8;
  ball.pose.translation() = Eigen::Vector3d(0.003, -0.002, kRim + 0.12);
  const int b = w.add_object(ball);
  for (int i = 0; i < 1500; ++i) w.step();  // 1.5 s: fallen, bounced, at rest
  EXPECT_LT(w.object_velocity(b).norm(), 1e-3);
  return w.object_pose(b).translation();
}

TEST_F(Decompose, ABallDroppedIntoTheCupRestsInsideIt) {
  const Model m = compile(read_yaml_robot(cup_robot(cup_, "auto"), (dir_ / "cup.yaml").string()));
  const Eigen::Vector3d p = drop_ball(m);
  // On the cavity's floor (2 cm) plus its radius, within the 1 mm margins; well below the rim.
  EXPECT_NEAR(p.z(), kCupFloor + 0.015, 3e-3) << p.transpose();
  EXPECT_LT(p.z() + 0.015, kRim);
  EXPECT_LT(std::abs(p.x()), 0.03);
  EXPECT_LT(std::abs(p.y()), 0.03);
}

TEST_F(Decompose, WithTheHullSwitchTheBallRestsOnTopOfTheCup) {
  const Model m = compile(read_yaml_robot(cup_robot(cup_, "hull"), (dir_ / "cup.yaml").string()));
  const Eigen::Vector3d p = drop_ball(m);
  EXPECT_NEAR(p.z(), kRim + 0.015, 3e-3) << p.transpose();
}

TEST_F(Decompose, TheSecondLoadReadsTheCacheAndGivesTheSamePieces) {
  const sim::ColliderCacheStats before = sim::collider_cache_stats();
  const sim::MeshPieces first = load(cup_);
  const std::string file = cache_file(cup_);
  ASSERT_FALSE(file.empty());
  EXPECT_EQ(fs::path(file).parent_path(), dir_ / "cache" / "colliders");
  EXPECT_TRUE(fs::exists(file));
  const sim::MeshPieces second = load(cup_);
  const sim::ColliderCacheStats after = sim::collider_cache_stats();
  EXPECT_EQ(after.misses - before.misses, 1);
  EXPECT_EQ(after.written - before.written, 1);
  EXPECT_EQ(after.hits - before.hits, 1);
  EXPECT_TRUE(first.decomposed);
  EXPECT_TRUE(same_pieces(first, second));
  EXPECT_EQ(first.mesh_volume, second.mesh_volume);
  // No temporary file is left beside it.
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(file).parent_path())) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST_F(Decompose, ACorruptTruncatedOrForeignCacheFileIsRebuilt) {
  const sim::MeshPieces good = load(cup_);
  const std::string file = cache_file(cup_);
  const std::string bytes = read_bytes(file);
  ASSERT_GT(bytes.size(), 200u);
  auto reload_rejects = [&](const std::string& what) {
    const sim::ColliderCacheStats before = sim::collider_cache_stats();
    const sim::MeshPieces again = load(cup_);
    const sim::ColliderCacheStats after = sim::collider_cache_stats();
    EXPECT_EQ(after.rejected - before.rejected, 1) << what;
    EXPECT_EQ(after.misses - before.misses, 1) << what;
    EXPECT_TRUE(same_pieces(good, again)) << what;
    EXPECT_EQ(read_bytes(file), bytes) << what << ": not written again";
  };
  write(file, bytes.substr(0, bytes.size() / 2));
  reload_rejects("truncated");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;  // one bit in a point
  write(file, flipped);
  reload_rejects("one byte changed");
  write(file, "");
  reload_rejects("empty");
  // The file of another mesh (its key differs) in this one's place.
  const std::string sphere = (dir_ / "sphere.obj").string();
  write(sphere, sphere_obj(0.03));
  load(sphere);
  write(file, read_bytes(cache_file(sphere)));
  reload_rejects("another mesh's file");
  // And the pieces are read back from the rebuilt file.
  const sim::ColliderCacheStats before = sim::collider_cache_stats();
  EXPECT_TRUE(same_pieces(good, load(cup_)));
  EXPECT_EQ(sim::collider_cache_stats().hits - before.hits, 1);
}

TEST_F(Decompose, AChangedMeshFileIsNotAnsweredFromTheCache) {
  const sim::MeshPieces cup = load(cup_);
  ASSERT_TRUE(cup.decomposed);
  // The same name now holds a box (another size and time): its own pieces, not the cup's.
  std::set<Cell> cells;
  for (int i = 0; i < 2; ++i) cells.insert({i, 0, 0});
  write(cup_, cells_obj(cells, 0.05));
  const sim::MeshPieces box = load(cup_);
  EXPECT_FALSE(box.decomposed);
  EXPECT_NEAR(box.pieces[0].volume, 0.1 * 0.05 * 0.05, 1e-9);
}

TEST_F(Decompose, AnUnwritableCacheFolderWarnsOnceAndTheRunGoesOn) {
  write(dir_ / "blocker", "a file where the cache folder should be");
  ::setenv("KLIMT_CACHE_DIR", (dir_ / "blocker").c_str(), 1);
  const sim::MeshPieces a = load(cup_);
  const sim::MeshPieces b = load(cup_);
  EXPECT_TRUE(a.decomposed);
  EXPECT_TRUE(same_pieces(a, b));
  const std::vector<std::string> warnings = take_warnings();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("collider cache"), std::string::npos) << warnings[0];
  // "off": no cache at all, no warning.
  ::setenv("KLIMT_CACHE_DIR", "off", 1);
  EXPECT_EQ(sim::collider_cache_folder(), "");
  EXPECT_TRUE(same_pieces(a, load(cup_)));
}

TEST_F(Decompose, TheCacheFolderFollowsXdgThenHome) {
  ::unsetenv("KLIMT_CACHE_DIR");
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  const std::string saved = xdg ? xdg : "";
  ::setenv("XDG_CACHE_HOME", "/somewhere/cache", 1);
  EXPECT_EQ(sim::collider_cache_folder(), "/somewhere/cache/klimt/colliders");
  ::unsetenv("XDG_CACHE_HOME");
  EXPECT_EQ(sim::collider_cache_folder(), std::string(std::getenv("HOME")) + "/.cache/klimt/colliders");
  if (xdg) ::setenv("XDG_CACHE_HOME", saved.c_str(), 1);
}

TEST_F(Decompose, ABadSwitchValueIsRefusedWithItsPlace) {
  test::expect_error([&] { read_yaml_robot(cup_robot(cup_, "convex"), "cup.yaml"); },
                     {"cup.yaml:2", "collision", "decompose 'convex'", "auto or hull"});
  test::expect_error([&] { read_yaml_robot("name: x\ncollision: {decomposition: hull}\nlinks: [{name: a}]\nbases: [{name: a}]\n", "x.yaml"); },
                     {"x.yaml:2", "decomposition"});
  const std::string robot = (dir_ / "cup.yaml").string();
  write(robot, cup_robot(cup_, "auto"));
  test::expect_error(
      [&] {
        read_scene_text("robots:\n  - {name: cup, model: " + robot + ", base: {xyz: [0, 0, 0]},\n     collision: {decompose: maybe}}\n",
                        "scene.yaml");
      },
      {"scene.yaml:3", "robot 'cup'", "decompose 'maybe'", "auto or hull"});
}

TEST_F(Decompose, TheSceneSwitchReachesTheColliders) {
  const std::string robot = (dir_ / "cup.yaml").string();
  write(robot, cup_robot(cup_, "auto"));
  const Scene s = read_scene_text("robots:\n  - {name: cup, model: " + robot + ", base: {xyz: [0, 0, 0]}, collision: {decompose: hull}}\n",
                                  "scene.yaml");
  ASSERT_EQ(s.robots.size(), 1u);
  ASSERT_TRUE(s.robots[0].collider.has_value());
  EXPECT_EQ(*s.robots[0].collider, MeshCollider::Hull);
  const Assembly a = assemble(s);
  for (const std::vector<Geometry>& list : a.model.collision)
    for (const Geometry& g : list) EXPECT_EQ(g.collider, MeshCollider::Hull);
}

TEST_F(Decompose, TheCliRefusesABadSwitchWithExitCode1) {
  const std::string robot = (dir_ / "bad.yaml").string();
  write(robot, cup_robot(cup_, "convex"));
  const std::string err = (dir_ / "err.txt").string();
  const int status = std::system((std::string(KLIMT_CLI) + " info " + robot + " >/dev/null 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string message = read_bytes(err);
  EXPECT_NE(message.find("bad.yaml:2"), std::string::npos) << message;
  EXPECT_NE(message.find("decompose 'convex'"), std::string::npos) << message;
}

}  // namespace
}  // namespace klimt
