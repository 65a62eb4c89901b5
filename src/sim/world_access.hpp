// The Bullet objects behind a sim::World, for the benchmark that steps the same multibody with
// bare Bullet code (bench/compare.cpp) and for tests. Not part of the public API.
#pragma once

class btMultiBody;
class btMultiBodyDynamicsWorld;

namespace klimt::sim {

class World;

struct WorldAccess {
  static btMultiBodyDynamicsWorld* bullet_world(World& world);
  /// The multibody of one tree of bodies under the world (one per robot; klimt::Error for none).
  static btMultiBody* multibody(World& world, int tree = 0);
  /// The pairs of colliders whose boxes overlap now (Bullet's broadphase). No allocation.
  static int overlapping_pairs(World& world);
};

}  // namespace klimt::sim
