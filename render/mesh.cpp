// Meshes through assimp: read once, flattened into one vertex and index array per file with one
// part per material, scale applied, and shared through MeshCache.
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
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
#include "klimt/error.hpp"
#include "klimt/check.hpp"

namespace klimt::render {

namespace {

namespace fs = std::filesystem;

// How one assimp material is drawn.
struct MaterialLook {
  Eigen::Vector4d diffuse{1, 1, 1, 1};
  bool own = false;  // not assimp's default material
  float specular = 0.3f, shininess = 48.0f;
};

MaterialLook material_look(const aiMaterial* material) {
  MaterialLook look;
  if (!material) return look;
  aiColor4D c;
  // glTF's PBR base colour first, then the classic diffuse colour.
  if (material->Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS || material->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS)
    look.diffuse = Eigen::Vector4d(c.r, c.g, c.b, c.a);
  // A material of the file's own: named, and not the one assimp adds to formats without
  // materials; or unnamed (glTF, X3D, PLY) with a colour other than plain white.
  aiString name;
  if (material->Get(AI_MATKEY_NAME, name) == AI_SUCCESS && name.length > 0)
    look.own = std::strcmp(name.C_Str(), AI_DEFAULT_MATERIAL_NAME) != 0;
  else
    look.own = look.diffuse.head<3>() != Eigen::Vector3d::Ones();
  float opacity = 1;
  if (material->Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && opacity >= 0 && opacity <= 1)
    look.diffuse[3] = std::min(look.diffuse[3], static_cast<double>(opacity));
  float shininess = 0;
  if (material->Get(AI_MATKEY_SHININESS, shininess) == AI_SUCCESS && shininess > 1)
    look.shininess = std::clamp(shininess, 8.0f, 256.0f);
  aiColor3D s;
  if (material->Get(AI_MATKEY_COLOR_SPECULAR, s) == AI_SUCCESS) {
    float strength = 1;
    material->Get(AI_MATKEY_SHININESS_STRENGTH, strength);
    const float v = std::max({s.r, s.g, s.b}) * (strength > 0 ? strength : 1.0f);
    // Files often say "specular 1" for plastic; keep highlights moderate.
    look.specular = std::clamp(0.12f + 0.4f * v, 0.1f, 0.5f);
  }
  for (int i = 0; i < 4; ++i) look.diffuse[i] = std::clamp(look.diffuse[i], 0.0, 1.0);
  return look;
}

struct Collected {
  const aiMesh* mesh;
  aiMatrix4x4 transform;
};

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, std::vector<Collected>& out) {
  const aiMatrix4x4 transform = parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) out.push_back({scene->mMeshes[node->mMeshes[i]], transform});
  for (unsigned i = 0; i < node->mNumChildren; ++i) collect(scene, node->mChildren[i], transform, out);
}

// True when (nearly) every triangle has one normal at all three corners.
bool faceted(const aiScene* scene) {
  std::size_t faces = 0, flat = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    if (!mesh->HasNormals()) return true;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      ++faces;
      const aiVector3D& a = mesh->mNormals[face.mIndices[0]];
      if (a == mesh->mNormals[face.mIndices[1]] && a == mesh->mNormals[face.mIndices[2]]) ++flat;
    }
  }
  return faces > 0 && flat >= faces * 95 / 100;
}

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
  check_mesh_file(path);  // before assimp: a regular file of bounded size, Collada indices sane
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(scale[i]) || scale[i] == 0)
      throw Error(path + ": mesh scale " + format_number(scale[i]) + " is not a finite, non-zero number");
  Assimp::Importer importer;
  // ROS tools (RViz, MoveIt) take Collada vertices as they are; URDF meshes are authored for that.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  importer.SetPropertyFloat(AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 35.0f);
  // Texture coordinates, tangents, cameras and lights are not used; dropping them before the
  // vertices are joined lets corners that differ only in them share one vertex.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_TEXCOORDS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                          aiComponent_CAMERAS | aiComponent_LIGHTS |
                                                          aiComponent_ANIMATIONS | aiComponent_TEXTURES);
  const aiScene* scene = importer.ReadFile(path, aiProcess_RemoveComponent | aiProcess_Triangulate |
                                                     aiProcess_SortByPType | aiProcess_FindDegenerates);
  if (!scene || !scene->mRootNode)
    throw Error(path + ": cannot read the mesh (" + std::string(importer.GetErrorString()) + ")");
  // Faceted normals (one per triangle, as every STL file and many CAD exports have) are replaced
  // by normals smoothed up to a crease angle of 35 degrees: curved surfaces look curved, edges stay
  // sharp, and corners can then be shared (about 0.6 vertices a triangle instead of 3).
  unsigned flags = aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals;
  if (faceted(scene)) flags |= aiProcess_ForceGenNormals;
  scene = importer.ApplyPostProcessing(flags);
  if (!scene || !scene->mRootNode)
    throw Error(path + ": cannot read the mesh (" + std::string(importer.GetErrorString()) + ")");

  std::vector<Collected> pieces;
  collect(scene, scene->mRootNode, aiMatrix4x4(), pieces);
  // One part per material: group the pieces by material, in the order materials first appear.
  std::stable_sort(pieces.begin(), pieces.end(), [](const Collected& a, const Collected& b) {
    return a.mesh->mMaterialIndex < b.mesh->mMaterialIndex;
  });

  auto mesh = std::make_shared<Mesh>();
  mesh->path = path;
  mesh->scale = scale;
  const Eigen::Vector3d s = scale;
  int current_material = -1;
  for (const Collected& piece : pieces) {
    const aiMesh* am = piece.mesh;
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || !am->HasPositions()) continue;
    const aiMaterial* material =
        am->mMaterialIndex < scene->mNumMaterials ? scene->mMaterials[am->mMaterialIndex] : nullptr;
    const MaterialLook look = material_look(material);
    const bool vertex_colors = am->HasVertexColors(0);
    if (static_cast<int>(am->mMaterialIndex) != current_material || vertex_colors) {
      Mesh::Part part;
      part.first_index = static_cast<std::uint32_t>(mesh->indices.size());
      part.has_color = look.own || vertex_colors;
      part.vertex_colors = vertex_colors;
      for (int k = 0; k < 4; ++k) part.color[k] = look.own ? static_cast<float>(look.diffuse[k]) : 1.0f;
      part.specular = look.specular;
      part.shininess = look.shininess;
      part.transparent = look.diffuse[3] < 0.999;
      mesh->parts.push_back(part);
      current_material = vertex_colors ? -1 : static_cast<int>(am->mMaterialIndex);
    }
    // Node transform M, then the mesh scale S: p' = S M p; normals by (S M)^-T.
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = piece.transform[r][c];
    const Eigen::Matrix3d SM = s.asDiagonal() * M.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = s.asDiagonal() * M.topRightCorner<3, 1>();
    const Eigen::Matrix3d N = SM.inverse().transpose();
    const bool flip = SM.determinant() < 0;
    const auto base = static_cast<std::uint32_t>(mesh->vertices.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
      Vertex v{};
      const aiVector3D& p = am->mVertices[i];
      const Eigen::Vector3d pw = SM * Eigen::Vector3d(p.x, p.y, p.z) + t;
      Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
      if (am->HasNormals()) {
        const aiVector3D& an = am->mNormals[i];
        n = N * Eigen::Vector3d(an.x, an.y, an.z);
        const double len = n.norm();
        n = len > 1e-20 && std::isfinite(len) ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
      }
      Eigen::Vector4d rgba = look.diffuse;
      if (vertex_colors) {
        const aiColor4D& vc = am->mColors[0][i];
        rgba = rgba.cwiseProduct(Eigen::Vector4d(vc.r, vc.g, vc.b, vc.a));
      }
      if (!look.own && !vertex_colors) rgba = Eigen::Vector4d(1, 1, 1, 1);  // the item's colour applies
      for (int k = 0; k < 3; ++k) {
        v.position[k] = static_cast<float>(pw[k]);
        v.normal[k] = static_cast<float>(n[k]);
      }
      const auto bytes = detail::to_bytes(rgba);
      std::memcpy(v.rgba, bytes.data(), 4);
      mesh->vertices.push_back(v);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      // A mirroring transform turns counter-clockwise triangles clockwise: swap two corners.
      mesh->indices.push_back(base + face.mIndices[0]);
      mesh->indices.push_back(base + face.mIndices[flip ? 2 : 1]);
      mesh->indices.push_back(base + face.mIndices[flip ? 1 : 2]);
    }
    mesh->parts.back().index_count = static_cast<std::uint32_t>(mesh->indices.size()) - mesh->parts.back().first_index;
  }
  // Drop parts that ended up empty (pieces without triangles).
  mesh->parts.erase(std::remove_if(mesh->parts.begin(), mesh->parts.end(),
                                   [](const Mesh::Part& p) { return p.index_count == 0; }),
                    mesh->parts.end());
  if (mesh->indices.empty()) throw Error(path + ": the mesh has no triangles");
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
