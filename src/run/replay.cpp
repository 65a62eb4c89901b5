// replay.glb: the run as an animated glTF 2.0 binary (src/gltf/glb.hpp writes it). The scene's
// picture at the start (build_picture: the items the renderer draws) becomes one node per body
// and per object, animated with the poses sampled during the run (RunData::poses, 30 Hz), and
// under each a node per item with its pose in the body and its mesh: meshes as loaded (the
// renderer's finest level of detail within a triangle budget), primitives as the renderer
// tessellates them. Bodies that never move get no channel. The ground, trails and contacts are
// left out (a viewer draws its own floor and shadow).
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <tuple>

#include "gltf/glb.hpp"
#include "klimt/io.hpp"
#include "run/stages.hpp"

namespace klimt::run {

namespace {

// Triangles in the whole file: about 20 bytes each (a vertex per two triangles of 24 bytes,
// 16-bit indices), so ~3 MB.
constexpr std::size_t kTriangleBudget = 150000, kMinPerMesh = 2000;

float linear(double srgb) {
  const double c = std::clamp(srgb, 0.0, 1.0);
  return static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

std::array<float, 3> translation(const Eigen::Isometry3d& X) {
  return {static_cast<float>(X.translation().x()), static_cast<float>(X.translation().y()), static_cast<float>(X.translation().z())};
}
std::array<float, 4> rotation(const Eigen::Quaterniond& q) {
  const Eigen::Quaterniond u = q.normalized();
  return {static_cast<float>(u.x()), static_cast<float>(u.y()), static_cast<float>(u.z()), static_cast<float>(u.w())};
}

class ReplayBuilder {
 public:
  explicit ReplayBuilder(std::size_t meshes) : per_mesh_(std::max(kMinPerMesh, kTriangleBudget / std::max<std::size_t>(1, meshes))) {
    doc_.generator = "klimt run (replay.glb)";
  }

  // A node for one item: its pose in its carrier and its mesh.
  int item_node(const render::Item& item, const Eigen::Isometry3d& X_CG) {
    gltf::Node n;
    n.name = item.name;
    n.mesh = mesh_of(item);
    n.translation = translation(X_CG);
    n.rotation = rotation(Eigen::Quaterniond(X_CG.rotation()));
    return add(std::move(n));
  }

  // A carrier (body, object, or the world) with its items; animated unless it stays put.
  int carrier(const std::string& name, const std::vector<int>& items, const std::vector<Eigen::Isometry3d>& poses,
              const std::vector<float>& times) {
    gltf::Node n;
    n.name = name;
    n.children = items;
    if (!poses.empty()) {
      n.translation = translation(poses.front());
      n.rotation = rotation(Eigen::Quaterniond(poses.front().rotation()));
    }
    const int node = add(std::move(n));
    doc_.roots.push_back(node);
    if (moves(poses)) track(node, poses, times);
    return node;
  }

  gltf::Document& document() { return doc_; }

 private:
  int add(gltf::Node n) {
    doc_.nodes.push_back(std::move(n));
    return static_cast<int>(doc_.nodes.size()) - 1;
  }

  static bool moves(const std::vector<Eigen::Isometry3d>& poses) {
    for (const Eigen::Isometry3d& X : poses)
      if (!X.isApprox(poses.front(), 1e-9)) return true;
    return false;
  }

  void track(int node, const std::vector<Eigen::Isometry3d>& poses, const std::vector<float>& times) {
    if (doc_.animations.empty()) {
      doc_.animations.emplace_back();
      doc_.animations[0].name = "run";
      doc_.animations[0].times = times;
    }
    gltf::Animation::Track t;
    t.node = node;
    Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
    for (size_t k = 0; k < poses.size(); ++k) {
      Eigen::Quaterniond q(poses[k].rotation());
      if (k > 0 && q.dot(previous) < 0) q.coeffs() = -q.coeffs();  // the short way between samples
      previous = q;
      for (float v : translation(poses[k])) t.translations.push_back(v);
      for (float v : rotation(q)) t.rotations.push_back(v);
    }
    doc_.animations[0].tracks.push_back(std::move(t));
  }

  int material(const Eigen::Vector4d& srgba) {
    const std::array<float, 4> c{linear(srgba[0]), linear(srgba[1]), linear(srgba[2]), static_cast<float>(std::clamp(srgba[3], 0.0, 1.0))};
    auto [it, fresh] = materials_.emplace(c, static_cast<int>(doc_.materials.size()));
    if (fresh) {
      gltf::Material m;
      m.base_color = c;
      doc_.materials.push_back(m);
    }
    return it->second;
  }

  // The glTF mesh of an item, shared by items with the same mesh (or primitive) and colour.
  int mesh_of(const render::Item& item) {
    const auto key = std::make_tuple(item.mesh.get(), static_cast<int>(item.shape), item.size.x(), item.size.y(), item.size.z(),
                                     item.rgba[0], item.rgba[1], item.rgba[2], item.rgba[3], item.override_material);
    auto it = meshes_.find(key);
    if (it != meshes_.end()) return it->second;
    const render::Mesh m = render::item_mesh(item, per_mesh_);
    gltf::Mesh out;
    out.name = item.shape == render::Shape::Mesh && item.mesh ? item.mesh->path : item.name;
    for (const render::Mesh::Part& part : m.parts) {
      if (part.index_count == 0) continue;
      gltf::Primitive p;
      const bool own = part.has_color && !item.override_material;
      Eigen::Vector4d c = own ? Eigen::Vector4d(part.color[0], part.color[1], part.color[2], part.color[3]) : item.rgba;
      if (own && part.vertex_colors) c = Eigen::Vector4d(1, 1, 1, c[3]);
      p.material = material(c);
      std::map<std::uint32_t, std::uint32_t> local;  // the part's own vertices
      for (std::uint32_t k = part.first_index; k < part.first_index + part.index_count; ++k) {
        const std::uint32_t v = m.indices[k];
        auto [slot, fresh] = local.emplace(v, static_cast<std::uint32_t>(local.size()));
        if (fresh) {
          const render::Vertex& x = m.vertices[v];
          p.positions.insert(p.positions.end(), x.position, x.position + 3);
          p.normals.insert(p.normals.end(), x.normal, x.normal + 3);
          if (own && part.vertex_colors)
            for (int j = 0; j < 4; ++j) p.colors.push_back(static_cast<std::uint8_t>(std::lround((j < 3 ? linear(x.rgba[j] / 255.0) : x.rgba[j] / 255.0) * 255)));
        }
        p.indices.push_back(slot->second);
      }
      out.primitives.push_back(std::move(p));
    }
    int index = -1;
    if (!out.primitives.empty()) {
      doc_.meshes.push_back(std::move(out));
      index = static_cast<int>(doc_.meshes.size()) - 1;
    }
    meshes_.emplace(key, index);
    return index;
  }

  gltf::Document doc_;
  std::size_t per_mesh_;
  std::map<std::tuple<const render::Mesh*, int, double, double, double, double, double, double, double, bool>, int> meshes_;
  std::map<std::array<float, 4>, int> materials_;
};

}  // namespace

std::size_t write_replay(const Scene& scene, const Assembly& assembly, const ScenePlan& plan,
                         const std::vector<Eigen::Isometry3d>& object_poses, const RunData& data,
                         const std::filesystem::path& dir) {
  if (data.poses.empty()) return 0;
  FramePipeline::Setup setup;
  build_picture(scene, assembly, plan, object_poses, setup);
  const Model& m = assembly.model;
  const std::vector<render::Item>& items = setup.frame.items;
  std::set<std::pair<const render::Mesh*, int>> distinct;
  for (const render::Item& it : items) distinct.emplace(it.mesh.get(), static_cast<int>(it.shape));
  ReplayBuilder b(distinct.size());

  std::vector<float> times;
  for (const FramePipeline::Snapshot& s : data.poses) times.push_back(static_cast<float>(s.t));
  for (size_t k = 1; k < times.size(); ++k)  // float seconds must still increase
    times[k] = std::max(times[k], std::nextafter(times[k - 1], INFINITY));

  // Which item belongs to which object.
  std::vector<int> object_of(items.size(), -1);
  for (size_t o = 0; o < setup.object_items.size(); ++o) object_of[setup.object_items[o]] = static_cast<int>(o);

  std::vector<std::vector<int>> body_items(m.bodies.size());
  std::vector<int> world_items;
  for (size_t i = 0; i < items.size(); ++i) {
    const render::Item& it = items[i];
    if (object_of[i] >= 0) continue;
    if (it.body >= 0) body_items[it.body].push_back(b.item_node(it, it.X_BG));
    else world_items.push_back(b.item_node(it, it.X_WG));
  }
  for (size_t body = 0; body < m.bodies.size(); ++body) {
    if (body_items[body].empty()) continue;
    std::vector<Eigen::Isometry3d> poses;
    for (const FramePipeline::Snapshot& s : data.poses) poses.push_back(s.X_WB[body]);
    b.carrier(m.bodies[body].name, body_items[body], poses, times);
  }
  for (size_t o = 0; o < setup.object_items.size(); ++o) {
    const render::Item& it = items[setup.object_items[o]];
    std::vector<Eigen::Isometry3d> poses;
    for (const FramePipeline::Snapshot& s : data.poses) poses.push_back(s.objects[o]);
    b.carrier(scene.objects[o].spec.name, {b.item_node(it, setup.object_X_OG[o])}, poses, times);
  }
  if (!world_items.empty()) b.carrier("world", world_items, {}, times);

  const std::string glb = gltf::to_glb(b.document());
  write_file_atomically((dir / "replay.glb").string(), glb);
  return glb.size();
}

}  // namespace klimt::run
