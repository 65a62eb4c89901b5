// The one mesh loader (mesh_file.hpp): assimp for the mesh formats, Coin3D (src/cad) for the
// scene graphs. The assimp path is the renderer's former loader, unchanged in what it yields, so
// that pictures stay as they were.
#include "io/mesh_file.hpp"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <unordered_map>

#include "cad/scene.hpp"
#include "klimt/check.hpp"
#include "klimt/error.hpp"

namespace klimt::io {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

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

MeshData read_with_assimp(const std::string& path, const Eigen::Vector3d& scale) {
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

  MeshData mesh;
  int current_material = -1;
  for (const Collected& piece : pieces) {
    const aiMesh* am = piece.mesh;
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || !am->HasPositions()) continue;
    const aiMaterial* material =
        am->mMaterialIndex < scene->mNumMaterials ? scene->mMaterials[am->mMaterialIndex] : nullptr;
    const MaterialLook look = material_look(material);
    const bool vertex_colors = am->HasVertexColors(0);
    if (static_cast<int>(am->mMaterialIndex) != current_material || vertex_colors) {
      MeshData::Part part;
      part.first_index = static_cast<std::uint32_t>(mesh.indices.size());
      part.has_color = look.own || vertex_colors;
      part.vertex_colors = vertex_colors;
      for (int k = 0; k < 4; ++k) part.color[k] = look.own ? static_cast<float>(look.diffuse[k]) : 1.0f;
      part.specular = look.specular;
      part.shininess = look.shininess;
      part.transparent = look.diffuse[3] < 0.999;
      mesh.parts.push_back(part);
      current_material = vertex_colors ? -1 : static_cast<int>(am->mMaterialIndex);
    }
    // Node transform M, then the mesh scale S: p' = S M p; normals by (S M)^-T.
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = piece.transform[r][c];
    const Eigen::Matrix3d SM = scale.asDiagonal() * M.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = scale.asDiagonal() * M.topRightCorner<3, 1>();
    const Eigen::Matrix3d N = SM.inverse().transpose();
    const bool flip = SM.determinant() < 0;
    const auto base = static_cast<std::uint32_t>(mesh.positions.size());
    for (unsigned i = 0; i < am->mNumVertices; ++i) {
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
      mesh.positions.push_back(pw.cast<float>());
      mesh.normals.push_back(n.cast<float>());
      mesh.colors.push_back(rgba.cast<float>());
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      // A mirroring transform turns counter-clockwise triangles clockwise: swap two corners.
      mesh.indices.push_back(base + face.mIndices[0]);
      mesh.indices.push_back(base + face.mIndices[flip ? 2 : 1]);
      mesh.indices.push_back(base + face.mIndices[flip ? 1 : 2]);
    }
    mesh.parts.back().index_count = static_cast<std::uint32_t>(mesh.indices.size()) - mesh.parts.back().first_index;
  }
  return mesh;
}

// The scene graph's triangles (file frame) with the scale applied.
MeshData read_with_coin(const std::string& path, const std::string& node, const Eigen::Vector3d& scale) {
  MeshData mesh = cad::read_triangles(path, node);
  const Eigen::Vector3f s = scale.cast<float>();
  const Eigen::Vector3f n_scale = s.cwiseInverse();
  for (Eigen::Vector3f& p : mesh.positions) p = p.cwiseProduct(s);
  for (Eigen::Vector3f& n : mesh.normals) {
    n = n.cwiseProduct(n_scale);
    const float len = n.norm();
    n = len > 1e-20f && std::isfinite(len) ? Eigen::Vector3f(n / len) : Eigen::Vector3f::UnitZ();
  }
  if (scale.prod() < 0)
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) std::swap(mesh.indices[t + 1], mesh.indices[t + 2]);
  return mesh;
}

}  // namespace

bool is_scene_graph_file(const std::string& path) {
  std::string name = lower(fs::path(path).filename().string());
  if (name.size() > 3 && name.compare(name.size() - 3, 3, ".gz") == 0) name.resize(name.size() - 3);
  const std::string ext = fs::path(name).extension().string();
  return ext == ".wrl" || ext == ".wrz" || ext == ".vrml" || ext == ".iv";
}

std::pair<std::string, std::string> split_mesh_reference(const std::string& reference) {
  const std::size_t hash = reference.rfind('#');
  if (hash == std::string::npos || hash + 1 >= reference.size()) return {reference, ""};
  const std::string file = reference.substr(0, hash);
  if (!is_scene_graph_file(file)) return {reference, ""};
  return {file, reference.substr(hash + 1)};
}

MeshData read_mesh_file(const std::string& reference, const Eigen::Vector3d& scale) {
  const auto [path, node] = split_mesh_reference(reference);
  check_mesh_file(path);  // before the importer: a regular file of bounded size, Collada indices sane
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(scale[i]) || scale[i] == 0)
      throw Error(path + ": mesh scale " + format_number(scale[i]) + " is not a finite, non-zero number");
  MeshData mesh = is_scene_graph_file(path) ? read_with_coin(path, node, scale) : read_with_assimp(path, scale);
  // Drop parts that ended up empty (pieces without triangles).
  mesh.parts.erase(std::remove_if(mesh.parts.begin(), mesh.parts.end(),
                                  [](const MeshData::Part& p) { return p.index_count == 0; }),
                   mesh.parts.end());
  if (mesh.indices.empty()) throw Error(reference + ": the mesh has no triangles");
  return mesh;
}

bool is_closed(const MeshData& mesh) {
  std::map<std::array<float, 3>, std::uint32_t> weld;
  std::vector<std::uint32_t> id(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f& p = mesh.positions[i];
    id[i] = weld.emplace(std::array<float, 3>{p.x() + 0.0f, p.y() + 0.0f, p.z() + 0.0f},
                         static_cast<std::uint32_t>(weld.size()))
                .first->second;
  }
  std::unordered_map<std::uint64_t, int> edges;
  auto key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const std::uint32_t a = id[mesh.indices[t]], b = id[mesh.indices[t + 1]], c = id[mesh.indices[t + 2]];
    if (a == b || b == c || c == a) continue;
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}})
      if (++edges[key(u, v)] > 1) return false;
  }
  if (edges.empty()) return false;
  for (const auto& [k, n] : edges)
    if (!edges.count(key(static_cast<std::uint32_t>(k & 0xffffffffu), static_cast<std::uint32_t>(k >> 32)))) return false;
  return true;
}

SolidProperties solid_properties(const MeshData& mesh, double density) {
  // Each triangle (a, b, c) and the origin span a tetrahedron of signed volume a.(b x c)/6; its
  // integrals of 1, x_i and x_i x_j are closed forms in the corners (the second moments of a
  // tetrahedron with one corner at the origin: V/20 (sum_k a_i a_j ... + (sum a_i)(sum a_j))).
  // Taken about a reference point inside the mesh's box, which keeps the sums well conditioned.
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  if (!mesh.positions.empty()) {
    Eigen::AlignedBox3d box;
    for (const Eigen::Vector3f& p : mesh.positions) box.extend(p.cast<double>());
    ref = box.center();
  }
  double V = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();  // integral of r r^T
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const Eigen::Vector3d a = mesh.positions[mesh.indices[t]].cast<double>() - ref;
    const Eigen::Vector3d b = mesh.positions[mesh.indices[t + 1]].cast<double>() - ref;
    const Eigen::Vector3d c = mesh.positions[mesh.indices[t + 2]].cast<double>() - ref;
    const double v = a.dot(b.cross(c)) / 6;
    V += v;
    first += v * (a + b + c) / 4;
    const Eigen::Vector3d s = a + b + c;
    second += v / 20 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  SolidProperties out;
  out.volume = V;
  out.mass = density * V;
  if (V == 0) return out;
  const Eigen::Vector3d com_local = first / V;
  // Second moment about the centre of mass, then the inertia tensor tr(C) I - C.
  const Eigen::Matrix3d C = density * (second - V * com_local * com_local.transpose());
  out.com = com_local + ref;
  out.inertia = C.trace() * Eigen::Matrix3d::Identity() - C;
  return out;
}

}  // namespace klimt::io
