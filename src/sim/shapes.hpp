// Collision shapes for Bullet from klimt geometry: primitives as primitives, meshes as convex
// hulls of their vertices. Internal to klimt::sim.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <memory>
#include <string>
#include <vector>

#include "klimt/chain.hpp"

namespace klimt::sim {

/// Owns every shape it made (Bullet shapes are not reference counted).
class ShapeStore {
 public:
  /// A shape for one geometry, centred as the geometry is (its origin is not applied).
  /// Throws klimt::Error naming `context` for an empty or unreadable mesh and bad sizes.
  btCollisionShape* make(const Geometry& geometry, const std::string& context);
  /// A compound of several geometries placed by X_CG (geometry frame in the collider frame).
  btCompoundShape* compound();
  /// A small sphere for links that have no geometry at all (they still need a collider).
  btCollisionShape* placeholder();

 private:
  btCollisionShape* keep(btCollisionShape* shape);
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
};

/// The vertices of a mesh file, scaled, in the mesh's own frame as URDF tools read it (a Collada
/// file's up axis is ignored, as RViz does). Throws klimt::Error naming `context`.
std::vector<btVector3> read_mesh_vertices(const std::string& path, const Eigen::Vector3d& scale,
                                          const std::string& context);

}  // namespace klimt::sim
