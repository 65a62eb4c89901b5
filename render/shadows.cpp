// Shadows: the sun's orthographic view around the casters, the shadow map drawn from it (depth
// from the sun, compared in the lit shaders), skipped while no caster moved, and the depth map of
// the casters at rest that the shadow map starts from while only some of them move.
#include "renderer_impl.hpp"

namespace klimt::render {

using namespace detail;
using Eigen::Matrix4d;
using Eigen::Vector3d;

namespace {

// The shadow key's lengths: the light's matrix, and each caster's (see make_shadow_key).
constexpr std::size_t kLight = 16, kPerCaster = 19;

// A square depth texture of `size` texels a side, bound.
GLuint depth_texture(int size, GLint filter) {
  GLuint tex = 0;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, size, size, 0, GL_DEPTH_COMPONENT, GL_FLOAT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
  return tex;
}

// A framebuffer, bound, that draws only into the depth texture `tex`.
GLuint depth_framebuffer(GLuint tex) {
  const GLuint fbo = new_framebuffer();
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, tex, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  return fbo;
}

}  // namespace

void Renderer::Impl::create_shadow_maps() {
  // Shadow map: a depth texture compared in the shader (sampler2DShadow, bilinear PCF).
  shadow_tex = depth_texture(shadow_size, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  shadow_fbo = depth_framebuffer(shadow_tex);
  check_memory("shadow map");
  check_framebuffer("shadow");
  if (shadows) {
    // The casters at rest: only copied (a blit), never sampled.
    static_shadow_tex = depth_texture(shadow_size, GL_NEAREST);
    static_shadow_fbo = depth_framebuffer(static_shadow_tex);
    check_memory("shadow map");
    check_framebuffer("resting shadow");
  }
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);  // an empty map: everything lit
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

// The sun: an orthographic box around the shadow casters (or the scene's `box` when nothing casts
// one), snapped to a grid of whole texels and sized in steps of 1/8 octave, so that shadows stay
// put while things move.
void Renderer::Impl::setup_sun(const Frame& frame, const Eigen::AlignedBox3d& box) {
  View& v = view;
  Vector3d L = options.light_direction;
  if (!(L.norm() > 1e-9)) L = Vector3d(0, 0, -1);
  L.normalize();
  v.to_light = -L;
  Eigen::AlignedBox3d casters;
  for (const Item& item : frame.items)
    if (item.cast_shadow) casters.extend(detail::world_bounds(item));
  v.casters = casters;
  if (casters.isEmpty()) casters = box;
  const Vector3d c = casters.center();
  // The box's centre is snapped to an eighth of its half-size (a whole number of texels for map
  // sizes that are multiples of 16), so that it stays while the casters move a little and the map
  // of the casters at rest can be kept (shadow_pass); the half-size leaves room for that snap.
  const double rs = quantise_up(std::max(0.5 * casters.diagonal().norm(), 0.01) * 1.13);
  const Vector3d up_ref = std::abs(L.z()) > 0.99 ? Vector3d::UnitX() : Vector3d::UnitZ();
  const Vector3d right = L.cross(up_ref).normalized(), up = right.cross(L);
  Matrix4d V = Matrix4d::Identity();
  V.block<1, 3>(0, 0) = right.transpose();
  V.block<1, 3>(1, 0) = up.transpose();
  V.block<1, 3>(2, 0) = -L.transpose();
  const double texel = 2 * rs / shadow_size;
  v.shadow_texel = texel;
  const double snap = rs / 8;
  const Vector3d cl = ((V.topLeftCorner<3, 3>() * c) / snap).array().round().matrix() * snap;
  // Orthographic: x, y in [cl - rs, cl + rs]; depth along L over the casters' sphere.
  const double d_near = -cl.z() - 1.05 * rs, d_far = -cl.z() + 1.05 * rs;
  Matrix4d P = Matrix4d::Identity();
  P(0, 0) = 1 / rs, P(0, 3) = -cl.x() / rs;
  P(1, 1) = 1 / rs, P(1, 3) = -cl.y() / rs;
  P(2, 2) = -2 / (d_far - d_near), P(2, 3) = -(d_far + d_near) / (d_far - d_near);
  v.light_view_proj = P * V;
  Matrix4d bias = Matrix4d::Identity();
  bias.topLeftCorner<3, 3>() *= 0.5;
  bias.topRightCorner<3, 1>() = Vector3d::Constant(0.5);
  v.light_matrix = bias * v.light_view_proj;
  v.normal_offset = 1.5 * texel;
}

void Renderer::Impl::shadow_pass(const Frame& frame) {
  // Nothing may sample the shadow map while it is drawn into.
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, 0);
  if (!shadows) return;
  // The map depends only on the casters and the light: when neither moved (an orbiting camera, a
  // still scene), the last one is still right.
  make_shadow_key(frame);
  if (shadow_key == last_shadow_key) return;

  // Casters that rest (as in the last map: a robot's base, a table) are kept in a depth map of
  // their own, copied in, and only the others are drawn over it; depth testing makes that the
  // same map as drawing them all.
  const bool any_resting = find_resting();
  last_shadow_key.swap(shadow_key);
  if (any_resting && static_key != last_static_key) {
    begin_shadow_map(static_shadow_fbo);
    glClear(GL_DEPTH_BUFFER_BIT);
    std::size_t c = 0;
    for (const Item& item : frame.items)
      if (item.cast_shadow && resting[c++]) draw_caster(item);
    last_static_key.swap(static_key);
  }
  if (any_resting) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, static_shadow_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, shadow_fbo);
    glBlitFramebuffer(0, 0, shadow_size, shadow_size, 0, 0, shadow_size, shadow_size, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
    begin_shadow_map(shadow_fbo);
  } else {
    begin_shadow_map(shadow_fbo);
    glClear(GL_DEPTH_BUFFER_BIT);
  }
  std::size_t c = 0;
  for (const Item& item : frame.items)
    if (item.cast_shadow && !(any_resting && resting[c++])) draw_caster(item);
  glDisable(GL_POLYGON_OFFSET_FILL);
  glDisable(GL_CULL_FACE);
}

// What the shadow map is drawn from: the light's matrix, then per caster its mesh, shape,
// proportions and pose.
void Renderer::Impl::make_shadow_key(const Frame& frame) {
  shadow_key.clear();
  shadow_key.insert(shadow_key.end(), view.light_view_proj.data(), view.light_view_proj.data() + kLight);
  for (const Item& item : frame.items) {
    if (!item.cast_shadow) continue;
    const Matrix4d M = model_matrix(item);
    shadow_key.push_back(static_cast<double>(reinterpret_cast<std::uintptr_t>(item.mesh.get())));
    shadow_key.push_back(static_cast<double>(item.shape));
    shadow_key.push_back(item.size.z() / std::max(item.size.x(), 1e-12));
    shadow_key.insert(shadow_key.end(), M.data(), M.data() + 16);
  }
}

// Marks the casters whose part of shadow_key is that of the last map (under the same light and
// with as many casters), and makes static_key, what the map of those is drawn from; true when
// any rests.
bool Renderer::Impl::find_resting() {
  const bool comparable = last_shadow_key.size() == shadow_key.size() &&
                          std::equal(shadow_key.begin(), shadow_key.begin() + kLight, last_shadow_key.begin());
  resting.assign((shadow_key.size() - kLight) / kPerCaster, 0);
  static_key.clear();
  if (comparable) {
    static_key.insert(static_key.end(), shadow_key.begin(), shadow_key.begin() + kLight);
    for (std::size_t c = 0; c < resting.size(); ++c) {
      const auto at = shadow_key.begin() + static_cast<std::ptrdiff_t>(kLight + c * kPerCaster);
      resting[c] = std::equal(at, at + kPerCaster, last_shadow_key.begin() + (at - shadow_key.begin()));
      if (!resting[c]) continue;
      static_key.push_back(static_cast<double>(c));
      static_key.insert(static_key.end(), at, at + kPerCaster);
    }
  }
  return static_key.size() > kLight;
}

void Renderer::Impl::begin_shadow_map(GLuint fbo) {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glViewport(0, 0, shadow_size, shadow_size);
  glEnable(GL_DEPTH_TEST);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(1.1f, 2.0f);
  glUseProgram(shadow.id);
  uniform(shadow.light_view_proj, view.light_view_proj);
}

void Renderer::Impl::draw_caster(const Item& item) {
  const GpuMesh& g = gpu_of(item);
  if (g.mesh->solid) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
  } else {
    glDisable(GL_CULL_FACE);
  }
  uniform(shadow.model, model_matrix(item));
  glBindVertexArray(g.vao);
  const int level = level_of(item, g, true);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(g.level_indices(level)), GL_UNSIGNED_INT,
                 index_offset(g.level_first[level]));
  stats.shadow_triangles += g.level_indices(level) / 3;
}

}  // namespace klimt::render
