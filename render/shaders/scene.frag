#version 330 core
// Blinn-Phong with one directional light (PCF shadows), a hemisphere ambient term and a filmic
// tone curve, in linear light (colours decoded and encoded with gamma 2).
in vec3 v_world;
in vec3 v_normal;
#ifdef VERTEX_COLOR
in vec4 v_color;
#endif

uniform vec4 u_color;             // linear rgb + alpha (times the vertex colour)
uniform float u_specular;
uniform float u_shininess;
uniform vec3 u_camera;
uniform vec3 u_to_light;          // unit, towards the sun
uniform vec3 u_sun;               // linear radiance of the sun
uniform vec3 u_sky_ambient;       // linear, from above
uniform vec3 u_ground_ambient;    // linear, from below
uniform float u_shadows;          // 1: sample the shadow map
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_light_matrix;      // world -> shadow map texture coordinates and depth
uniform float u_normal_offset;    // metres along the normal (normal-offset bias against acne)

out vec4 frag_color;

float sun_visibility(vec3 n, float ndl) {
  if (u_shadows < 0.5) return 1.0;
  // Normal offset against acne, larger where the light grazes the surface.
  vec3 p = (u_light_matrix * vec4(v_world + n * (u_normal_offset * (3.0 - 2.0 * ndl)), 1.0)).xyz;
  if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0) return 1.0;
  // Beyond the far end of the light's box (the ground far below): behind every caster.
  p.z = min(p.z, 0.99999);
  // One bilinear comparison (a 2x2 percentage-closer filter): the robot's tiny triangles shade
  // each pixel many times over in llvmpipe, so the cheap lookup is what pays.
  return texture(u_shadow_map, p);
}

vec3 tone(vec3 x) {
  // Narkowicz's fit of the ACES filmic curve.
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
#ifdef VERTEX_COLOR
  vec4 base = v_color * u_color;
#else
  vec4 base = u_color;
#endif
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  vec3 v = normalize(u_camera - v_world);
  float ndl = dot(n, u_to_light);
  // Where the light grazes the surface the shadow map cannot resolve it (saw-tooth edges): there
  // the cosine term alone darkens it, the map's shadow fades in above a grazing angle.
  float lit = ndl > 0.0 ? ndl * mix(1.0, sun_visibility(n, ndl), smoothstep(0.0, 0.3, ndl)) : 0.0;
  vec3 h = normalize(u_to_light + v);
  float spec = lit > 0.0 ? u_specular * pow(max(dot(n, h), 0.0), u_shininess) * min(1.0, 4.0 * lit) : 0.0;
  vec3 ambient = mix(u_ground_ambient, u_sky_ambient, 0.5 + 0.5 * n.z);
  // A touch of rim light keeps dark parts readable against a dark background.
  float f = 1.0 - max(dot(n, v), 0.0);
  vec3 color = base.rgb * (ambient + u_sun * lit) + u_sun * spec + (0.12 * f * f * f) * u_sky_ambient;
  frag_color = vec4(sqrt(tone(color)), base.a);
}
