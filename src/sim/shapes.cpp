#include "sim/shapes.hpp"

#include <BulletCollision/CollisionShapes/btShapeHull.h>

#include "klimt/error.hpp"
#include "klimt/check.hpp"
#include "io/mesh_file.hpp"

namespace klimt::sim {

std::vector<btVector3> read_mesh_vertices(const std::string& path, const Eigen::Vector3d& scale,
                                          const std::string& context) {
  // The one mesh loader (src/io/mesh_file.hpp) that the renderer uses too.
  io::MeshData mesh;
  try {
    mesh = io::read_mesh_file(path, scale);
  } catch (const Error& e) {
    throw Error(context + ": " + e.what());
  }
  std::vector<btVector3> vertices;
  vertices.reserve(mesh.positions.size());
  for (const Eigen::Vector3f& p : mesh.positions) vertices.emplace_back(p.x(), p.y(), p.z());
  if (vertices.size() < 4) throw Error(context + ": mesh '" + path + "' has fewer than 4 vertices");
  return vertices;
}

btCollisionShape* ShapeStore::keep(btCollisionShape* shape) {
  shapes_.emplace_back(shape);
  return shape;
}

btCompoundShape* ShapeStore::compound() {
  auto* shape = new btCompoundShape(/*enableDynamicAabbTree=*/false);
  keep(shape);
  return shape;
}

btCollisionShape* ShapeStore::placeholder() { return keep(new btSphereShape(1e-3)); }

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
    case Geometry::Kind::Mesh: {
      const std::vector<btVector3> vertices = read_mesh_vertices(g.mesh_path, g.scale, context);
      // The hull of every vertex, reduced to its extreme points: contact queries stay cheap.
      btConvexHullShape full(&vertices[0].x(), static_cast<int>(vertices.size()), sizeof(btVector3));
      // Bullet's default margin (0.04 m) would be baked into the reduced hull's points: a 0.1 m
      // cube came out 0.176 m wide.
      full.setMargin(0);
      btShapeHull hull(&full);
      hull.buildHull(0);
      auto* shape = new btConvexHullShape(&hull.getVertexPointer()->x(), hull.numVertices(), sizeof(btVector3));
      shape->setMargin(0.001);
      return keep(shape);
    }
  }
  throw Error(context + ": unknown geometry kind");
}

}  // namespace klimt::sim
