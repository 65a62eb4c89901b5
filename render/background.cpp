// The background: a sky gradient at the far plane and a ground square with a grid, hazed towards
// its edge. Without MSAA it is kept: the sky and the unshadowed ground are drawn only when the
// camera or the stage changed, copied into every picture, and only the ground's shadowed part
// is drawn again on it.
#include "renderer_impl.hpp"

namespace klimt::render {

using namespace detail;
using Eigen::Vector3d;

// Only without MSAA: GL cannot copy (blit) a background into a multisampled picture.
void Renderer::Impl::create_background() {
  if (samples != 1 || !options.keep_background) return;
  background_fbo = new_framebuffer();
  background_color = attach_renderbuffer(GL_COLOR_ATTACHMENT0, GL_RGBA8, 1, width, height);
  background_depth = attach_renderbuffer(GL_DEPTH_ATTACHMENT, GL_DEPTH_COMPONENT24, 1, width, height);
  check_memory("background buffers");
  check_framebuffer("background");
}

// After the opaque items, so that depth testing shades only the ground and sky that show.
void Renderer::Impl::draw_ground_and_sky(const Frame& frame) {
  if (background_fbo) {
    draw_ground_shadows(frame);
  } else {
    draw_ground(frame, true);
    draw_sky();
  }
}

void Renderer::Impl::draw_sky() {
  // At the far plane, after everything opaque: only where nothing else was drawn.
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  glDepthMask(GL_FALSE);
  glUseProgram(sky.id);
  uniform(sky.inv_view_proj, view.inv_view_proj);
  uniform(sky.camera, view.camera);
  uniform(sky.horizon, kHorizon);
  uniform(sky.zenith, kZenith);
  glUniform1f(sky.plain, options.sky ? 0.0f : 1.0f);
  glBindVertexArray(sky_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
}

void Renderer::Impl::draw_ground(const Frame& frame, bool with_shadows, const int* rect) {
  if (!frame.ground.visible) return;
  glEnable(GL_DEPTH_TEST);
  if (rect) {
    // The same square again: its fragments have the depth already stored.
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    glEnable(GL_SCISSOR_TEST);
    glScissor(rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]);
  } else {
    glDepthFunc(GL_LESS);
  }
  glUseProgram(ground.id);
  const double half = std::max(8.0 * view.radius, 2.0);
  double spacing = frame.ground.spacing;
  if (!(spacing > 0)) spacing = std::pow(10.0, std::floor(std::log10(2 * view.radius))) / 10.0;
  const Vector3d centre(view.centre.x(), view.centre.y(), frame.ground.z);
  uniform(ground.center, centre);
  glUniform1f(ground.half_size, static_cast<float>(half));
  uniform(ground.view_proj, view.view_proj);
  uniform(ground.light_matrix, view.light_matrix);
  glUniform1f(ground.normal_offset, static_cast<float>(view.normal_offset));
  glUniform1f(ground.spacing, static_cast<float>(spacing));
  uniform(ground.base, linear(kGroundBase));
  uniform(ground.line, linear(kGroundLine));
  uniform(ground.horizon, kHorizon);
  uniform(ground.sun, Eigen::Vector3f(kSun * static_cast<float>(std::max(view.to_light.z(), 0.0))));
  uniform(ground.sky_ambient, kSkyAmbient);
  glUniform1f(ground.shadows, shadows && with_shadows ? 1.0f : 0.0f);
  glUniform2f(ground.shadow_texel, 1.0f / shadow_size, 1.0f / shadow_size);
  glBindVertexArray(ground_vao);
  glDrawArrays(GL_TRIANGLES, 0, 6);
  if (rect) {
    glDisable(GL_SCISSOR_TEST);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
  }
}

// The sky and the unshadowed ground change only with the camera and the stage: drawn into
// background_fbo when one of them changed, and copied (colour and depth) into the picture.
void Renderer::Impl::draw_background(const Frame& frame) {
  background_key.clear();
  background_key.insert(background_key.end(), view.view_proj.data(), view.view_proj.data() + 16);
  background_key.insert(background_key.end(), view.camera.data(), view.camera.data() + 3);
  background_key.insert(background_key.end(), view.centre.data(), view.centre.data() + 3);
  background_key.insert(background_key.end(), {view.radius, frame.ground.visible ? 1.0 : 0.0, frame.ground.z,
                                               frame.ground.spacing});
  const bool redraw = background_key != last_background_key;
  if (redraw) {
    last_background_key.swap(background_key);
    glBindFramebuffer(GL_FRAMEBUFFER, background_fbo);
    glViewport(0, 0, width, height);
    glDepthMask(GL_TRUE);
    glClear(GL_DEPTH_BUFFER_BIT);
    draw_ground(frame, false);
    draw_sky();
  }
  stats.background_reused = !redraw;
  glBindFramebuffer(GL_READ_FRAMEBUFFER, background_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target_fbo());
  glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  glBindFramebuffer(GL_FRAMEBUFFER, target_fbo());
}

void Renderer::Impl::draw_ground_shadows(const Frame& frame) {
  if (!shadows || !frame.ground.visible || view.casters.isEmpty() || view.to_light.z() <= 0) return;
  shadow_rects.clear();
  std::array<int, 4> r;
  for (const Item& item : frame.items)
    if (item.cast_shadow && footprint_rect(detail::world_bounds(item), frame.ground.z, r)) shadow_rects.push_back(r);
  merge_rects(shadow_rects);
  for (const std::array<int, 4>& rect : shadow_rects) draw_ground(frame, true, rect.data());
}

// Where the shadow of what lies in `caster` can fall on the ground, as a rectangle of GL pixels
// (x0, y0, x1, y1): the footprint of the box along the sunlight, widened by the shadow filter's
// reach; false when it is off the picture. Everywhere else the shadow lookups see nothing and
// the ground is the unshadowed one of the background.
bool Renderer::Impl::footprint_rect(const Eigen::AlignedBox3d& caster, double ground_z, std::array<int, 4>& rect) const {
  const Vector3d L = -view.to_light;
  const double z = ground_z;
  Eigen::AlignedBox2d footprint;
  for (int k = 0; k < 8; ++k) {
    const Vector3d p = caster.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k));
    footprint.extend(p.head<2>());
    footprint.extend((p + L * ((z - p.z()) / L.z())).head<2>());
  }
  const double margin = 4 * view.shadow_texel + 2 * view.normal_offset;
  footprint.min().array() -= margin;
  footprint.max().array() += margin;
  return screen_rect(Eigen::AlignedBox3d(Vector3d(footprint.min().x(), footprint.min().y(), z),
                                         Vector3d(footprint.max().x(), footprint.max().y(), z)),
                     2, rect);
}

}  // namespace klimt::render
