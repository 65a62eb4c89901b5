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
#include <GL/osmesa.h>
// osmesa.h includes GL/gl.h, which includes GL/glext.h (prototypes: GL_GLEXT_PROTOTYPES).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <unordered_map>

#include "internal.hpp"
#include "klimt/error.hpp"

namespace klimt::render {

namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Matrix4d;
using Eigen::Matrix4f;
using Eigen::Vector3d;
using Eigen::Vector4d;

// Look (linear light unless marked sRGB).
const Eigen::Vector3f kSun(2.15f, 2.06f, 1.94f);
const Eigen::Vector3f kSkyAmbient(0.40f, 0.44f, 0.50f);
const Eigen::Vector3f kGroundAmbient(0.19f, 0.18f, 0.17f);
const Eigen::Vector3f kHorizon(0.86f, 0.89f, 0.93f);  // sRGB
const Eigen::Vector3f kZenith(0.40f, 0.57f, 0.80f);   // sRGB
const Eigen::Vector3f kGroundBase(0.70f, 0.71f, 0.73f);  // sRGB
const Eigen::Vector3f kGroundLine(0.44f, 0.46f, 0.49f);  // sRGB
const Vector4d kAxisColor[3] = {{0.90, 0.16, 0.14, 1}, {0.22, 0.74, 0.24, 1}, {0.15, 0.38, 0.93, 1}};

std::string gl_string(GLenum name) {
  const GLubyte* s = glGetString(name);
  return s ? reinterpret_cast<const char*>(s) : "";
}

GLuint compile_shader(GLenum type, const char* source, const char* name) {
  const GLuint shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw Error(std::string("render: shader ") + name + " does not compile: " + log);
  }
  return shader;
}

GLuint link_program(const char* vs, const char* fs, const char* name) {
  const GLuint v = compile_shader(GL_VERTEX_SHADER, vs, name);
  const GLuint f = compile_shader(GL_FRAGMENT_SHADER, fs, name);
  const GLuint program = glCreateProgram();
  glAttachShader(program, v);
  glAttachShader(program, f);
  glLinkProgram(program);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    glDeleteProgram(program);
    throw Error(std::string("render: shader program ") + name + " does not link: " + log);
  }
  return program;
}

// Inserts `define` after the #version line of a shader.
std::string with_define(const char* source, const std::string& define) {
  std::string s = source;
  const std::size_t eol = s.find('\n');
  return eol == std::string::npos ? s : s.substr(0, eol + 1) + define + s.substr(eol + 1);
}

struct SceneProgram {
  GLuint id = 0;
  GLint model, normal_matrix, view_proj, light_matrix, normal_offset, color, specular, shininess, camera, to_light, sun,
      sky_ambient, ground_ambient, shadows, shadow_map;
  // vertex_color: the variant that reads per-vertex colours (attribute 2).
  void init(bool vertex_color) {
    const std::string define = vertex_color ? "#define VERTEX_COLOR 1\n" : "";
    const std::string vs = with_define(shaders::scene_vert, define), fs = with_define(shaders::scene_frag, define);
    id = link_program(vs.c_str(), fs.c_str(), vertex_color ? "scene (vertex colours)" : "scene");
    auto u = [this](const char* n) { return glGetUniformLocation(id, n); };
    model = u("u_model"), normal_matrix = u("u_normal_matrix"), view_proj = u("u_view_proj");
    light_matrix = u("u_light_matrix"), normal_offset = u("u_normal_offset"), color = u("u_color");
    specular = u("u_specular"), shininess = u("u_shininess"), camera = u("u_camera"), to_light = u("u_to_light");
    sun = u("u_sun"), sky_ambient = u("u_sky_ambient"), ground_ambient = u("u_ground_ambient");
    shadows = u("u_shadows"), shadow_map = u("u_shadow_map");
  }
};

struct ShadowProgram {
  GLuint id = 0;
  GLint model, light_view_proj;
  void init() {
    id = link_program(shaders::shadow_vert, shaders::shadow_frag, "shadow");
    model = glGetUniformLocation(id, "u_model");
    light_view_proj = glGetUniformLocation(id, "u_light_view_proj");
  }
};

struct SkyProgram {
  GLuint id = 0;
  GLint inv_view_proj, camera, horizon, zenith, plain;
  void init() {
    id = link_program(shaders::sky_vert, shaders::sky_frag, "sky");
    auto u = [this](const char* n) { return glGetUniformLocation(id, n); };
    inv_view_proj = u("u_inv_view_proj"), camera = u("u_camera"), horizon = u("u_horizon"), zenith = u("u_zenith");
    plain = u("u_plain");
  }
};

struct GroundProgram {
  GLuint id = 0;
  GLint center, half_size, view_proj, light_matrix, normal_offset, spacing, base, line, horizon, sun, sky_ambient,
      shadows, shadow_texel, shadow_map;
  void init() {
    id = link_program(shaders::ground_vert, shaders::ground_frag, "ground");
    auto u = [this](const char* n) { return glGetUniformLocation(id, n); };
    center = u("u_center"), half_size = u("u_half_size"), view_proj = u("u_view_proj");
    light_matrix = u("u_light_matrix"), normal_offset = u("u_normal_offset"), spacing = u("u_spacing");
    base = u("u_base"), line = u("u_line"), horizon = u("u_horizon"), sun = u("u_sun");
    sky_ambient = u("u_sky_ambient"), shadows = u("u_shadows"), shadow_texel = u("u_shadow_texel");
    shadow_map = u("u_shadow_map");
  }
};

struct LineProgram {
  GLuint id = 0;
  GLint view_proj, color;
  void init() {
    id = link_program(shaders::line_vert, shaders::line_frag, "line");
    view_proj = glGetUniformLocation(id, "u_view_proj");
    color = glGetUniformLocation(id, "u_color");
  }
};

struct FxaaProgram {
  GLuint id = 0;
  GLint image, texel;
  void init() {
    id = link_program(shaders::post_vert, shaders::fxaa_frag, "fxaa");
    image = glGetUniformLocation(id, "u_image");
    texel = glGetUniformLocation(id, "u_texel");
  }
};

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

void* index_offset(std::uint32_t first) {
  return reinterpret_cast<void*>(static_cast<std::uintptr_t>(first) * sizeof(std::uint32_t));
}

// sRGB to linear light, with the shaders' gamma of 2.
Eigen::Vector3f linear(const Eigen::Vector3f& c) { return c.cwiseProduct(c); }

void uniform(GLint loc, const Eigen::Vector3f& v) { glUniform3f(loc, v.x(), v.y(), v.z()); }
void uniform(GLint loc, const Vector3d& v) {
  glUniform3f(loc, static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
}
void uniform(GLint loc, const Matrix4d& m) {
  const Matrix4f f = m.cast<float>();
  glUniformMatrix4fv(loc, 1, GL_FALSE, f.data());
}
// Quantises a length to 1/8 octaves (shadow maps that do not shimmer as the scene moves).
double quantise_up(double x) { return std::exp2(std::ceil(std::log2(std::max(x, 1e-6)) * 8.0) / 8.0); }
// Down to a power of two (a near clip plane that stays while the scene moves).
double quantise_down(double x) { return std::exp2(std::floor(std::log2(std::max(x, 1e-12)))); }

// Joins rectangles (x0, y0, x1, y1) whose union is no larger than the two apart, until none are
// left to join: fewer, larger passes over the same pixels, and none drawn twice over much.
void merge_rects(std::vector<std::array<int, 4>>& rects) {
  auto area = [](const std::array<int, 4>& a) { return static_cast<long>(a[2] - a[0]) * (a[3] - a[1]); };
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < rects.size() && !merged; ++i)
      for (std::size_t j = i + 1; j < rects.size() && !merged; ++j) {
        const std::array<int, 4>&a = rects[i], &b = rects[j];
        const std::array<int, 4> u = {std::min(a[0], b[0]), std::min(a[1], b[1]), std::max(a[2], b[2]),
                                      std::max(a[3], b[3])};
        if (area(u) <= area(a) + area(b)) {
          rects[i] = u;
          rects.erase(rects.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
        }
      }
  }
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
  SceneProgram scene, scene_vc;  // uniform colours per part, and per-vertex colours
  ShadowProgram shadow;
  SkyProgram sky;
  GroundProgram ground;
  LineProgram line;
  FxaaProgram fxaa_program;
  std::unordered_map<const Mesh*, GpuMesh> meshes;
  Stats stats;

  // Per frame, reused (no allocation once they have grown).
  std::vector<unsigned char> readback;
  std::vector<float> line_points;
  std::vector<Item> overlay_items;
  std::vector<std::pair<double, const Item*>> order;
  std::vector<const Item*> opaque, overlays_hidden;
  std::vector<double> shadow_key, last_shadow_key;  // what the shadow map was drawn from
  // The depth map of the casters at rest, what it was drawn from, and which casters rest.
  GLuint static_shadow_fbo = 0, static_shadow_tex = 0;
  std::vector<double> static_key, last_static_key;
  std::vector<char> resting;
  struct View {
    Matrix4d view_proj, inv_view_proj, light_view_proj, light_matrix;
    Vector3d camera, to_light, centre;
    double radius = 1, normal_offset = 0;
    // Level of detail: the camera's viewing direction and the size of a pixel one metre in front
    // of it, metres; the size of a shadow-map texel, metres.
    Vector3d forward = Vector3d::UnitX();
    double pixel_per_depth = 0, shadow_texel = 0;
    Eigen::AlignedBox3d casters;  // world bounds of what casts shadows
  } view;
  // The level of detail to draw `item` with (0: full), by RenderOptions::lod_pixels.
  int level_of(const Item& item, const GpuMesh& g, bool shadow_pass) const;

  Impl(int w, int h, const RenderOptions& o);
  ~Impl();
  void make_current() {
    if (OSMesaGetCurrentContext() != ctx) OSMesaMakeCurrent(ctx, dummy.data(), GL_UNSIGNED_BYTE, 16, 16);
  }
  void create_context();
  void create_framebuffers();
  void create_geometry();
  const GpuMesh& gpu(const Mesh& mesh, const MeshHandle& keep);
  const GpuMesh& gpu_of(const Item& item);
  Matrix4d model_matrix(const Item& item) const;

  void setup_view(const Frame& frame, const Camera& camera);
  void shadow_pass(const Frame& frame);
  void begin_shadow_map(GLuint fbo);
  void draw_caster(const Item& item);
  void draw_sky();
  // with_shadows false: the ground as if nothing cast a shadow. rect (GL pixels x0, y0, x1, y1):
  // only there, on the ground already in the depth buffer.
  void draw_ground(const Frame& frame, bool with_shadows, const int* rect = nullptr);
  void draw_background(const Frame& frame);
  // The shadowed part of the ground on a kept background: the ground drawn again where each
  // caster's shadow can fall (see footprint_rect), overlapping rectangles merged.
  void draw_ground_shadows(const Frame& frame);
  bool footprint_rect(const Eigen::AlignedBox3d& caster, double ground_z, std::array<int, 4>& rect) const;
  std::vector<std::array<int, 4>> shadow_rects;
  void begin_scene(const SceneProgram& p);
  void draw_items(const std::vector<const Item*>& items, bool transparent_parts, double alpha);
  void build_overlays(const Frame& frame);
  void draw_overlays(const Frame& frame);
  GLuint target_fbo() const { return samples > 1 ? msaa_fbo : (fxaa ? scene_fbo : resolve_fbo); }
  void post_pass(const Frame& frame);
  // The picture's rectangle (GL pixels x0, y0, x1, y1) that holds `box`, widened by `margin`
  // pixels; false when it is off the picture.
  bool screen_rect(const Eigen::AlignedBox3d& box, int margin, std::array<int, 4>& rect) const;
  std::vector<std::array<int, 4>> fxaa_rects;
  void read_image(Image& out);
  void draw_labels(const Frame& frame, const Camera& camera, Image& out);
  void render(const Frame& frame, const Camera& camera, Image& out);
};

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
    scene.init(false);
    scene_vc.init(true);
    shadow.init();
    sky.init();
    ground.init();
    line.init();
    fxaa_program.init();
    create_framebuffers();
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

void Renderer::Impl::create_framebuffers() {
  auto check = [this](const char* what) {
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
      char b[160];
      std::snprintf(b, sizeof b, "render: the %s framebuffer (%dx%d, %d samples) is incomplete (0x%04x)", what, width,
                    height, samples, status);
      throw Error(b);
    }
  };
  auto out_of_memory = [this](const char* what) {
    if (glGetError() == GL_OUT_OF_MEMORY)
      throw Error("render: not enough memory for the " + std::string(what) + " of a " + std::to_string(width) + "x" +
                  std::to_string(height) + " image");
  };
  // Resolve target (and the render target itself without MSAA).
  glGenFramebuffers(1, &resolve_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  glGenRenderbuffers(1, &resolve_color);
  glBindRenderbuffer(GL_RENDERBUFFER, resolve_color);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolve_color);
  if (samples == 1 && !fxaa) {
    glGenRenderbuffers(1, &resolve_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, resolve_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, resolve_depth);
  }
  out_of_memory("colour buffer");
  check("resolve");
  if (samples > 1) {
    glGenFramebuffers(1, &msaa_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
    glGenRenderbuffers(1, &msaa_color);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_color);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color);
    glGenRenderbuffers(1, &msaa_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, msaa_depth);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth);
    out_of_memory("multisample buffers");
    check("multisample");
  }
  if (fxaa) {
    glGenFramebuffers(1, &scene_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, scene_fbo);
    glGenTextures(1, &scene_tex);
    glBindTexture(GL_TEXTURE_2D, scene_tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, width, height, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, scene_tex, 0);
    glGenRenderbuffers(1, &scene_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, scene_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, scene_depth);
    out_of_memory("picture buffers");
    check("picture");
  }
  if (samples == 1 && options.keep_background) {
    glGenFramebuffers(1, &background_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, background_fbo);
    glGenRenderbuffers(1, &background_color);
    glBindRenderbuffer(GL_RENDERBUFFER, background_color);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, background_color);
    glGenRenderbuffers(1, &background_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, background_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, background_depth);
    out_of_memory("background buffers");
    check("background");
  }
  // Shadow map: a depth texture compared in the shader (sampler2DShadow, bilinear PCF).
  glGenTextures(1, &shadow_tex);
  glBindTexture(GL_TEXTURE_2D, shadow_tex);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, shadow_size, shadow_size, 0, GL_DEPTH_COMPONENT, GL_FLOAT,
               nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  glGenFramebuffers(1, &shadow_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_tex, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  out_of_memory("shadow map");
  check("shadow");
  if (shadows) {
    glGenTextures(1, &static_shadow_tex);
    glBindTexture(GL_TEXTURE_2D, static_shadow_tex);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, shadow_size, shadow_size, 0, GL_DEPTH_COMPONENT, GL_FLOAT,
                 nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glGenFramebuffers(1, &static_shadow_fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, static_shadow_fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, static_shadow_tex, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    out_of_memory("shadow map");
    check("resting shadow");
  }
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);  // an empty map: everything lit
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void Renderer::Impl::create_geometry() {
  // Ground square corners.
  const float corners[] = {-1, -1, 1, -1, 1, 1, -1, -1, 1, 1, -1, 1};
  glGenVertexArrays(1, &ground_vao);
  glBindVertexArray(ground_vao);
  glGenBuffers(1, &ground_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, ground_vbo);
  glBufferData(GL_ARRAY_BUFFER, sizeof corners, corners, GL_STATIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 0, nullptr);
  // The sky's triangle has no attributes, but core profile wants a vertex array bound.
  glGenVertexArrays(1, &sky_vao);
  // Lines: refilled per frame.
  glGenVertexArrays(1, &line_vao);
  glBindVertexArray(line_vao);
  glGenBuffers(1, &line_vbo);
  glBindBuffer(GL_ARRAY_BUFFER, line_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
  // Texture unit 0 holds the shadow map for the lit programs.
  for (const SceneProgram* p : {&scene, &scene_vc}) {
    glUseProgram(p->id);
    glUniform1i(p->shadow_map, 0);
  }
  glUseProgram(ground.id);
  glUniform1i(ground.shadow_map, 0);
  // Texture unit 1: the picture for the FXAA pass.
  glUseProgram(fxaa_program.id);
  glUniform1i(fxaa_program.image, 1);
  glUniform2f(fxaa_program.texel, 1.0f / width, 1.0f / height);
  glUseProgram(0);
}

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

void Renderer::Impl::setup_view(const Frame& frame, const Camera& camera) {
  View& v = view;
  Eigen::AlignedBox3d box = frame.bounds();
  for (const Axes& a : frame.axes) box.extend(a.X_WF.translation());
  if (box.isEmpty())
    box = Eigen::AlignedBox3d(camera.target - Vector3d::Constant(0.5), camera.target + Vector3d::Constant(0.5));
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

  // The sun: an orthographic box around the shadow casters, snapped to a grid of whole texels and
  // sized in steps of 1/8 octave, so that shadows stay put while things move.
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

void Renderer::Impl::shadow_pass(const Frame& frame) {
  if (!shadows) return;
  // The map depends only on the casters and the light: when neither moved (an orbiting camera, a
  // still scene), the last one is still right. Per caster: mesh, shape, proportions, pose.
  constexpr std::size_t kLight = 16, kPerCaster = 19;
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
  if (shadow_key == last_shadow_key) return;

  // Casters that rest (as in the last map: a robot's base, a table) are kept in a depth map of
  // their own, copied in, and only the others are drawn over it; depth testing makes that the
  // same map as drawing them all.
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
  last_shadow_key.swap(shadow_key);
  const bool any_resting = static_key.size() > kLight;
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

void Renderer::Impl::draw_ground_shadows(const Frame& frame) {
  if (!shadows || !frame.ground.visible || view.casters.isEmpty() || view.to_light.z() <= 0) return;
  shadow_rects.clear();
  std::array<int, 4> r;
  for (const Item& item : frame.items)
    if (item.cast_shadow && footprint_rect(detail::world_bounds(item), frame.ground.z, r)) shadow_rects.push_back(r);
  merge_rects(shadow_rects);
  for (const std::array<int, 4>& rect : shadow_rects) draw_ground(frame, true, rect.data());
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

// Axes and contacts as lit geometry: shafts, arrow heads, dots.
void Renderer::Impl::build_overlays(const Frame& frame) {
  overlay_items.clear();
  auto push = [this](Shape shape, const Vector3d& size, const Isometry3d& X, const Vector4d& rgba) {
    Item item;
    item.shape = shape;
    item.size = size;
    item.X_WG = X;
    item.rgba = rgba;
    item.cast_shadow = false;
    overlay_items.push_back(std::move(item));
  };
  // An arrow along z of X from its origin, of length `length`.
  auto arrow = [&push](const Isometry3d& X, double length, double radius, const Vector4d& rgba) {
    const double head = std::min(0.3 * length, 5.0 * radius);
    const Isometry3d shaft = X * Eigen::Translation3d(0, 0, 0.5 * (length - head));
    push(Shape::Cylinder, Vector3d(radius, radius, length - head), shaft, rgba);
    const Isometry3d tip = X * Eigen::Translation3d(0, 0, length - 0.5 * head);
    push(Shape::Cone, Vector3d(2.2 * radius, 2.2 * radius, head), tip, rgba);
  };
  for (const Axes& a : frame.axes) {
    const double r = 0.035 * a.length;
    for (int k = 0; k < 3; ++k) {
      Isometry3d X = a.X_WF;
      if (k == 0) X.rotate(Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()));
      if (k == 1) X.rotate(Eigen::AngleAxisd(-M_PI / 2, Vector3d::UnitX()));
      arrow(X, a.length, r, kAxisColor[k]);
    }
  }
  const double dot = 0.014 * view.radius;
  for (const Contact& c : frame.contacts) {
    Isometry3d X = Isometry3d::Identity();
    X.translation() = c.p_W;
    push(Shape::Sphere, Vector3d::Constant(dot), X, detail::kContactPoint);
    const double length = c.f_W.norm() * frame.contact_force_scale;
    if (length > 2 * dot) {
      X.linear() = detail::rotation_z_to(c.f_W);
      arrow(X, length, 0.5 * dot, detail::kContactForce);
    }
  }
}

void Renderer::Impl::draw_overlays(const Frame& frame) {
  build_overlays(frame);
  const bool any_lines = !frame.trails.empty();
  if (overlay_items.empty() && !any_lines) return;
  const float line_width = static_cast<float>(std::max(1.5, height / 270.0));
  auto draw_lines = [&](double alpha) {
    glUseProgram(line.id);
    uniform(line.view_proj, view.view_proj);
    glBindVertexArray(line_vao);
    glBindBuffer(GL_ARRAY_BUFFER, line_vbo);
    for (const Trail& t : frame.trails) {
      if (t.points.size() < 2) continue;
      line_points.clear();
      for (const Vector3d& p : t.points)
        line_points.insert(line_points.end(),
                           {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(line_points.size() * sizeof(float)), line_points.data(),
                   GL_STREAM_DRAW);
      glUniform4f(line.color, static_cast<float>(t.rgba[0]), static_cast<float>(t.rgba[1]),
                  static_cast<float>(t.rgba[2]), static_cast<float>(t.rgba[3] * alpha));
      glLineWidth(t.width_px > 0 ? static_cast<float>(t.width_px) : line_width);
      glDrawArrays(GL_LINE_STRIP, 0, static_cast<GLsizei>(t.points.size()));
    }
  };
  overlays_hidden.clear();
  for (const Item& item : overlay_items) overlays_hidden.push_back(&item);
  // First what is hidden behind the robot or under the ground, faintly (x-ray), then what is in
  // view.
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  glDepthFunc(GL_GREATER);
  draw_items(overlays_hidden, true, 0.3);
  if (any_lines) draw_lines(0.3);
  glDisable(GL_BLEND);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
  draw_items(overlays_hidden, false, 1.0);
  if (any_lines) {
    glEnable(GL_BLEND);
    draw_lines(1.0);
    glDisable(GL_BLEND);
  }
}

// FXAA from the picture texture into the resolve target, only over the part of the picture the
// items and overlays cover: the sky is smooth and the ground's grid is anti-aliased already, so
// the rest is copied as it is (on llvmpipe the pass costs as much as a third of a frame).
bool Renderer::Impl::screen_rect(const Eigen::AlignedBox3d& box, int margin, std::array<int, 4>& rect) const {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector4d h = view.view_proj * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)).homogeneous();
    if (!(h.w() > 1e-9)) {  // around or behind the camera: the whole picture
      rect = {0, 0, width, height};
      return true;
    }
    const double px = (0.5 * h.x() / h.w() + 0.5) * width, py = (0.5 * h.y() / h.w() + 0.5) * height;
    x0 = std::min(x0, px), x1 = std::max(x1, px), y0 = std::min(y0, py), y1 = std::max(y1, py);
  }
  auto clamp = [](double v, int hi) { return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(hi))); };
  rect = {clamp(std::floor(x0) - margin, width), clamp(std::floor(y0) - margin, height),
          clamp(std::ceil(x1) + margin, width), clamp(std::ceil(y1) + margin, height)};
  return rect[2] > rect[0] && rect[3] > rect[1];
}

void Renderer::Impl::post_pass(const Frame& frame) {
  if (!fxaa) return;
  // FXAA where something is drawn over the background (a few pixels around each item, overlay
  // and trail): the sky is smooth and the ground's grid anti-aliased in its own shader.
  constexpr int margin = 3;
  fxaa_rects.clear();
  std::array<int, 4> r;
  auto add = [&](const Eigen::AlignedBox3d& box) {
    if (!box.isEmpty() && screen_rect(box, margin, r)) fxaa_rects.push_back(r);
  };
  for (const Item& item : frame.items) add(detail::world_bounds(item));
  for (const Item& item : overlay_items) add(detail::world_bounds(item));
  for (const Trail& t : frame.trails) {
    Eigen::AlignedBox3d box;
    for (const Vector3d& p : t.points) box.extend(p);
    add(box);
  }
  merge_rects(fxaa_rects);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, scene_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo);
  glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  if (fxaa_rects.empty()) return;
  glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo);
  glViewport(0, 0, width, height);
  glEnable(GL_SCISSOR_TEST);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, scene_tex);
  glUseProgram(fxaa_program.id);
  glBindVertexArray(sky_vao);
  for (const std::array<int, 4>& rect : fxaa_rects) {
    glScissor(rect[0], rect[1], rect[2] - rect[0], rect[3] - rect[1]);
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  glActiveTexture(GL_TEXTURE0);
  glDisable(GL_SCISSOR_TEST);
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
}

void Renderer::Impl::draw_labels(const Frame& frame, const Camera& camera, Image& out) {
  if (frame.labels.empty()) return;
  const int scale = std::max(1, static_cast<int>(std::lround(height / 360.0)));
  const int pad = scale;
  const int box_h = detail::kGlyphHeight * scale + 2 * pad;
  std::vector<std::array<int, 4>> placed;  // x0, y0, x1, y1 of the boxes so far
  for (const Label& l : frame.labels) {
    const auto p = project(camera, width, height, l.p_W);
    if (!p || l.text.empty()) continue;
    const int px = static_cast<int>(std::lround(p->x())), py = static_cast<int>(std::lround(p->y()));
    const int box_w = static_cast<int>(l.text.size()) * (detail::kGlyphWidth + 1) * scale - scale + 2 * pad;
    int x0 = px + 3 * scale, y0 = py - box_h - 2 * scale;
    // Greedy layout: move down past every label already placed that it would overlap.
    for (int tries = 0; tries < 64; ++tries) {
      bool clash = false;
      for (const auto& r : placed)
        if (x0 < r[2] && x0 + box_w > r[0] && y0 < r[3] && y0 + box_h > r[1]) {
          y0 = r[3] + scale;
          clash = true;
        }
      if (!clash) break;
    }
    placed.push_back({x0, y0, x0 + box_w, y0 + box_h});
    // A small white dot marks the point itself.
    for (int dy = -scale; dy <= scale; ++dy)
      for (int dx = -scale; dx <= scale; ++dx) {
        const int xx = px + dx, yy = py + dy;
        if (xx < 0 || yy < 0 || xx >= out.width || yy >= out.height) continue;
        std::uint8_t* q = out.at(xx, yy);
        q[0] = q[1] = q[2] = 255;
      }
    draw_text(out, x0 + pad, y0 + pad, l.text, scale);
  }
}

void Renderer::Impl::render(const Frame& frame, const Camera& camera, Image& out) {
  make_current();
  stats = Stats{};
  setup_view(frame, camera);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, 0);
  shadow_pass(frame);

  glBindFramebuffer(GL_FRAMEBUFFER, target_fbo());
  glViewport(0, 0, width, height);
  glDepthMask(GL_TRUE);
  const bool cached_background = background_fbo != 0;
  if (cached_background) draw_background(frame);
  else glClear(GL_DEPTH_BUFFER_BIT);
  glViewport(0, 0, width, height);
  glBindTexture(GL_TEXTURE_2D, shadow_tex);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);

  // Opaque items near to far (hidden pixels are then not shaded), the ground and the sky behind
  // them, the overlays, and the transparent parts far to near without writing depth.
  order.clear();
  for (const Item& item : frame.items)
    order.emplace_back((detail::world_bounds(item).center() - camera.position).squaredNorm(), &item);
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  opaque.clear();
  for (const auto& [d, item] : order) opaque.push_back(item);
  draw_items(opaque, false, 1.0);
  if (cached_background) {
    draw_ground_shadows(frame);
  } else {
    draw_ground(frame, true);
    draw_sky();
  }
  draw_overlays(frame);
  std::reverse(opaque.begin(), opaque.end());
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  draw_items(opaque, true, 1.0);
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);

  post_pass(frame);
  read_image(out);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  draw_labels(frame, camera, out);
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
