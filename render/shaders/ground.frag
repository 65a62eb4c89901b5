#version 330 core
// Ground with an anti-aliased grid (minor and major lines), the sun's shadow, and a fade into
// the horizon haze with distance.
in vec3 v_world;
in vec3 v_light;
uniform vec3 u_center;
uniform float u_half_size;
uniform float u_spacing;          // minor grid spacing, metres; major lines every 10
uniform vec3 u_base;              // linear ground colour
uniform vec3 u_line;              // linear line colour
uniform vec3 u_horizon;           // sRGB haze
uniform vec3 u_sun;               // linear, times the sun's elevation factor
uniform vec3 u_sky_ambient;
uniform float u_shadows;
uniform vec2 u_shadow_texel;
uniform sampler2DShadow u_shadow_map;
out vec4 frag_color;

float sun_visibility() {
  if (u_shadows < 0.5) return 1.0;
  vec3 p = v_light;
  if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0) return 1.0;
  p.z = min(p.z, 0.99999);
  // Two bilinear comparisons a texel apart diagonally: soft edges at the cost of two lookups.
  vec2 o = 0.5 * u_shadow_texel;
  return 0.5 * (texture(u_shadow_map, vec3(p.xy + vec2(-o.x, o.y), p.z)) +
                texture(u_shadow_map, vec3(p.xy + vec2(o.x, -o.y), p.z)));
}

// Coverage of grid lines of half-width `w` (in cells) around integer coordinates, anti-aliased by
// the screen-space derivative `d`; lines fade out where cells get smaller than a few pixels.
float grid(vec2 coord, vec2 d, float w) {
  vec2 g = abs(fract(coord + 0.5) - 0.5);
  vec2 a = 1.0 - smoothstep(vec2(w) - d, vec2(w) + d, g);
  float fade = 1.0 - smoothstep(0.15, 0.45, max(d.x, d.y));
  return max(a.x, a.y) * fade;
}

vec3 tone(vec3 x) {
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
  vec2 coord = v_world.xy / u_spacing;
  vec2 d = fwidth(coord);
  float minor = grid(coord, d, 0.012);
  float major = grid(coord * 0.1, d * 0.1, 0.004);
  vec3 albedo = mix(u_base, u_line, max(minor * 0.55, major * 0.9));
  vec3 color = albedo * (u_sky_ambient + u_sun * sun_visibility());
  float r = length(v_world.xy - u_center.xy) / u_half_size;
  float haze = smoothstep(0.35, 0.95, r);
  frag_color = vec4(mix(sqrt(tone(color)), u_horizon, haze), 1.0);
}
