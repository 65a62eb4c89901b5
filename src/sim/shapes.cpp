#include "sim/shapes.hpp"

#include "klimt/error.hpp"
#include "klimt/check.hpp"

namespace klimt::sim {

btCollisionShape* ShapeStore::keep(btCollisionShape* shape) {
  shapes_.emplace_back(shape);
  return shape;
}

btCompoundShape* ShapeStore::compound() {
  auto* shape = new btCompoundShape(/*enableDynamicAabbTree=*/false);
  keep(shape);
  return shape;
}

void ShapeStore::add(btCompoundShape* compound, const btTransform& X_CG, const Geometry& g, const std::string& context) {
  btCollisionShape* shape = make(g, context);
  if (!shape->isCompound()) {
    compound->addChildShape(X_CG, shape);
    return;
  }
  auto* pieces = static_cast<btCompoundShape*>(shape);
  for (int i = 0; i < pieces->getNumChildShapes(); ++i)
    compound->addChildShape(X_CG * pieces->getChildTransform(i), pieces->getChildShape(i));
}

btCollisionShape* ShapeStore::placeholder() { return keep(new btSphereShape(1e-3)); }

btCollisionShape* ShapeStore::mesh(const Geometry& g, const std::string& context) {
  const auto key = std::make_tuple(g.mesh_path, g.scale.x(), g.scale.y(), g.scale.z(), g.collider);
  if (const auto it = meshes_.find(key); it != meshes_.end()) return it->second;
  const MeshPieces m = mesh_pieces(g.mesh_path, g.scale, g.collider, DecomposeParams{}, context);
  auto hull = [&](const ConvexPiece& piece) {
    std::vector<btVector3> points;
    points.reserve(piece.points.size());
    for (const Eigen::Vector3d& p : piece.points) points.emplace_back(p.x(), p.y(), p.z());
    auto* shape = new btConvexHullShape(&points[0].x(), static_cast<int>(points.size()), sizeof(btVector3));
    // The pieces are the hulls themselves: a small margin, not Bullet's 0.04 m.
    shape->setMargin(0.001);
    return keep(shape);
  };
  btCollisionShape* shape = nullptr;
  if (m.pieces.size() == 1) {
    shape = hull(m.pieces.front());
  } else {
    // Bullet collides compounds of compounds: the pieces sit in the link's compound as one child.
    btCompoundShape* pieces = compound();
    for (const ConvexPiece& piece : m.pieces) pieces->addChildShape(btTransform::getIdentity(), hull(piece));
    shape = pieces;
  }
  meshes_.emplace(key, shape);
  return shape;
}

btCollisionShape* ShapeStore::make(const Geometry& g, const std::string& context) {
  auto positive = [&](double value, const char* what) {
    if (!(value > 0) || !std::isfinite(value))
      throw Error(context + ": " + what + " must be positive, got " + format_number(value));
  };
  switch (g.kind) {
    case Geometry::Kind::Box:
      for (int i = 0; i < 3; ++i) positive(g.size[i], "box size");
      return keep(new btBoxShape(btVector3(g.size.x() / 2, g.size.y() / 2, g.size.z() / 2)));
    case Geometry::Kind::Sphere:
      positive(g.radius, "sphere radius");
      return keep(new btSphereShape(g.radius));
    case Geometry::Kind::Cylinder:
      positive(g.radius, "cylinder radius");
      positive(g.length, "cylinder length");
      return keep(new btCylinderShapeZ(btVector3(g.radius, g.radius, g.length / 2)));
    case Geometry::Kind::Capsule:
      positive(g.radius, "capsule radius");
      if (!(g.length >= 0)) throw Error(context + ": capsule length must not be negative");
      return keep(new btCapsuleShapeZ(g.radius, g.length));
    case Geometry::Kind::Mesh:
      return mesh(g, context);
  }
  throw Error(context + ": unknown geometry kind");
}

}  // namespace klimt::sim
