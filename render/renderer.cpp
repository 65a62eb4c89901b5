// The OSMesa renderer: an OpenGL 3.3 core context on llvmpipe, drawing a Frame into an Image.
//
// Per picture: a shadow pass (depth from the sun into a shadow map; skipped while no caster
// moved; casters at rest come from a depth map of their own), then into the picture buffer the
// kept background (sky and unshadowed ground, redrawn when the camera or stage changed), the
// opaque items near to far, the ground again where shadows can fall, the overlays and the
// transparent parts far to near; FXAA around the items (or an MSAA resolve, which draws ground
// and sky behind the items every time), a read-back flipped to top-down rows, and the labels
// drawn on the image. Meshes are uploaded once per Mesh with all their levels of detail; per
// item only uniforms and the level change.
//
// llvmpipe shades vertices and sets up triangles on the calling thread and rasterizes on worker
// threads; robot meshes have more triangles than the picture has pixels, so the cost is per
// triangle (see bench/README.md): few shader outputs, back faces culled on closed meshes,
// cheap fragment shaders.
//
// This file holds the context, the framebuffers, the frame's recipe (render) and the read-back;
// renderer_impl.hpp lists the files of the passes.
#include <cstdio>
#include <cstdlib>

#include "klimt/error.hpp"
#include "renderer_impl.hpp"

namespace klimt::render {

using namespace detail;
using Eigen::Vector3d;

namespace {

std::string gl_string(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

std::string gl_error_name(GLenum e) {
  switch (e) {
    case GL_OUT_OF_MEMORY:
      return "out of memory";
    case GL_INVALID_VALUE:
      return "invalid value";
    case GL_INVALID_OPERATION:
      return "invalid operation";
    case GL_INVALID_ENUM:
      return "invalid enum";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "invalid framebuffer operation";
    default: {
      char b[16];
      std::snprintf(b, sizeof b, "0x%04x", e);
      return b;
    }
  }
}

}  // namespace

GLuint detail::new_framebuffer() {
  GLuint fbo = 0;
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  return fbo;
}

GLuint detail::attach_renderbuffer(GLenum attachment, GLenum format, int samples, int width, int height) {
  GLuint rb = 0;
  glGenRenderbuffers(1, &rb);
  glBindRenderbuffer(GL_RENDERBUFFER, rb);
  if (samples > 1) glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, width, height);
  else glRenderbufferStorage(GL_RENDERBUFFER, format, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, rb);
  return rb;
}

// ---- The frame's recipe ----------------------------------------------------------------------

void Renderer::Impl::render(const Frame& frame, const Camera& camera, Image& out) {
  make_current();
  stats = Stats{};
  setup_view(frame, camera);
  shadow_pass(frame);
  begin_picture(frame);
  sort_items(frame, camera);
  draw_items(near_to_far, false, 1.0);  // the opaque parts
  draw_ground_and_sky(frame);
  draw_overlays(frame);
  draw_transparent();
  post_pass(frame);
  read_image(out);
  draw_labels(frame, camera, out);
}

// The camera's view and the sun's, both made from the scene's bounds (the items, trails and axes).
void Renderer::Impl::setup_view(const Frame& frame, const Camera& camera) {
  Eigen::AlignedBox3d box = frame.bounds();
  for (const Axes& a : frame.axes) box.extend(a.X_WF.translation());
  if (box.isEmpty())
    box = Eigen::AlignedBox3d(camera.target - Vector3d::Constant(0.5), camera.target + Vector3d::Constant(0.5));
  setup_camera(frame, camera, box);
  setup_sun(frame, box);
}

void Renderer::Impl::setup_camera(const Frame& frame, const Camera& camera, const Eigen::AlignedBox3d& box) {
  View& v = view;
  // The scene's bounding sphere now, and the stage: the sphere the ground's size, grid and haze
  // are made for (Ground::radius, or the scene's), its radius in steps of 1/8 octave and its
  // centre on a grid of an eighth of that. The stage and the clip planes (the far one in 1/8, the
  // near one in whole octaves) stay while the robot moves, so that the background can be kept
  // (draw_background).
  const Vector3d scene_centre = box.center();
  const double scene_radius = std::max(0.5 * box.diagonal().norm(), 0.02);
  const bool fixed_stage = frame.ground.radius > 0;
  v.radius = quantise_up(fixed_stage ? frame.ground.radius : scene_radius);
  const double step = v.radius / 8;
  v.centre = ((fixed_stage ? frame.ground.center : scene_centre) / step).array().round().matrix() * step;
  v.camera = camera.position;

  // Clip planes: the scene, and the ground to its faded edge.
  const double ground_half = std::max(8.0 * v.radius, 2.0);
  const double scene_dist = (camera.position - scene_centre).norm();
  double far_d = camera.far;
  if (far_d <= 0)
    far_d = quantise_up(std::max((camera.position - v.centre).norm() + 1.5 * ground_half + 1.25 * v.radius,
                                 scene_dist + scene_radius));
  double near_d = camera.near;
  if (near_d <= 0) {
    double closest = scene_dist - scene_radius;
    if (frame.ground.visible) closest = std::min(closest, std::abs(camera.position.z() - frame.ground.z));
    near_d = std::max({quantise_down(0.8 * closest), far_d * 2e-5, 1e-4});
  }
  far_d = std::max(far_d, near_d * 2);
  const double aspect = static_cast<double>(width) / height;
  v.view_proj = camera.projection(aspect, near_d, far_d) * camera.view();
  v.forward = (camera.target - camera.position).normalized();
  if (!v.forward.allFinite()) v.forward = Vector3d::UnitX();
  v.pixel_per_depth = 2 * std::tan(0.5 * camera.fov_deg * M_PI / 180) / height;
  v.inv_view_proj = v.view_proj.inverse();
}

// Into the picture's buffer: the kept background copied in, or (without one) only the depth
// cleared, since the sky then covers whatever the items leave; the shadow map on unit 0.
void Renderer::Impl::begin_picture(const Frame& frame) {
  glBindFramebuffer(GL_FRAMEBUFFER, target_fbo());
  glViewport(0, 0, width, height);
  glDepthMask(GL_TRUE);
  if (background_fbo) draw_background(frame);
  else glClear(GL_DEPTH_BUFFER_BIT);
  glViewport(0, 0, width, height);
  glBindTexture(GL_TEXTURE_2D, shadow_tex);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
}

void Renderer::Impl::read_image(Image& out) {
  if (samples > 1) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
    glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve_fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  readback.resize(static_cast<std::size_t>(width) * height * 4);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, readback.data());
  if (out.width != width || out.height != height || out.channels != 3) out = Image(width, height, 3);
  // GL's rows run bottom-up; images top-down.
  for (int y = 0; y < height; ++y) {
    const unsigned char* src = readback.data() + static_cast<std::size_t>(height - 1 - y) * width * 4;
    std::uint8_t* dst = out.at(0, y);
    for (int x = 0; x < width; ++x, src += 4, dst += 3) {
      dst[0] = src[0];
      dst[1] = src[1];
      dst[2] = src[2];
    }
  }
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

// ---- Context and buffers ---------------------------------------------------------------------

Renderer::Impl::Impl(int w, int h, const RenderOptions& o) : width(w), height(h), options(o) {
  if (w < 1 || h < 1)
    throw Error("render size " + std::to_string(w) + "x" + std::to_string(h) + ": width and height must be at least 1");
  create_context();
  try {
    GLint max_rb = 0, max_samples = 1, dims[2] = {0, 0};
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, dims);
    const int limit = std::min<int>(max_rb, std::min(dims[0], dims[1]));
    if (w > limit || h > limit)
      throw Error("render size " + std::to_string(w) + "x" + std::to_string(h) + ": the OpenGL limit of " + info +
                  " is " + std::to_string(limit) + " pixels a side");
    samples = std::clamp(options.samples, 1, std::max(1, static_cast<int>(max_samples)));
    fxaa = options.fxaa && samples == 1;
    shadows = options.shadow_map >= 0;
    // About one texel per pixel of the picture: a power of two of at least 3/4 of its larger side.
    int wanted = options.shadow_map;
    if (wanted == 0) {
      wanted = 512;
      while (wanted < 4096 && wanted < 3 * std::max(w, h) / 4) wanted *= 2;
    }
    shadow_size = shadows ? std::clamp(wanted, 16, static_cast<int>(max_rb)) : 1;
    create_programs();
    create_framebuffers();
    create_background();
    create_shadow_maps();
    create_geometry();
    const GLenum e = glGetError();
    if (e != GL_NO_ERROR)
      throw Error("render: OpenGL error (" + gl_error_name(e) + ") while creating the " + std::to_string(w) + "x" +
                  std::to_string(h) + " buffers");
  } catch (...) {
    OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    OSMesaDestroyContext(ctx);
    ctx = nullptr;
    throw;
  }
}

Renderer::Impl::~Impl() {
  if (!ctx) return;
  make_current();
  for (auto& [mesh, g] : meshes) {
    glDeleteVertexArrays(1, &g.vao);
    glDeleteBuffers(1, &g.vbo);
    glDeleteBuffers(1, &g.ebo);
  }
  const GLuint fbos[] = {msaa_fbo, resolve_fbo, shadow_fbo, scene_fbo, background_fbo, static_shadow_fbo};
  glDeleteFramebuffers(6, fbos);
  const GLuint rbs[] = {msaa_color, msaa_depth, resolve_color, resolve_depth, scene_depth, background_color,
                        background_depth};
  glDeleteRenderbuffers(7, rbs);
  const GLuint textures[] = {shadow_tex, scene_tex, static_shadow_tex};
  glDeleteTextures(3, textures);
  const GLuint vaos[] = {ground_vao, sky_vao, line_vao};
  glDeleteVertexArrays(3, vaos);
  const GLuint bufs[] = {ground_vbo, line_vbo};
  glDeleteBuffers(2, bufs);
  for (GLuint p : {scene.id, scene_vc.id, shadow.id, sky.id, ground.id, line.id, fxaa_program.id}) glDeleteProgram(p);
  OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
  OSMesaDestroyContext(ctx);
}

void Renderer::Impl::create_context() {
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                         OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx) {
    std::string hint;
    if (const char* v = std::getenv("MESA_GL_VERSION_OVERRIDE")) hint = " (MESA_GL_VERSION_OVERRIDE=" + std::string(v) + ")";
    throw Error("render: OSMesa cannot create an OpenGL 3.3 core context" + hint +
                "; klimt renders offscreen with Mesa's OSMesa (llvmpipe, Mesa 12 or newer: Debian package "
                "libosmesa6)");
  }
  if (!OSMesaMakeCurrent(ctx, dummy.data(), GL_UNSIGNED_BYTE, 16, 16)) {
    OSMesaDestroyContext(ctx);
    ctx = nullptr;
    throw Error("render: OSMesa cannot make its OpenGL context current");
  }
  const std::string renderer = gl_string(GL_RENDERER), version = gl_string(GL_VERSION);
  if (renderer.empty() || version.empty()) {
    OSMesaMakeCurrent(nullptr, nullptr, GL_UNSIGNED_BYTE, 0, 0);
    OSMesaDestroyContext(ctx);
    ctx = nullptr;
    throw Error("render: the OpenGL context answers no GL_VERSION (is libGL linked before libOSMesa? "
                "it must not be)");
  }
  info = renderer + ", " + version;
}

void Renderer::Impl::check_framebuffer(const char* what) const {
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  if (status != GL_FRAMEBUFFER_COMPLETE) {
    char b[160];
    std::snprintf(b, sizeof b, "render: the %s framebuffer (%dx%d, %d samples) is incomplete (0x%04x)", what, width,
                  height, samples, status);
    throw Error(b);
  }
}

void Renderer::Impl::check_memory(const char* what) const {
  if (glGetError() == GL_OUT_OF_MEMORY)
    throw Error("render: not enough memory for the " + std::string(what) + " of a " + std::to_string(width) + "x" +
                std::to_string(height) + " image");
}

// The picture's buffers (the kept background's are made in background.cpp, the shadow maps in
// shadows.cpp).
void Renderer::Impl::create_framebuffers() {
  // Resolve target (and the render target itself without MSAA or FXAA, then with a depth buffer).
  resolve_fbo = new_framebuffer();
  resolve_color = attach_renderbuffer(GL_COLOR_ATTACHMENT0, GL_RGBA8, 1, width, height);
  if (samples == 1 && !fxaa)
    resolve_depth = attach_renderbuffer(GL_DEPTH_ATTACHMENT, GL_DEPTH_COMPONENT24, 1, width, height);
  check_memory("colour buffer");
  check_framebuffer("resolve");
  if (samples > 1) {
    msaa_fbo = new_framebuffer();
    msaa_color = attach_renderbuffer(GL_COLOR_ATTACHMENT0, GL_RGBA8, samples, width, height);
    msaa_depth = attach_renderbuffer(GL_DEPTH_ATTACHMENT, GL_DEPTH_COMPONENT24, samples, width, height);
    check_memory("multisample buffers");
    check_framebuffer("multisample");
  }
  if (fxaa) {
    // The picture as a texture, for the FXAA pass to read.
    scene_fbo = new_framebuffer();
    glGenTextures(1, &scene_tex);
    glBindTexture(GL_TEXTURE_2D, scene_tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, scene_tex, 0);
    scene_depth = attach_renderbuffer(GL_DEPTH_ATTACHMENT, GL_DEPTH_COMPONENT24, 1, width, height);
    check_memory("picture buffers");
    check_framebuffer("picture");
  }
}

// ---- Renderer ------------------------------------------------------------------------------

Renderer::Renderer(int width, int height, const RenderOptions& options)
    : impl_(std::make_unique<Impl>(width, height, options)) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

int Renderer::width() const { return impl_->width; }
int Renderer::height() const { return impl_->height; }
std::string Renderer::gl_info() const { return impl_->info; }
std::size_t Renderer::uploaded_meshes() const { return impl_->meshes.size(); }
const Renderer::Stats& Renderer::last_stats() const { return impl_->stats; }

Image Renderer::render(const Frame& frame, const Camera& camera) {
  Image out;
  render(frame, camera, out);
  return out;
}

void Renderer::render(const Frame& frame, const Camera& camera, Image& out) { impl_->render(frame, camera, out); }

}  // namespace klimt::render
