#version 330 core
// The ground: one large square in the plane z = height, around the scene.
layout(location = 0) in vec2 a_corner;  // -1..1
uniform vec3 u_center;        // world point at the middle of the square
uniform float u_half_size;
uniform mat4 u_view_proj;
uniform mat4 u_light_matrix;
uniform float u_normal_offset;
out vec3 v_world;
out vec3 v_light;
// Drawn twice into the same picture (the background, then its shadowed part): the same depth both
// times.
invariant gl_Position;
void main() {
  vec3 world = u_center + vec3(a_corner * u_half_size, 0.0);
  v_world = world;
  v_light = (u_light_matrix * vec4(world + vec3(0.0, 0.0, u_normal_offset), 1.0)).xyz;
  gl_Position = u_view_proj * vec4(world, 1.0);
}
