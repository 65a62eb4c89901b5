// Collision shapes for Bullet from klimt geometry: primitives as primitives, meshes as convex
// hulls, one for a convex mesh and several for a concave one (decompose.hpp). Internal to
// klimt::sim.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "klimt/chain.hpp"
#include "sim/decompose.hpp"

namespace klimt::sim {

/// Owns every shape it made (Bullet shapes are not reference counted).
class ShapeStore {
 public:
  /// A shape for one geometry, centred as the geometry is (its origin is not applied). A
  /// decomposed mesh is a compound of its pieces. Throws klimt::Error naming `context` for an
  /// empty or unreadable mesh and bad sizes.
  btCollisionShape* make(const Geometry& geometry, const std::string& context);
  /// A compound of several geometries placed by X_CG (geometry frame in the collider frame).
  btCompoundShape* compound();
  /// Adds a geometry to `compound` at X_CG: one child, or the pieces of a decomposed mesh each
  /// as a child of its own (Bullet collides a compound in a compound through algorithms it makes
  /// and frees on the heap as the children meet; sim/kept_pairs.hpp collides flat ones).
  void add(btCompoundShape* compound, const btTransform& X_CG, const Geometry& geometry, const std::string& context);
  /// A small sphere for links that have no geometry at all (they still need a collider).
  btCollisionShape* placeholder();

 private:
  btCollisionShape* keep(btCollisionShape* shape);
  btCollisionShape* mesh(const Geometry& geometry, const std::string& context);
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  // The shape of each mesh (file, scale, mode) already made: a gripper's left and right fingers
  // share one (Bullet shapes hold no per-body state).
  std::map<std::tuple<std::string, double, double, double, MeshCollider>, btCollisionShape*> meshes_;
};

}  // namespace klimt::sim
