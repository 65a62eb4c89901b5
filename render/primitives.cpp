// Unit primitives as meshes (box, cylinder, sphere, cone, capsules per length/radius ratio), and
// the bounds of items.
#include <cmath>
#include <map>
#include <mutex>

#include "internal.hpp"

namespace klimt::render::detail {

namespace {

constexpr int kSegments = 48;  // around the axis
constexpr int kStacks = 24;    // pole to pole (sphere); per hemisphere: half of it

class Builder {
 public:
  std::uint32_t vertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
    Vertex v{};
    const Eigen::Vector3d u = n.normalized();
    for (int k = 0; k < 3; ++k) {
      v.position[k] = static_cast<float>(p[k]);
      v.normal[k] = static_cast<float>(u[k]);
    }
    v.rgba[0] = v.rgba[1] = v.rgba[2] = v.rgba[3] = 255;
    mesh_.vertices.push_back(v);
    return static_cast<std::uint32_t>(mesh_.vertices.size() - 1);
  }
  void triangle(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    mesh_.indices.insert(mesh_.indices.end(), {a, b, c});
  }
  void quad(std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {  // counter-clockwise
    triangle(a, b, c);
    triangle(a, c, d);
  }
  // A disc of radius r at height z facing +z (up) or -z.
  void disc(double r, double z, bool up) {
    const Eigen::Vector3d n(0, 0, up ? 1 : -1);
    const std::uint32_t centre = vertex({0, 0, z}, n);
    const std::uint32_t first = static_cast<std::uint32_t>(mesh_.vertices.size());
    for (int i = 0; i < kSegments; ++i) {
      const double a = 2 * M_PI * i / kSegments;
      vertex({r * std::cos(a), r * std::sin(a), z}, n);
    }
    for (int i = 0; i < kSegments; ++i) {
      const std::uint32_t a = first + i, b = first + (i + 1) % kSegments;
      if (up) triangle(centre, a, b);
      else triangle(centre, b, a);
    }
  }
  // Rings of a surface of revolution: ring k at height z[k] with radius r[k] and the normal's
  // (radial, axial) parts nr[k], nz[k]; consecutive rings are joined by quads.
  void revolve(const std::vector<double>& z, const std::vector<double>& r, const std::vector<double>& nr,
               const std::vector<double>& nz) {
    const std::uint32_t first = static_cast<std::uint32_t>(mesh_.vertices.size());
    for (std::size_t k = 0; k < z.size(); ++k)
      for (int i = 0; i <= kSegments; ++i) {
        const double a = 2 * M_PI * (i % kSegments) / kSegments, c = std::cos(a), s = std::sin(a);
        vertex({r[k] * c, r[k] * s, z[k]}, {nr[k] * c, nr[k] * s, nz[k]});
      }
    const std::uint32_t stride = kSegments + 1;
    for (std::size_t k = 0; k + 1 < z.size(); ++k)
      for (int i = 0; i < kSegments; ++i) {
        const std::uint32_t a = first + static_cast<std::uint32_t>(k) * stride + i;
        const std::uint32_t b = a + 1, c = a + stride + 1, d = a + stride;
        if (r[k] == 0) triangle(a, c, d);           // pole at the bottom
        else if (r[k + 1] == 0) triangle(a, b, d);  // pole at the top
        else quad(a, b, c, d);
      }
  }
  Mesh finish() {
    Mesh::Part part;
    part.index_count = static_cast<std::uint32_t>(mesh_.indices.size());
    mesh_.parts = {part};
    finish_mesh(mesh_);
    return std::move(mesh_);
  }

 private:
  Mesh mesh_;
};

Mesh make_box() {
  Builder b;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign : {-1, 1}) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      // Two tangents u, v with u x v = n.
      Eigen::Vector3d u = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
      u[(axis + 1) % 3] = 1;
      v[(axis + 2) % 3] = 1;
      if (sign < 0) std::swap(u, v);
      const Eigen::Vector3d c = 0.5 * n;
      const std::uint32_t a = b.vertex(c - 0.5 * u - 0.5 * v, n), p = b.vertex(c + 0.5 * u - 0.5 * v, n),
                          q = b.vertex(c + 0.5 * u + 0.5 * v, n), d = b.vertex(c - 0.5 * u + 0.5 * v, n);
      b.quad(a, p, q, d);
    }
  return b.finish();
}

Mesh make_cylinder() {
  Builder b;
  b.revolve({-0.5, 0.5}, {1, 1}, {1, 1}, {0, 0});
  b.disc(1, 0.5, true);
  b.disc(1, -0.5, false);
  return b.finish();
}

std::vector<double> sphere_rings(int stacks, double from, double to) {
  std::vector<double> phi;
  for (int k = 0; k <= stacks; ++k) phi.push_back(from + (to - from) * k / stacks);
  return phi;
}

// A sphere of radius 1 whose upper half is raised by `half_length` and lower half lowered by it.
Mesh make_capsule(double half_length) {
  std::vector<double> z, r, nr, nz;
  auto add = [&](double phi, double offset) {
    const double c = std::cos(phi), s = std::sin(phi);
    z.push_back(s + offset);
    r.push_back(std::abs(c) < 1e-12 ? 0 : c);
    nr.push_back(c);
    nz.push_back(s);
  };
  for (double phi : sphere_rings(kStacks / 2, -M_PI / 2, 0)) add(phi, -half_length);
  for (double phi : sphere_rings(kStacks / 2, 0, M_PI / 2)) add(phi, half_length);
  Builder b;
  b.revolve(z, r, nr, nz);
  return b.finish();
}

Mesh make_cone() {
  Builder b;
  // Slanted side: the normal of a cone of radius 1 and height 1 leans by 45 degrees.
  b.revolve({-0.5, 0.5}, {1, 0}, {1, 1}, {1, 1});
  b.disc(1, -0.5, false);
  return b.finish();
}

}  // namespace

const Mesh& unit_box() {
  static const Mesh mesh = make_box();
  return mesh;
}
const Mesh& unit_cylinder() {
  static const Mesh mesh = make_cylinder();
  return mesh;
}
const Mesh& unit_sphere() {
  static const Mesh mesh = make_capsule(0);
  return mesh;
}
const Mesh& unit_cone() {
  static const Mesh mesh = make_cone();
  return mesh;
}

MeshHandle capsule(double length_over_radius) {
  static std::mutex mutex;
  static std::map<long, MeshHandle> cache;
  // Ratios equal to 1/1000 share one mesh.
  const long key = std::lround(std::max(0.0, length_over_radius) * 1000);
  std::lock_guard<std::mutex> lock(mutex);
  MeshHandle& mesh = cache[key];
  if (!mesh) mesh = std::make_shared<Mesh>(make_capsule(0.5 * static_cast<double>(key) / 1000));
  return mesh;
}

Eigen::Vector3d primitive_scale(const Item& item) {
  switch (item.shape) {
    case Shape::Box:
      return item.size;
    case Shape::Cylinder:
    case Shape::Cone:
      return {item.size.x(), item.size.x(), item.size.z()};
    case Shape::Sphere:
    case Shape::Capsule:
      return Eigen::Vector3d::Constant(item.size.x());
    case Shape::Mesh:
      break;
  }
  return Eigen::Vector3d::Ones();
}

Eigen::AlignedBox3d local_bounds(const Item& item) {
  const Eigen::Vector3d& s = item.size;
  switch (item.shape) {
    case Shape::Mesh:
      return item.mesh ? item.mesh->bounds : Eigen::AlignedBox3d();
    case Shape::Box:
      return {-0.5 * s, 0.5 * s};
    case Shape::Cylinder:
    case Shape::Cone:
      return {Eigen::Vector3d(-s.x(), -s.x(), -0.5 * s.z()), Eigen::Vector3d(s.x(), s.x(), 0.5 * s.z())};
    case Shape::Sphere:
      return {Eigen::Vector3d::Constant(-s.x()), Eigen::Vector3d::Constant(s.x())};
    case Shape::Capsule:
      return {Eigen::Vector3d(-s.x(), -s.x(), -0.5 * s.z() - s.x()), Eigen::Vector3d(s.x(), s.x(), 0.5 * s.z() + s.x())};
  }
  return {};
}

Eigen::AlignedBox3d world_bounds(const Item& item) {
  const Eigen::AlignedBox3d local = local_bounds(item);
  Eigen::AlignedBox3d world;
  if (local.isEmpty()) return world;
  for (int corner = 0; corner < 8; ++corner)
    world.extend(item.X_WG * local.corner(static_cast<Eigen::AlignedBox3d::CornerType>(corner)));
  return world;
}

}  // namespace klimt::render::detail

namespace klimt::render {

namespace {

// `mesh` with the index runs `runs` (one per part) and only the vertices they use.
Mesh compact(const Mesh& mesh, const std::vector<std::uint32_t>& indices,
             const std::vector<std::pair<std::uint32_t, std::uint32_t>>& runs) {
  Mesh out;
  out.path = mesh.path;
  out.scale = mesh.scale;
  out.bounds = mesh.bounds;
  out.closed = mesh.closed;
  out.solid = mesh.solid;
  std::vector<std::uint32_t> remap(mesh.vertices.size(), UINT32_MAX);
  for (size_t p = 0; p < runs.size(); ++p) {
    Mesh::Part part = p < mesh.parts.size() ? mesh.parts[p] : Mesh::Part{};
    part.first_index = static_cast<std::uint32_t>(out.indices.size());
    for (std::uint32_t k = runs[p].first; k < runs[p].first + runs[p].second; ++k) {
      std::uint32_t& r = remap[indices[k]];
      if (r == UINT32_MAX) {
        r = static_cast<std::uint32_t>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[indices[k]]);
      }
      out.indices.push_back(r);
    }
    part.index_count = static_cast<std::uint32_t>(out.indices.size()) - part.first_index;
    out.parts.push_back(part);
  }
  return out;
}

}  // namespace

Mesh item_mesh(const Item& item, std::size_t max_triangles) {
  if (item.shape == Shape::Mesh) {
    if (!item.mesh) return {};
    const Mesh& m = *item.mesh;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;
    for (const Mesh::Part& p : m.parts) runs.emplace_back(p.first_index, p.index_count);
    if (m.parts.empty()) runs.emplace_back(0, static_cast<std::uint32_t>(m.indices.size()));
    if (max_triangles == 0 || m.triangles() <= max_triangles || m.lods.empty()) return compact(m, m.indices, runs);
    const Mesh::Lod* lod = &m.lods.back();
    for (const Mesh::Lod& l : m.lods)
      if (l.triangles() <= max_triangles) {
        lod = &l;
        break;
      }
    runs.assign(lod->parts.begin(), lod->parts.end());
    return compact(m, lod->indices, runs);
  }
  // Primitives: the renderer's unit shapes, scaled (normals by the inverse scale).
  Mesh m;
  Eigen::Vector3d s = detail::primitive_scale(item);
  switch (item.shape) {
    case Shape::Box: m = detail::unit_box(); break;
    case Shape::Cylinder: m = detail::unit_cylinder(); break;
    case Shape::Sphere: m = detail::unit_sphere(); break;
    case Shape::Cone: m = detail::unit_cone(); break;
    case Shape::Capsule: m = *detail::capsule(item.size.z() / std::max(item.size.x(), 1e-9)); break;
    case Shape::Mesh: break;
  }
  for (Vertex& v : m.vertices) {
    Eigen::Vector3d n;
    for (int k = 0; k < 3; ++k) {
      v.position[k] = static_cast<float>(v.position[k] * s[k]);
      n[k] = v.normal[k] / std::max(std::abs(s[k]), 1e-12);
    }
    n.normalize();
    for (int k = 0; k < 3; ++k) v.normal[k] = static_cast<float>(n[k]);
  }
  if (m.parts.empty()) {
    Mesh::Part p;
    p.index_count = static_cast<std::uint32_t>(m.indices.size());
    m.parts.push_back(p);
  }
  m.lods.clear();
  return m;
}

}  // namespace klimt::render
