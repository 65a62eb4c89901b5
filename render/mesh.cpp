// Meshes through the one mesh loader (src/io/mesh_file.hpp): read once, flattened into one vertex and index array per file with one
// part per material, scale applied, and shared through MeshCache.
#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <unordered_map>

#include "internal.hpp"
#include "io/mesh_file.hpp"
#include "klimt/error.hpp"
#include "klimt/check.hpp"

namespace klimt::render {

namespace {

// Squared distance from p to the triangle abc: the closest point by the triangle's Voronoi
// regions (vertices, edges, face), as in Ericson, Real-Time Collision Detection, 5.1.5.
double squared_distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (ap - ab * (d1 / (d1 - d3))).squaredNorm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (ap - ac * (d2 / (d2 - d6))).squaredNorm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))).squaredNorm();
  const double denom = 1 / (va + vb + vc);
  return (ap - ab * (vb * denom) - ac * (vc * denom)).squaredNorm();
}

// How far the surface of `indices` (a simplification of `mesh`) lies from the full mesh: the
// largest distance from a vertex of the full mesh to it, found with a grid of cells of edge
// `reach`. A vertex with no triangle within `reach` counts as `reach` away, so the answer is
// exact below `reach` and at least `reach` otherwise.
double deviation(const Mesh& mesh, const std::vector<std::uint32_t>& indices, double reach) {
  auto position = [&](std::uint32_t i) {
    const float* q = mesh.vertices[i].position;
    return Eigen::Vector3d(q[0], q[1], q[2]);
  };
  const Eigen::Vector3d origin = mesh.bounds.min();
  auto cell = [&](const Eigen::Vector3d& p) {
    return ((p - origin) / reach).array().floor().cast<std::int64_t>().eval();
  };
  // 21 bits per coordinate: meshes of up to two million cells a side.
  auto key = [](std::int64_t x, std::int64_t y, std::int64_t z) {
    return (static_cast<std::uint64_t>(x + (1 << 20)) << 42) | (static_cast<std::uint64_t>(y + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(z + (1 << 20));
  };
  // The grid: cells numbered as first met, then the triangles of cell i at
  // members[first[i]] .. members[first[i + 1]] (a counting sort). Triangles whose box spans many
  // cells (large flat faces the simplifier left) are checked by every vertex instead.
  std::unordered_map<std::uint64_t, std::uint32_t> cells;
  cells.reserve(indices.size() / 2);
  std::vector<std::uint32_t> entry_cell, entry_triangle, first, large;
  for (std::uint32_t t = 0; t + 2 < indices.size(); t += 3) {
    Eigen::AlignedBox3d box;
    for (int k = 0; k < 3; ++k) box.extend(position(indices[t + k]));
    const auto lo = cell(box.min()), hi = cell(box.max());
    if ((hi - lo + 1).prod() > 64) {
      large.push_back(t);
      continue;
    }
    for (std::int64_t x = lo[0]; x <= hi[0]; ++x)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y)
        for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
          const auto id = cells.emplace(key(x, y, z), static_cast<std::uint32_t>(cells.size())).first->second;
          entry_cell.push_back(id);
          entry_triangle.push_back(t);
        }
  }
  first.assign(cells.size() + 1, 0);
  for (std::uint32_t c : entry_cell) ++first[c + 1];
  for (std::size_t i = 1; i < first.size(); ++i) first[i] += first[i - 1];
  std::vector<std::uint32_t> members(entry_cell.size()), fill(first.begin(), first.end() - 1);
  for (std::size_t e = 0; e < entry_cell.size(); ++e) members[fill[entry_cell[e]]++] = entry_triangle[e];
  // Vertices the level keeps lie on it.
  std::vector<bool> kept(mesh.vertices.size(), false);
  for (std::uint32_t i : indices) kept[i] = true;
  double worst2 = 0;
  for (std::uint32_t v = 0; v < mesh.vertices.size(); ++v) {
    if (kept[v]) continue;
    const Eigen::Vector3d p = position(v);
    const auto c = cell(p);
    double nearest2 = reach * reach;
    // Only vertices that could raise the maximum need their exact distance; the own cell first.
    auto check = [&](std::uint32_t t) {
      nearest2 = std::min(nearest2, squared_distance_to_triangle(p, position(indices[t]), position(indices[t + 1]),
                                                                 position(indices[t + 2])));
    };
    auto search = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      const auto it = cells.find(key(x, y, z));
      if (it == cells.end()) return;
      for (std::uint32_t e = first[it->second]; e < first[it->second + 1] && nearest2 > worst2; ++e) check(members[e]);
    };
    search(c[0], c[1], c[2]);
    for (std::int64_t x = c[0] - 1; x <= c[0] + 1 && nearest2 > worst2; ++x)
      for (std::int64_t y = c[1] - 1; y <= c[1] + 1 && nearest2 > worst2; ++y)
        for (std::int64_t z = c[2] - 1; z <= c[2] + 1 && nearest2 > worst2; ++z)
          if (x != c[0] || y != c[1] || z != c[2]) search(x, y, z);
    for (std::size_t k = 0; k < large.size() && nearest2 > worst2; ++k) check(large[k]);
    worst2 = std::max(worst2, nearest2);
  }
  return std::sqrt(worst2);
}

}  // namespace

namespace detail {

void finish_mesh(Mesh& mesh) {
  mesh.bounds.setEmpty();
  for (const Vertex& v : mesh.vertices)
    mesh.bounds.extend(Eigen::Vector3d(v.position[0], v.position[1], v.position[2]));
  // Weld vertices by position, then count directed edges: a consistently oriented surface uses
  // each directed edge once; a closed one also uses each edge's twin.
  std::unordered_map<std::string, std::uint32_t> weld;
  std::vector<std::uint32_t> id(mesh.vertices.size());
  weld.reserve(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    float q[3];
    for (int k = 0; k < 3; ++k) q[k] = mesh.vertices[i].position[k] + 0.0f;  // -0 and +0 are one point
    const std::string key(reinterpret_cast<const char*>(q), sizeof q);
    id[i] = weld.emplace(key, static_cast<std::uint32_t>(weld.size())).first->second;
  }
  std::unordered_map<std::uint64_t, int> edges;
  edges.reserve(mesh.indices.size());
  auto key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
  bool consistent = true;
  double cx = 0, cy = 0, cz = 0;
  if (!mesh.bounds.isEmpty()) {
    cx = 0.5 * (mesh.bounds.min().x() + mesh.bounds.max().x());
    cy = 0.5 * (mesh.bounds.min().y() + mesh.bounds.max().y());
    cz = 0.5 * (mesh.bounds.min().z() + mesh.bounds.max().z());
  }
  double volume = 0;  // six times the signed volume (divergence theorem), about the centre
  auto p = [&](std::uint32_t i) {
    const float* q = mesh.vertices[i].position;
    return Eigen::Vector3d(q[0] - cx, q[1] - cy, q[2] - cz);
  };
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const std::uint32_t i0 = mesh.indices[t], i1 = mesh.indices[t + 1], i2 = mesh.indices[t + 2];
    volume += p(i0).dot(p(i1).cross(p(i2)));
    const std::uint32_t a = id[i0], b = id[i1], d = id[i2];
    if (a == b || b == d || d == a) continue;  // degenerate
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, d}, std::pair{d, a}})
      if (++edges[key(u, v)] > 1) consistent = false;
  }
  std::size_t boundary = 0;
  for (const auto& [k, n] : edges)
    if (edges.find(key(static_cast<std::uint32_t>(k & 0xffffffffu), static_cast<std::uint32_t>(k >> 32))) == edges.end())
      ++boundary;
  mesh.closed = consistent && boundary == 0 && !edges.empty();
  mesh.solid = consistent && !edges.empty() && boundary * 20 < edges.size() && volume > 0;
}

void build_lods(Mesh& mesh) {
  if (mesh.vertices.empty()) return;
  const float* positions = mesh.vertices[0].position;
  const std::size_t n_vertices = mesh.vertices.size();
  // Vertex-cache order: llvmpipe shades the vertices of a run of triangles once each, so
  // triangles that share corners should come close together.
  for (const Mesh::Part& part : mesh.parts) {
    std::uint32_t* run = mesh.indices.data() + part.first_index;
    meshopt_optimizeVertexCache(run, run, part.index_count, n_vertices);
  }
  mesh.lods.clear();
  if (mesh.triangles() < 2000) return;
  // meshoptimizer's errors are relative to the mesh's extent.
  const double extent = meshopt_simplifyScale(positions, n_vertices, sizeof(Vertex));
  if (!(extent > 0)) return;
  std::vector<std::uint32_t> scratch, part_source;
  std::size_t previous = mesh.indices.size();
  const double size = mesh.bounds.diagonal().norm();
  // Levels a factor of two apart in error, from a thousandth of the extent (for a 20 cm link:
  // 0.2 mm, a pixel when it fills a 4K picture) to a sixteenth of it.
  for (double relative = 1.0 / 1024; relative <= 1.0 / 16; relative *= 2) {
    Mesh::Lod lod;
    for (std::size_t p = 0; p < mesh.parts.size(); ++p) {
      // Each level from the one before (less work; the error is measured against the full mesh).
      const std::uint32_t* source = mesh.indices.data() + mesh.parts[p].first_index;
      std::size_t source_count = mesh.parts[p].index_count;
      if (!mesh.lods.empty()) {
        source = mesh.lods.back().indices.data() + mesh.lods.back().parts[p].first;
        source_count = mesh.lods.back().parts[p].second;
      }
      // The simplifier's set-up is linear in the vertices it is given: give it the part's range.
      const auto [lo, hi] = std::minmax_element(source, source + source_count);
      const std::uint32_t base = source_count ? *lo : 0, range = source_count ? *hi - base + 1 : 0;
      part_source.assign(source, source + source_count);
      for (std::uint32_t& i : part_source) i -= base;
      scratch.resize(source_count);
      const float* part_positions = mesh.vertices[base].position;
      // Its errors are relative to the extent of those vertices; the target is the whole mesh's.
      const double part_extent = meshopt_simplifyScale(part_positions, range, sizeof(Vertex));
      const auto target = static_cast<float>(part_extent > 0 ? relative * extent / part_extent : relative);
      // Borders stay where they are, so that parts (materials) meeting there do not open cracks.
      const std::size_t count = meshopt_simplify(scratch.data(), part_source.data(), source_count, part_positions,
                                                 range, sizeof(Vertex), 0, target, meshopt_SimplifyLockBorder, nullptr);
      meshopt_optimizeVertexCache(scratch.data(), scratch.data(), count, range);
      for (std::size_t i = 0; i < count; ++i) scratch[i] += base;
      lod.parts.emplace_back(static_cast<std::uint32_t>(lod.indices.size()), static_cast<std::uint32_t>(count));
      lod.indices.insert(lod.indices.end(), scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(count));
    }
    // A level must save a tenth of the triangles of the one before it to be worth keeping
    // (meshes with many open borders stop early: borders only shorten along themselves).
    if (lod.indices.size() * 10 > previous * 9) continue;
    // The simplifier's own error is a quadric estimate (a kind of mean); the renderer needs the
    // largest deviation, which is measured (on the Panda's links 2 to 4 times the estimate).
    // The search reaches a few times the target; a level found beyond it is measured again
    // farther out, and one farther off than a tenth of the mesh's size is of no use.
    double reach = std::min(8 * relative * extent, 0.1 * size), error = 0;
    while ((error = deviation(mesh, lod.indices, reach)) >= reach && reach < 0.1 * size)
      reach = std::min(4 * reach, 0.1 * size);
    if (error >= reach) break;
    lod.error = std::max(error, mesh.lods.empty() ? 0.0 : mesh.lods.back().error);
    previous = lod.indices.size();
    mesh.lods.push_back(std::move(lod));
  }
}

}  // namespace detail

MeshHandle load_mesh(const std::string& path, const Eigen::Vector3d& scale) {
  // The one mesh loader (src/io/mesh_file.hpp): assimp's formats and the CAD scene graphs.
  const io::MeshData data = io::read_mesh_file(path, scale);
  auto mesh = std::make_shared<Mesh>();
  mesh->path = path;
  mesh->scale = scale;
  mesh->vertices.resize(data.positions.size());
  for (std::size_t i = 0; i < data.positions.size(); ++i) {
    Vertex& v = mesh->vertices[i];
    for (int k = 0; k < 3; ++k) {
      v.position[k] = data.positions[i][k];
      v.normal[k] = data.normals[i][k];
    }
    const auto bytes = detail::to_bytes(data.colors[i].cast<double>());
    std::memcpy(v.rgba, bytes.data(), 4);
  }
  mesh->indices = data.indices;
  for (const io::MeshData::Part& p : data.parts) {
    Mesh::Part part;
    part.first_index = p.first_index;
    part.index_count = p.index_count;
    part.has_color = p.has_color;
    part.vertex_colors = p.vertex_colors;
    for (int k = 0; k < 4; ++k) part.color[k] = p.color[k];
    part.specular = p.specular;
    part.shininess = p.shininess;
    part.transparent = p.transparent;
    mesh->parts.push_back(part);
  }
  detail::finish_mesh(*mesh);
  detail::build_lods(*mesh);
  return mesh;
}

MeshHandle MeshCache::get(const std::string& path, const Eigen::Vector3d& scale) {
  char key_scale[96];
  std::snprintf(key_scale, sizeof key_scale, "|%.17g|%.17g|%.17g", scale.x(), scale.y(), scale.z());
  const std::string key = path + key_scale;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = meshes_.find(key);
    if (it != meshes_.end()) return it->second;
  }
  // Loaded outside the lock: two threads asking for the same new mesh may both load it; the
  // first one stored wins and both get that one.
  MeshHandle mesh = load_mesh(path, scale);
  std::lock_guard<std::mutex> lock(mutex_);
  return meshes_.emplace(key, std::move(mesh)).first->second;
}

std::size_t MeshCache::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return meshes_.size();
}

void MeshCache::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  meshes_.clear();
}

MeshCache& MeshCache::shared() {
  static MeshCache cache;
  return cache;
}

}  // namespace klimt::render
