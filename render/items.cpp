// The items: each Mesh uploaded once with all its levels of detail (per item only uniforms and
// the level change), the level chosen by the size of the mesh's error on the picture, and the
// items' parts drawn, opaque ones near to far and transparent ones far to near.
#include <cstddef>

#include "klimt/error.hpp"
#include "renderer_impl.hpp"

namespace klimt::render {

using namespace detail;
using Eigen::Matrix4d;

const GpuMesh& Renderer::Impl::gpu(const Mesh& mesh, const MeshHandle& keep) {
  const auto it = meshes.find(&mesh);
  if (it != meshes.end()) return it->second;
  GpuMesh g;
  g.mesh = &mesh;
  g.keep = keep;
  for (const Mesh::Part& part : mesh.parts) g.vertex_colors = g.vertex_colors || part.vertex_colors;
  glGenVertexArrays(1, &g.vao);
  glBindVertexArray(g.vao);
  glGenBuffers(1, &g.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.vertices.size() * sizeof(Vertex)), mesh.vertices.data(),
               GL_STATIC_DRAW);
  glGenBuffers(1, &g.ebo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ebo);
  std::size_t total = mesh.indices.size();
  for (const Mesh::Lod& lod : mesh.lods) total += lod.indices.size();
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(total * sizeof(std::uint32_t)), nullptr, GL_STATIC_DRAW);
  std::size_t at = 0;
  for (std::size_t k = 0; k <= mesh.lods.size(); ++k) {
    const std::vector<std::uint32_t>& indices = k == 0 ? mesh.indices : mesh.lods[k - 1].indices;
    g.level_first.push_back(static_cast<std::uint32_t>(at));
    glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLintptr>(at * sizeof(std::uint32_t)),
                    static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)), indices.data());
    at += indices.size();
  }
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, position)));
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, normal)));
  glEnableVertexAttribArray(2);
  glVertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(Vertex), reinterpret_cast<void*>(offsetof(Vertex, rgba)));
  glBindVertexArray(0);
  if (glGetError() == GL_OUT_OF_MEMORY) throw Error("render: not enough memory for the mesh " + mesh.path);
  return meshes.emplace(&mesh, std::move(g)).first->second;
}

const GpuMesh& Renderer::Impl::gpu_of(const Item& item) {
  switch (item.shape) {
    case Shape::Mesh:
      if (!item.mesh) break;
      return gpu(*item.mesh, item.mesh);
    case Shape::Box:
      break;
    case Shape::Cylinder:
      return gpu(detail::unit_cylinder(), nullptr);
    case Shape::Sphere:
      return gpu(detail::unit_sphere(), nullptr);
    case Shape::Cone:
      return gpu(detail::unit_cone(), nullptr);
    case Shape::Capsule: {
      const double r = std::max(item.size.x(), 1e-9);
      const MeshHandle m = detail::capsule(item.size.z() / r);
      return gpu(*m, m);
    }
  }
  return gpu(detail::unit_box(), nullptr);
}

int Renderer::Impl::level_of(const Item& item, const GpuMesh& g, bool shadow_pass) const {
  if (g.mesh->lods.empty() || !(options.lod_pixels > 0)) return 0;
  // Shadow edges are filtered over about two texels: an error within that width does not show.
  double metres_per_pixel = 2 * view.shadow_texel;
  if (!shadow_pass) {
    // The pixel size at the item's nearest depth: its bounding sphere's front.
    const Eigen::AlignedBox3d box = detail::world_bounds(item);
    const double depth = (box.center() - view.camera).dot(view.forward) - 0.5 * box.diagonal().norm();
    if (!(depth > 0)) return 0;  // around or behind the camera: full detail
    metres_per_pixel = depth * view.pixel_per_depth;
  }
  return g.level_for(options.lod_pixels * metres_per_pixel);
}

Matrix4d Renderer::Impl::model_matrix(const Item& item) const {
  Matrix4d M = item.X_WG.matrix();
  if (item.shape != Shape::Mesh) M.topLeftCorner<3, 3>() *= detail::primitive_scale(item).asDiagonal();
  return M;
}

// Opaque items are drawn near to far, so that hidden pixels are not shaded; a stable sort keeps
// the frame's order between items at the same distance.
void Renderer::Impl::sort_items(const Frame& frame, const Camera& camera) {
  order.clear();
  for (const Item& item : frame.items)
    order.emplace_back((detail::world_bounds(item).center() - camera.position).squaredNorm(), &item);
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  near_to_far.clear();
  for (const auto& [d, item] : order) near_to_far.push_back(item);
}

void Renderer::Impl::begin_scene(const SceneProgram& p) {
  glUseProgram(p.id);
  uniform(p.view_proj, view.view_proj);
  uniform(p.light_matrix, view.light_matrix);
  glUniform1f(p.normal_offset, static_cast<float>(view.normal_offset));
  uniform(p.camera, view.camera);
  uniform(p.to_light, view.to_light);
  uniform(p.sun, kSun);
  uniform(p.sky_ambient, kSkyAmbient);
  uniform(p.ground_ambient, kGroundAmbient);
  glUniform1f(p.shadows, shadows ? 1.0f : 0.0f);
}

// Draws the opaque parts of the items (transparent_parts false) or their transparent ones, with
// opacity times `alpha`: first the parts with one colour each, then those with vertex colours.
void Renderer::Impl::draw_items(const std::vector<const Item*>& items, bool transparent_parts, double alpha) {
  for (const SceneProgram* p : {&scene, &scene_vc}) {
    const bool vc_pass = p == &scene_vc;
    bool begun = false;
    for (const Item* item : items) {
      const GpuMesh& g = gpu_of(*item);
      if (vc_pass && (!g.vertex_colors || item->override_material)) continue;
      bool matrices = false;
      const bool item_transparent = item->rgba[3] * alpha < 0.999;
      int level = -1;
      for (std::size_t part_index = 0; part_index < g.mesh->parts.size(); ++part_index) {
        const Mesh::Part& part = g.mesh->parts[part_index];
        const bool own = part.has_color && !item->override_material;
        const bool vc = own && part.vertex_colors;
        if (vc != vc_pass) continue;
        const double a = (own ? part.color[3] : 1.0) * item->rgba[3] * alpha;
        if ((item_transparent || a < 0.999) != transparent_parts) continue;
        if (!begun) {
          begin_scene(*p);
          begun = true;
        }
        if (!matrices) {
          const Matrix4d M = model_matrix(*item);
          const Eigen::Matrix3f N = M.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
          uniform(p->model, M);
          glUniformMatrix3fv(p->normal_matrix, 1, GL_FALSE, N.data());
          // Closed surfaces: back faces are hidden anyway (unless seen through a transparent front).
          if (g.mesh->solid && !transparent_parts) glEnable(GL_CULL_FACE);
          else glDisable(GL_CULL_FACE);
          glBindVertexArray(g.vao);
          level = level_of(*item, g, false);
          matrices = true;
        }
        Eigen::Vector3f rgb;
        if (vc) rgb = Eigen::Vector3f(1, 1, 1);
        else if (own) rgb = linear(Eigen::Vector3f(part.color[0], part.color[1], part.color[2]));
        else rgb = linear(item->rgba.head<3>().cast<float>());
        glUniform4f(p->color, rgb.x(), rgb.y(), rgb.z(), static_cast<float>(a));
        glUniform1f(p->specular, part.specular);
        glUniform1f(p->shininess, part.shininess);
        const auto [first, count] = g.run(level, part_index);
        glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(count), GL_UNSIGNED_INT, index_offset(first));
        stats.triangles += count / 3;
      }
    }
  }
  glDisable(GL_CULL_FACE);
}

// The transparent parts far to near, blended over everything opaque, without writing depth.
void Renderer::Impl::draw_transparent() {
  far_to_near.assign(near_to_far.rbegin(), near_to_far.rend());
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  draw_items(far_to_near, true, 1.0);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
}

}  // namespace klimt::render
