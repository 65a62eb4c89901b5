#version 330 core
// Fast approximate anti-aliasing (T. Lottes' FXAA, the fixed-cost variant: nine lookups, no
// search loop, which suits llvmpipe). The luma of the four diagonal neighbours gives the edge's
// direction; two and four taps along it are blended, the wider blend only where it stays within
// the local luma range.
in vec2 v_uv;
uniform sampler2D u_image;  // the rendered picture, gamma-encoded
uniform vec2 u_texel;       // 1 / size
out vec4 frag_color;

const float kEdgeMin = 1.0 / 24.0;   // contrast below which a pixel is left alone
const float kEdgeMax = 1.0 / 8.0;    // ... relative to the local brightness
const float kReduceMin = 1.0 / 128.0;
const float kReduceMul = 1.0 / 8.0;
const float kSpanMax = 8.0;
const vec3 kLuma = vec3(0.299, 0.587, 0.114);

void main() {
  // The neighbourhood by unfiltered fetches (llvmpipe's filtering is the costly part of a lookup).
  ivec2 c = ivec2(gl_FragCoord.xy);
  ivec2 last = textureSize(u_image, 0) - 1;
  vec3 m = texelFetch(u_image, c, 0).rgb;
  float lnw = dot(texelFetch(u_image, clamp(c + ivec2(-1, 1), ivec2(0), last), 0).rgb, kLuma);
  float lne = dot(texelFetch(u_image, clamp(c + ivec2(1, 1), ivec2(0), last), 0).rgb, kLuma);
  float lsw = dot(texelFetch(u_image, clamp(c + ivec2(-1, -1), ivec2(0), last), 0).rgb, kLuma);
  float lse = dot(texelFetch(u_image, clamp(c + ivec2(1, -1), ivec2(0), last), 0).rgb, kLuma);
  float lm = dot(m, kLuma);
  float lmin = min(lm, min(min(lnw, lne), min(lsw, lse)));
  float lmax = max(lm, max(max(lnw, lne), max(lsw, lse)));
  // Flat neighbourhoods (most of the sky and ground) have no edge to smooth.
  if (lmax - lmin < max(kEdgeMin, lmax * kEdgeMax)) {
    frag_color = vec4(m, 1.0);
    return;
  }
  vec2 dir = vec2(-((lnw + lne) - (lsw + lse)), (lnw + lsw) - (lne + lse));
  float reduce = max((lnw + lne + lsw + lse) * (0.25 * kReduceMul), kReduceMin);
  float rcp_min = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
  dir = clamp(dir * rcp_min, vec2(-kSpanMax), vec2(kSpanMax)) * u_texel;
  vec3 a = 0.5 * (textureLod(u_image, v_uv + dir * (1.0 / 3.0 - 0.5), 0.0).rgb +
                  textureLod(u_image, v_uv + dir * (2.0 / 3.0 - 0.5), 0.0).rgb);
  vec3 b = 0.5 * a + 0.25 * (textureLod(u_image, v_uv - 0.5 * dir, 0.0).rgb +
                             textureLod(u_image, v_uv + 0.5 * dir, 0.0).rgb);
  float lb = dot(b, kLuma);
  frag_color = vec4((lb < lmin || lb > lmax) ? a : b, 1.0);
}
