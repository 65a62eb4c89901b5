// The Bullet objects behind a sim::World, for the benchmark that steps the same multibody with
// bare Bullet code (bench/compare.cpp). Not part of the public API.
#pragma once

class btMultiBody;
class btMultiBodyDynamicsWorld;

namespace klimt::sim {

class World;

struct WorldAccess {
  static btMultiBodyDynamicsWorld* bullet_world(World& world);
  static btMultiBody* multibody(World& world);
};

}  // namespace klimt::sim
