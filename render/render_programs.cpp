// The renderer's shader programs (render/shaders, embedded at build time) with their uniform
// locations, and the fixed geometry they draw: the ground's square, the sky's triangle, the lines'
// buffer refilled per frame.
#include <string>

#include "klimt/error.hpp"
#include "renderer_impl.hpp"

namespace klimt::render {

using namespace detail;

namespace {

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

}  // namespace

namespace detail {

void SceneProgram::init(bool vertex_color) {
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

void ShadowProgram::init() {
  id = link_program(shaders::shadow_vert, shaders::shadow_frag, "shadow");
  model = glGetUniformLocation(id, "u_model");
  light_view_proj = glGetUniformLocation(id, "u_light_view_proj");
}

void SkyProgram::init() {
  id = link_program(shaders::sky_vert, shaders::sky_frag, "sky");
  auto u = [this](const char* n) { return glGetUniformLocation(id, n); };
  inv_view_proj = u("u_inv_view_proj"), camera = u("u_camera"), horizon = u("u_horizon"), zenith = u("u_zenith");
  plain = u("u_plain");
}

void GroundProgram::init() {
  id = link_program(shaders::ground_vert, shaders::ground_frag, "ground");
  auto u = [this](const char* n) { return glGetUniformLocation(id, n); };
  center = u("u_center"), half_size = u("u_half_size"), view_proj = u("u_view_proj");
  light_matrix = u("u_light_matrix"), normal_offset = u("u_normal_offset"), spacing = u("u_spacing");
  base = u("u_base"), line = u("u_line"), horizon = u("u_horizon"), sun = u("u_sun");
  sky_ambient = u("u_sky_ambient"), shadows = u("u_shadows"), shadow_texel = u("u_shadow_texel");
  shadow_map = u("u_shadow_map");
}

void LineProgram::init() {
  id = link_program(shaders::line_vert, shaders::line_frag, "line");
  view_proj = glGetUniformLocation(id, "u_view_proj");
  color = glGetUniformLocation(id, "u_color");
}

void FxaaProgram::init() {
  id = link_program(shaders::post_vert, shaders::fxaa_frag, "fxaa");
  image = glGetUniformLocation(id, "u_image");
  texel = glGetUniformLocation(id, "u_texel");
}

}  // namespace detail

void Renderer::Impl::create_programs() {
  scene.init(false);
  scene_vc.init(true);
  shadow.init();
  sky.init();
  ground.init();
  line.init();
  fxaa_program.init();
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

}  // namespace klimt::render
