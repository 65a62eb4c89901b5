// The plan's collision check: the moving links' collision shapes (as oriented bounding boxes,
// meshes by their bounds) against the static objects (mass 0) and the ground, along the planned
// reference. Free objects are not checked: grasping touches them on purpose. Self collision is
// left to the simulation; the robots of a work cell are checked against each other at the start.
#include <cmath>
#include <cstdio>

#include "klimt/error.hpp"
#include "klimt/render.hpp"
#include "run/internal.hpp"

namespace klimt::run {

bool geometry_box(const Geometry& g, Obb& box) {
  box.X_WB = g.origin.transform();
  switch (g.kind) {
    case Geometry::Kind::Box: box.half = 0.5 * g.size; return g.size.minCoeff() > 0;
    case Geometry::Kind::Cylinder: box.half = {g.radius, g.radius, 0.5 * g.length}; return g.radius > 0;
    case Geometry::Kind::Sphere: box.half = Eigen::Vector3d::Constant(g.radius); return g.radius > 0;
    case Geometry::Kind::Capsule: box.half = {g.radius, g.radius, 0.5 * g.length + g.radius}; return g.radius > 0;
    case Geometry::Kind::Mesh: {
      if (g.mesh_path.empty()) return false;
      // An unreadable mesh throws: a check that went on without it would pass a plan it never saw.
      const render::MeshHandle mesh = render::MeshCache::shared().get(g.mesh_path, g.scale);
      if (mesh->bounds.isEmpty()) return false;
      box.X_WB = box.X_WB * Eigen::Translation3d(mesh->bounds.center());
      box.half = 0.5 * mesh->bounds.sizes();
      return true;
    }
  }
  return false;
}

double overlap(const Obb& a, const Obb& b) {
  const Eigen::Matrix3d A = a.X_WB.linear(), B = b.X_WB.linear();
  const Eigen::Vector3d d = b.X_WB.translation() - a.X_WB.translation();
  double least = kInf;
  auto axis = [&](const Eigen::Vector3d& L) {
    const double ra = a.half.dot((A.transpose() * L).cwiseAbs());
    const double rb = b.half.dot((B.transpose() * L).cwiseAbs());
    least = std::min(least, ra + rb - std::abs(d.dot(L)));
  };
  for (int i = 0; i < 3; ++i) {
    axis(A.col(i));
    axis(B.col(i));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d L = A.col(i).cross(B.col(j));
      if (L.norm() > 1e-9) axis(L.normalized());
    }
  return least;
}

namespace {

constexpr double kTolerance = 0.005;  // m of overlap that counts as touching, not colliding

std::string mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", m * 1000);
  return buf;
}

}  // namespace

namespace {

// The robots of a work cell collide with each other in the simulation; overlapping at the start
// they would explode apart in its first step. Each tree of bodies under the world is one robot on
// the ground with what is mounted on it.
void check_robots_apart(const Scene& scene, const Assembly& a) {
  const Model& m = a.model;
  const int n = static_cast<int>(m.bodies.size());
  std::vector<int> tree(n);
  int trees = 0;
  for (int b = 0; b < n; ++b) tree[b] = m.bodies[b].parent < 0 ? trees++ : tree[m.bodies[b].parent];
  if (trees < 2) return;
  std::vector<std::string> robot(trees);
  for (const AssembledRobot& r : a.robots)
    if (r.host.empty())
      for (int j : r.joints) robot[tree[m.joints[j].body]] = r.name;
  Data d(m);
  fk(m, d, a.q_start);
  struct Shape {
    int body;
    Obb box;
  };
  std::vector<Shape> shapes;
  for (int b = 0; b < n; ++b)
    for (const Geometry& g : m.collision[b]) {
      Obb box;
      try {
        if (!geometry_box(g, box)) continue;
      } catch (const Error& e) {
        throw Error(scene.source + ": collision check: link '" + m.bodies[b].name + "': " + e.what());
      }
      box.X_WB = d.X_WB[b] * box.X_WB;
      shapes.push_back({b, box});
    }
  for (size_t i = 0; i < shapes.size(); ++i)
    for (size_t k = i + 1; k < shapes.size(); ++k) {
      const int bi = shapes[i].body, bk = shapes[k].body;
      if (tree[bi] == tree[bk]) continue;
      const double depth = overlap(shapes[i].box, shapes[k].box);
      if (depth > kTolerance)
        throw Error(scene.source + ": robots '" + robot[tree[bi]] + "' and '" + robot[tree[bk]] + "' overlap at the start: link '" +
                    m.bodies[bi].name + "' and link '" + m.bodies[bk].name + "' by " + mm(depth) +
                    " (their bounding boxes; move a base or give 'initial:' joint values)");
    }
}

}  // namespace

void check_collisions(const Scene& scene, const Assembly& a, const ScenePlan& plan,
                      const std::vector<Eigen::Isometry3d>& poses) {
  const Model& m = a.model;
  // The moving bodies' shapes in their body frames.
  struct Shape {
    int body;
    Obb box;
  };
  std::vector<Shape> shapes;
  for (int b = 0; b < static_cast<int>(m.bodies.size()); ++b) {
    bool moves = false;
    for (int k = b; k >= 0 && !moves; k = m.bodies[k].parent) moves = m.bodies[k].joint >= 0;
    if (!moves) continue;
    for (const Geometry& g : m.collision[b]) {
      Obb box;
      try {
        if (geometry_box(g, box)) shapes.push_back({b, box});
      } catch (const Error& e) {
        throw Error(scene.source + ": collision check: link '" + m.bodies[b].name + "': " + e.what());
      }
    }
  }
  struct Static {
    std::string name;
    Obb box;
  };
  std::vector<Static> statics;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const SceneObject& obj = scene.objects[o];
    if (obj.spec.mass != 0) continue;
    Geometry g = obj.spec.geometry;
    g.origin = Origin{};
    Obb box;
    try {
      if (!geometry_box(g, box)) continue;
    } catch (const Error& e) {
      throw Error(obj.where + ": collision check: " + e.what());
    }
    box.X_WB = poses[o] * box.X_WB;
    statics.push_back({obj.spec.name, box});
  }
  check_robots_apart(scene, a);
  const sim::WorldOptions& w = scene.simulation.world;
  if (shapes.empty() || (statics.empty() && !w.ground)) return;

  // Times to check: every 10 ms, the end, and the instants of steps.
  std::vector<double> times;
  for (double t = 0; t < plan.duration; t += 0.01) times.push_back(t);
  times.push_back(plan.duration);
  for (const ScenePlan::Step& s : plan.steps) times.push_back(s.t + 1e-6);

  Data d(m);
  const int n = m.nq;
  Eigen::VectorXd q(n), v(n), acc(n);
  for (double t : times) {
    plan.sample(t, q, v, acc);
    fk(m, d, q);
    for (const Shape& s : shapes) {
      Obb box = s.box;
      box.X_WB = d.X_WB[s.body] * s.box.X_WB;
      auto fail = [&](const std::string& what, double depth) {
        const int e = entry_at(plan, t);
        const std::string where = e >= 0 ? plan.entries[e].label : scene.source;
        throw Error(where + ": " + at_time(t) + ": the plan collides: link '" + m.bodies[s.body].name + "' would run into " +
                    what + " by " + mm(depth));
      };
      if (w.ground) {
        const Eigen::Matrix3d R = box.X_WB.linear();
        const double reach = box.half.dot(R.row(2).transpose().cwiseAbs());
        const double depth = w.ground_height - (box.X_WB.translation().z() - reach);
        if (depth > kTolerance) fail("the ground", depth);
      }
      for (const Static& st : statics) {
        const double depth = overlap(box, st.box);
        if (depth > kTolerance) fail("object '" + st.name + "'", depth);
      }
    }
  }
}

}  // namespace klimt::run
