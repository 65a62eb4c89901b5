#version 330 core
// A sky gradient by the view ray's elevation: horizon haze to a blue zenith; below the horizon
// the haze colour, which the ground fades into.
in vec2 v_ndc;
uniform mat4 u_inv_view_proj;
uniform vec3 u_camera;
uniform vec3 u_horizon;  // sRGB
uniform vec3 u_zenith;   // sRGB
uniform float u_plain;   // 1: the horizon colour everywhere
out vec4 frag_color;
void main() {
  vec4 p = u_inv_view_proj * vec4(v_ndc, 1.0, 1.0);
  vec3 dir = normalize(p.xyz / p.w - u_camera);
  float t = clamp(dir.z, 0.0, 1.0);
  vec3 c = mix(u_horizon, u_zenith, pow(t, 0.55) * (1.0 - u_plain));
  frag_color = vec4(c, 1.0);
}
