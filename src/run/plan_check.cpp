// The checks before a run, with the simulation's own collision shapes (sim::CollisionQuery:
// primitives, mesh hulls): at the start, the robots of a work cell apart and every robot free of
// itself (the pairs self-collision leaves out aside); along the planned reference, the moving
// links against the static objects (mass 0) and the ground. Free objects are not checked:
// grasping touches them on purpose.
#include <cmath>
#include <cstdio>
#include <memory>

#include "klimt/error.hpp"
#include "run/internal.hpp"
#include "sim/collision_query.hpp"

namespace klimt::run {

namespace {

constexpr double kTolerance = 0.005;  // m of overlap that counts as touching, not colliding

std::string mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f mm", m * 1000);
  return buf;
}

// What the simulation makes collide must not overlap at the start: robots of a work cell would
// explode apart in its first step, a robot whose links overlap (the pairs self-collision leaves
// out aside) would push itself apart. Each tree of bodies under the world is one robot on the
// ground with what is mounted on it.
void check_start(const Scene& scene, const Assembly& a, const ScenePlan& plan) {
  const Model& m = a.model;
  const sim::WorldOptions& w = scene.simulation.world;
  // The ignored pairs' links, located in the scene (whether self-collision is on or not).
  for (const auto& [x, y] : w.self_collision_ignore)
    for (const std::string& link : {x, y})
      if (m.body_index(link) < 0)
        throw Error(scene.simulation.self_collision_ignore_where + ": self_collision_ignore: the scene's robots have no link '" +
                    link + "' (links of a robot renamed in the assembly are named as it names them, e.g. 'right/link3')");
  const int n = static_cast<int>(m.bodies.size());
  std::vector<int> tree(n);
  int trees = 0;
  for (int b = 0; b < n; ++b) tree[b] = m.bodies[b].parent < 0 ? trees++ : tree[m.bodies[b].parent];
  std::vector<std::string> robot(trees);
  for (const AssembledRobot& r : a.robots)
    if (r.host.empty())
      for (int j : r.joints) robot[tree[m.joints[j].body]] = r.name;
  sim::CollisionQuery::Pairs pairs;
  pairs.between_trees = trees > 1;
  pairs.self = w.self_collision;
  if (!pairs.between_trees && !pairs.self) return;
  if (pairs.self) pairs.ignore = sim::self_collision_ignored(m, w);  // as sim::World leaves them out
  sim::CollisionQuery query(m, std::move(pairs));
  query.set_configuration(plan.q_start);
  for (const sim::Penetration& p : query.penetrations(kTolerance)) {
    const std::string links = "link '" + m.bodies[p.body_a].name + "' and link '" + m.bodies[p.body_b].name + "' by " + mm(p.depth);
    if (tree[p.body_a] != tree[p.body_b])
      throw Error(scene.source + ": robots '" + robot[tree[p.body_a]] + "' and '" + robot[tree[p.body_b]] + "' overlap at the start: " +
                  links + " (move a base or give 'initial:' joint values)");
    throw Error(scene.source + ": robot '" + robot[tree[p.body_a]] + "' collides with itself at the start: " + links +
                " (give 'initial:' joint values, or list the pair in simulation self_collision_ignore)");
  }
}

}  // namespace

void check_collisions(const Scene& scene, const Assembly& a, const ScenePlan& plan,
                      const std::vector<Eigen::Isometry3d>& poses) {
  const Model& m = a.model;
  // A collision shape that cannot be made (an unreadable mesh) is named with the scene.
  const auto shapes_of = [&](auto make) {
    try {
      return make();
    } catch (const Error& e) {
      const std::string what = e.what();
      if (what.rfind(scene.source, 0) == 0) throw;
      throw Error(scene.source + ": collision check: " + what);
    }
  };
  shapes_of([&] {
    check_start(scene, a, plan);
    return 0;
  });
  const sim::WorldOptions& w = scene.simulation.world;
  bool statics = false;
  for (const SceneObject& obj : scene.objects) statics = statics || obj.spec.mass == 0;
  if (!statics && !w.ground) return;
  sim::CollisionQuery::Pairs pairs;
  pairs.objects = pairs.ground = pairs.moving_only = true;
  const std::unique_ptr<sim::CollisionQuery> owned =
      shapes_of([&] { return std::make_unique<sim::CollisionQuery>(m, pairs); });
  sim::CollisionQuery& query = *owned;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const SceneObject& obj = scene.objects[o];
    if (obj.spec.mass != 0) continue;
    try {
      query.add_object(obj.spec.name, obj.spec.geometry, poses[o]);
    } catch (const Error& e) {
      throw Error(obj.where + ": collision check: " + e.what());
    }
  }
  if (w.ground) query.add_ground(w.ground_height);

  // Times to check: every 10 ms, the end, and the instants of steps.
  std::vector<double> times;
  for (double t = 0; t < plan.duration; t += 0.01) times.push_back(t);
  times.push_back(plan.duration);
  for (const ScenePlan::Step& s : plan.steps) times.push_back(s.t + 1e-6);

  const int n = m.nq;
  Eigen::VectorXd q(n), v(n), acc(n);
  for (double t : times) {
    plan.sample(t, q, v, acc);
    query.set_configuration(q);
    const std::vector<sim::Penetration> hits = query.penetrations(kTolerance);
    if (hits.empty()) continue;
    const sim::Penetration& p = hits.front();
    const int e = entry_at(plan, t);
    const std::string where = e >= 0 ? plan.entries[e].label : scene.source;
    throw Error(where + ": " + at_time(t) + ": the plan collides: link '" + m.bodies[p.body_a].name + "' would run into " +
                (p.ground ? std::string("the ground") : "object '" + p.object + "'") + " by " + mm(p.depth));
  }
}

}  // namespace klimt::run
