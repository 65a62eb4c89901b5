#version 330 core
// Lit geometry: meshes and primitives. Positions and normals go to the world. Few outputs: with
// meshes of more triangles than pixels, llvmpipe spends its time per triangle and per output.
// Compiled twice: with VERTEX_COLOR for meshes whose colours vary per vertex, and without.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
#ifdef VERTEX_COLOR
layout(location = 2) in vec4 a_color;  // sRGB
out vec4 v_color;                      // linear
#endif

uniform mat4 u_model;
uniform mat3 u_normal_matrix;
uniform mat4 u_view_proj;
out vec3 v_world;
out vec3 v_normal;

void main() {
  vec4 world = u_model * vec4(a_position, 1.0);
  vec3 n = normalize(u_normal_matrix * a_normal);
  v_world = world.xyz;
  v_normal = n;
#ifdef VERTEX_COLOR
  v_color = vec4(a_color.rgb * a_color.rgb, a_color.a);
#endif
  gl_Position = u_view_proj * world;
}
