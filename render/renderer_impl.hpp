// Renderer::Impl, the OSMesa renderer's state, and the small pieces its files share (not part of
// the public API). One file per concern:
//   renderer.cpp         the public Renderer, context and framebuffers, the frame's recipe, read-back
//   render_programs.cpp  shader programs and the fixed geometry they draw
//   items.cpp            meshes on the GPU, levels of detail, the items' opaque and transparent parts
//   shadows.cpp          the sun's view, the shadow map and the depth map of the casters at rest
//   background.cpp       sky and ground, the kept background and the shadows on its ground
//   overlays.cpp         axes, contacts, trails, FXAA over the items, labels
#pragma once

#include <GL/osmesa.h>
// osmesa.h includes GL/gl.h, which includes GL/glext.h (prototypes: GL_GLEXT_PROTOTYPES).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "internal.hpp"

namespace klimt::render::detail {

// ---- Look (linear light unless marked sRGB) --------------------------------------------------
inline const Eigen::Vector3f kSun(2.15f, 2.06f, 1.94f);
inline const Eigen::Vector3f kSkyAmbient(0.40f, 0.44f, 0.50f);
inline const Eigen::Vector3f kGroundAmbient(0.19f, 0.18f, 0.17f);
inline const Eigen::Vector3f kHorizon(0.86f, 0.89f, 0.93f);     // sRGB
inline const Eigen::Vector3f kZenith(0.40f, 0.57f, 0.80f);      // sRGB
inline const Eigen::Vector3f kGroundBase(0.70f, 0.71f, 0.73f);  // sRGB
inline const Eigen::Vector3f kGroundLine(0.44f, 0.46f, 0.49f);  // sRGB
inline const Eigen::Vector4d kAxisColor[3] = {{0.90, 0.16, 0.14, 1}, {0.22, 0.74, 0.24, 1}, {0.15, 0.38, 0.93, 1}};

// ---- Programs (render_programs.cpp): ids and uniform locations --------------------------------
struct SceneProgram {
  GLuint id = 0;
  GLint model, normal_matrix, view_proj, light_matrix, normal_offset, color, specular, shininess, camera, to_light, sun,
      sky_ambient, ground_ambient, shadows, shadow_map;
  // vertex_color: the variant that reads per-vertex colours (attribute 2).
  void init(bool vertex_color);
};

struct ShadowProgram {
  GLuint id = 0;
  GLint model, light_view_proj;
  void init();
};

struct SkyProgram {
  GLuint id = 0;
  GLint inv_view_proj, camera, horizon, zenith, plain;
  void init();
};

struct GroundProgram {
  GLuint id = 0;
  GLint center, half_size, view_proj, light_matrix, normal_offset, spacing, base, line, horizon, sun, sky_ambient,
      shadows, shadow_texel, shadow_map;
  void init();
};

struct LineProgram {
  GLuint id = 0;
  GLint view_proj, color;
  void init();
};

struct FxaaProgram {
  GLuint id = 0;
  GLint image, texel;
  void init();
};

// ---- A mesh on the GPU (items.cpp uploads it) ------------------------------------------------
struct GpuMesh {
  GLuint vao = 0, vbo = 0, ebo = 0;
  const Mesh* mesh = nullptr;
  MeshHandle keep;  // keeps a loaded mesh alive as long as its buffers
  bool vertex_colors = false;  // some part has per-vertex colours
  // The element buffer holds the full mesh's indices, then those of each of Mesh::lods; level k
  // (0: the full mesh) starts at level_first[k].
  std::vector<std::uint32_t> level_first;

  // The run of triangles of part `p` at level `level`: first index in the element buffer, count.
  std::pair<std::uint32_t, std::uint32_t> run(int level, std::size_t p) const {
    if (level == 0) return {mesh->parts[p].first_index, mesh->parts[p].index_count};
    const auto& [first, count] = mesh->lods[level - 1].parts[p];
    return {level_first[level] + first, count};
  }
  std::uint32_t level_indices(int level) const {
    return static_cast<std::uint32_t>(level == 0 ? mesh->indices.size() : mesh->lods[level - 1].indices.size());
  }
  // The coarsest level whose error is at most `tolerance` metres.
  int level_for(double tolerance) const {
    for (int k = static_cast<int>(mesh->lods.size()); k > 0; --k)
      if (mesh->lods[k - 1].error <= tolerance) return k;
    return 0;
  }
};

inline void* index_offset(std::uint32_t first) {
  return reinterpret_cast<void*>(static_cast<std::uintptr_t>(first) * sizeof(std::uint32_t));
}

// ---- Uniforms and numbers --------------------------------------------------------------------
// sRGB to linear light, with the shaders' gamma of 2.
inline Eigen::Vector3f linear(const Eigen::Vector3f& c) { return c.cwiseProduct(c); }

inline void uniform(GLint loc, const Eigen::Vector3f& v) { glUniform3f(loc, v.x(), v.y(), v.z()); }
inline void uniform(GLint loc, const Eigen::Vector3d& v) {
  glUniform3f(loc, static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
}
inline void uniform(GLint loc, const Eigen::Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();
  glUniformMatrix4fv(loc, 1, GL_FALSE, f.data());
}
// Quantises a length to 1/8 octaves (shadow maps that do not shimmer as the scene moves).
inline double quantise_up(double x) { return std::exp2(std::ceil(std::log2(std::max(x, 1e-6)) * 8.0) / 8.0); }
// Down to a power of two (a near clip plane that stays while the scene moves).
inline double quantise_down(double x) { return std::exp2(std::floor(std::log2(std::max(x, 1e-12)))); }

// ---- Framebuffers (renderer.cpp) --------------------------------------------------------------
// A new framebuffer, bound.
GLuint new_framebuffer();
// A renderbuffer of `format` (multisampled when samples > 1) attached to the bound framebuffer.
GLuint attach_renderbuffer(GLenum attachment, GLenum format, int samples, int width, int height);

// ---- Rectangles of the picture (overlays.cpp) --------------------------------------------------
/// Joins rectangles (x0, y0, x1, y1) whose union is no larger than the two apart.
void merge_rects(std::vector<std::array<int, 4>>& rects);

}  // namespace klimt::render::detail

namespace klimt::render {

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> dummy = std::vector<unsigned char>(16 * 16 * 4);
  int width = 0, height = 0;
  RenderOptions options;
  int samples = 1;
  int shadow_size = 1;
  bool shadows = false;
  std::string info;

  GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0;
  GLuint resolve_fbo = 0, resolve_color = 0, resolve_depth = 0;
  GLuint scene_fbo = 0, scene_tex = 0, scene_depth = 0;  // FXAA: the picture before the post pass
  bool fxaa = false;
  GLuint shadow_fbo = 0, shadow_tex = 0;
  // The background without MSAA: sky and ground (unshadowed), colour and depth, kept while the
  // camera and the stage stay (see draw_background).
  GLuint background_fbo = 0, background_color = 0, background_depth = 0;
  std::vector<double> background_key, last_background_key;
  GLuint ground_vao = 0, ground_vbo = 0, sky_vao = 0, line_vao = 0, line_vbo = 0;
  detail::SceneProgram scene, scene_vc;  // uniform colours per part, and per-vertex colours
  detail::ShadowProgram shadow;
  detail::SkyProgram sky;
  detail::GroundProgram ground;
  detail::LineProgram line;
  detail::FxaaProgram fxaa_program;
  std::unordered_map<const Mesh*, detail::GpuMesh> meshes;
  Stats stats;

  // Per frame, reused (no allocation once they have grown).
  std::vector<unsigned char> readback;
  std::vector<float> line_points;
  std::vector<Item> overlay_items;
  std::vector<std::pair<double, const Item*>> order;
  std::vector<const Item*> near_to_far, far_to_near, overlays_hidden;
  std::vector<double> shadow_key, last_shadow_key;  // what the shadow map was drawn from
  // The depth map of the casters at rest, what it was drawn from, and which casters rest.
  GLuint static_shadow_fbo = 0, static_shadow_tex = 0;
  std::vector<double> static_key, last_static_key;
  std::vector<char> resting;
  std::vector<std::array<int, 4>> shadow_rects, fxaa_rects;
  struct View {
    Eigen::Matrix4d view_proj, inv_view_proj, light_view_proj, light_matrix;
    Eigen::Vector3d camera, to_light, centre;
    double radius = 1, normal_offset = 0;
    // Level of detail: the camera's viewing direction and the size of a pixel one metre in front
    // of it, metres; the size of a shadow-map texel, metres.
    Eigen::Vector3d forward = Eigen::Vector3d::UnitX();
    double pixel_per_depth = 0, shadow_texel = 0;
    Eigen::AlignedBox3d casters;  // world bounds of what casts shadows
  } view;

  // ---- renderer.cpp: context, buffers, the frame's recipe, read-back
  Impl(int w, int h, const RenderOptions& o);
  ~Impl();
  void make_current() {
    if (OSMesaGetCurrentContext() != ctx) OSMesaMakeCurrent(ctx, dummy.data(), GL_UNSIGNED_BYTE, 16, 16);
  }
  void create_context();
  void create_framebuffers();
  // Throw klimt::Error naming `what` when the bound framebuffer is incomplete, or when GL ran out
  // of memory.
  void check_framebuffer(const char* what) const;
  void check_memory(const char* what) const;
  void render(const Frame& frame, const Camera& camera, Image& out);
  void setup_view(const Frame& frame, const Camera& camera);
  void setup_camera(const Frame& frame, const Camera& camera, const Eigen::AlignedBox3d& box);
  GLuint target_fbo() const { return samples > 1 ? msaa_fbo : (fxaa ? scene_fbo : resolve_fbo); }
  void begin_picture(const Frame& frame);
  void read_image(Image& out);

  // ---- render_programs.cpp
  void create_programs();
  void create_geometry();

  // ---- items.cpp
  const detail::GpuMesh& gpu(const Mesh& mesh, const MeshHandle& keep);
  const detail::GpuMesh& gpu_of(const Item& item);
  // The level of detail to draw `item` with (0: full), by RenderOptions::lod_pixels.
  int level_of(const Item& item, const detail::GpuMesh& g, bool shadow_pass) const;
  Eigen::Matrix4d model_matrix(const Item& item) const;
  void sort_items(const Frame& frame, const Camera& camera);
  void begin_scene(const detail::SceneProgram& p);
  void draw_items(const std::vector<const Item*>& items, bool transparent_parts, double alpha);
  void draw_transparent();

  // ---- shadows.cpp
  void create_shadow_maps();
  void setup_sun(const Frame& frame, const Eigen::AlignedBox3d& box);
  void shadow_pass(const Frame& frame);
  void make_shadow_key(const Frame& frame);
  bool find_resting();
  void begin_shadow_map(GLuint fbo);
  void draw_caster(const Item& item);

  // ---- background.cpp
  void create_background();
  void draw_sky();
  // with_shadows false: the ground as if nothing cast a shadow. rect (GL pixels x0, y0, x1, y1):
  // only there, on the ground already in the depth buffer.
  void draw_ground(const Frame& frame, bool with_shadows, const int* rect = nullptr);
  void draw_background(const Frame& frame);
  void draw_ground_and_sky(const Frame& frame);
  // The shadowed part of the ground on a kept background: the ground drawn again where each
  // caster's shadow can fall (see footprint_rect), overlapping rectangles merged.
  void draw_ground_shadows(const Frame& frame);
  bool footprint_rect(const Eigen::AlignedBox3d& caster, double ground_z, std::array<int, 4>& rect) const;

  // ---- overlays.cpp
  void build_overlays(const Frame& frame);
  void draw_overlays(const Frame& frame);
  void draw_trails(const Frame& frame, double alpha);
  // The picture's rectangle (GL pixels x0, y0, x1, y1) that holds `box`, widened by `margin`
  // pixels; false when it is off the picture.
  bool screen_rect(const Eigen::AlignedBox3d& box, int margin, std::array<int, 4>& rect) const;
  void post_pass(const Frame& frame);
  void draw_labels(const Frame& frame, const Camera& camera, Image& out);
};

}  // namespace klimt::render
