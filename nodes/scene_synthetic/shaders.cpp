// GLSL of the synthetic renderer. Every shaded value is a function of the
// surface point, its normal and the view direction only, so diffuse surfaces
// look identical from every view (photo-consistent, as MVS assumes) and paint
// and glass do not (their reflections and flakes move with the viewer).
#include "shaders.h"

namespace ibrflow::scene_synthetic::shaders {

// Shared by both programs: camera uniforms, hashing, noise, the environment
// (sky, distant skyline and ground seen at infinity) and sRGB encoding.
const char* const kCommon = R"(#version 450 core
uniform vec4 u_intrinsics;  // fx, fy, cx, cy in pixels
uniform vec2 u_size;        // width, height in pixels
uniform mat3 u_cam_to_world;
uniform uint u_env_seed;

uint hash_u(uint x) {
  x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
  return x;
}
float hash2(ivec2 p, uint s) {
  return float(hash_u(uint(p.x) * 73856093u ^ hash_u(uint(p.y) + s))) * (1.0 / 4294967296.0);
}
float vnoise(vec2 p, uint s) {
  vec2 i = floor(p), f = fract(p);
  f = f * f * (3.0 - 2.0 * f);
  ivec2 q = ivec2(i);
  return mix(mix(hash2(q, s), hash2(q + ivec2(1, 0), s), f.x),
             mix(hash2(q + ivec2(0, 1), s), hash2(q + ivec2(1, 1), s), f.x), f.y);
}
float fbm(vec2 p, uint s) {
  float sum = 0.0, amp = 0.5;
  for (int o = 0; o < 4; ++o) { sum += amp * vnoise(p, s + uint(o)); p *= 2.03; amp *= 0.5; }
  return sum / 0.9375;
}

// What a mirror reflects in direction d (world, Z up): a street-level
// ground below the horizon, a skyline of distant buildings with windows,
// sky with clouds above.
vec3 environment(vec3 d) {
  d = normalize(d);
  if (d.z < 0.0) {
    vec2 g = d.xy / max(-d.z, 0.03) * 1.6;  // ground 1.6 m below the eye
    float n = fbm(g * 1.7, u_env_seed + 11u);
    vec3 ground = vec3(0.07, 0.07, 0.075) * (0.5 + n) ;
    return mix(vec3(0.3, 0.31, 0.33), ground, min(1.0, -d.z * 12.0));
  }
  float el = asin(clamp(d.z, 0.0, 1.0));
  float a = (atan(d.y, d.x) / 6.2831853 + 0.5) * 48.0;
  int col = int(floor(a));
  float top = 0.04 + 0.26 * hash2(ivec2(col, 1), u_env_seed);
  if (el < top) {
    float tone = 0.12 + 0.3 * hash2(ivec2(col, 2), u_env_seed);
    vec3 wall = vec3(tone, tone * 0.95, tone * 0.9);
    // Window grids of a pitch that differs building to building, so that
    // reflections have no period for matching to lock onto.
    float cols = 4.0 + 6.0 * hash2(ivec2(col, 4), u_env_seed);
    float rows = 60.0 + 60.0 * hash2(ivec2(col, 5), u_env_seed);
    bool window = fract(a * cols) > 0.45 && fract(el * rows) > 0.5;
    float lit = hash2(ivec2(int(floor(a * cols)), int(floor(el * rows))), u_env_seed + 3u);
    return window ? vec3(0.05, 0.06, 0.08) + vec3(0.5, 0.45, 0.3) * step(0.75, lit) : wall;
  }
  vec3 sky = mix(vec3(0.72, 0.76, 0.82), vec3(0.22, 0.38, 0.72), pow(el / 1.5708, 0.6));
  float c = fbm(vec2(a * 0.25, el * 9.0), u_env_seed + 7u);
  return mix(sky, vec3(0.93, 0.93, 0.95), smoothstep(0.45, 0.75, c));
}

vec3 srgb_encode(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}
)";

// Pinhole projection written straight into clip space. Image row v goes to
// window row v (GL's y up is ignored), so glReadPixels returns rows top
// first; reversed Z (depth = near / z) with glClipControl(0..1) keeps depth
// precise at any distance. v_z is affine in the vertex position, so its
// perspective-correct interpolation is the exact camera Z at the pixel.
const char* const kSceneVertex = R"(
uniform mat4 u_world_to_cam;
uniform float u_near;
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec3 a_colour;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_colour;
out float v_z;
void main() {
  vec3 xc = (u_world_to_cam * vec4(a_position, 1.0)).xyz;
  v_world = a_position;
  v_normal = a_normal;
  v_uv = a_uv;
  v_colour = a_colour;
  v_z = xc.z;
  vec2 k = 2.0 * u_intrinsics.xy / u_size;
  vec2 o = 2.0 * u_intrinsics.zw / u_size - 1.0;
  gl_Position = vec4(k.x * xc.x + o.x * xc.z, k.y * xc.y + o.y * xc.z, u_near, xc.z);
}
)";

const char* const kSceneFragment = R"(
uniform sampler2D u_texture;
uniform int u_shading;  // 0 diffuse, 1 paint, 2 glass (Shading)
uniform uint u_material;  // material id | instance << 8
uniform vec3 u_eye;
uniform vec3 u_sun_dir;
uniform vec3 u_sun;
uniform vec3 u_sky;
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_colour;
in float v_z;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out float o_depth;
layout(location = 2) out vec4 o_normal;
layout(location = 3) out uint o_material;

void main() {
  vec3 v = normalize(u_eye - v_world);
  vec3 n = normalize(v_normal);
  if (dot(n, v) < 0.0) n = -n;  // two-sided: the side the camera sees
  vec4 texel = texture(u_texture, v_uv);
  // Alpha-tested: a cut-out texel (a billboard's background) is no surface,
  // in the image, the depth, the normals and the materials alike.
  if (texel.a < 0.5) discard;
  vec3 albedo = texel.rgb * v_colour;
  float ndl = max(dot(n, u_sun_dir), 0.0);
  vec3 ambient = u_sky * (0.75 + 0.25 * n.z);
  vec3 c;
  if (u_shading == 0) {
    c = albedo * (ambient + u_sun * ndl);
  } else {
    float ndv = max(dot(n, v), 0.0);
    float fresnel = 0.04 + 0.96 * pow(1.0 - ndv, 5.0);
    vec3 r = reflect(-v, n);
    vec3 env = environment(r);
    float highlight = pow(max(dot(r, u_sun_dir), 0.0), 300.0) * 4.0;
    if (u_shading == 1) {
      // Metal flakes: 4 mm cells, a third of them tiny mirrors with their
      // own tilt, glinting when the sun reflects towards the viewer.
      ivec3 cell = ivec3(floor(v_world * 250.0));
      uint h = hash_u(uint(cell.x) * 73856093u ^ uint(cell.y) * 19349663u ^ uint(cell.z) * 83492791u);
      vec3 tilt = vec3(float(h & 255u), float((h >> 8) & 255u), float((h >> 16) & 255u)) / 255.0 - 0.5;
      vec3 fn = normalize(n + 0.5 * tilt);
      float glint = float((h >> 24) < 85u) * pow(max(dot(reflect(-u_sun_dir, fn), v), 0.0), 30.0);
      float coat = mix(0.35, 1.0, fresnel);
      c = 0.75 * albedo * (ambient + u_sun * ndl) + coat * env * mix(vec3(1.0), 2.0 * albedo + 0.3, 0.35) +
          u_sun * (0.3 * glint + highlight);
    } else {
      c = albedo * (ambient + u_sun * ndl) + fresnel * env + u_sun * highlight * 0.5;
    }
  }
  o_colour = vec4(srgb_encode(c), 1.0);
  o_depth = v_z;
  o_normal = vec4(n, 0.0);
  o_material = u_material;
}
)";

// Background: one triangle over the whole image, the environment seen along
// each pixel's ray; no surface (depth, normal and material 0).
const char* const kSkyVertex = R"(
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

const char* const kSkyFragment = R"(
layout(location = 0) out vec4 o_colour;
layout(location = 1) out float o_depth;
layout(location = 2) out vec4 o_normal;
layout(location = 3) out uint o_material;
void main() {
  vec2 px = gl_FragCoord.xy;  // window row = image row (see the scene vertex shader)
  vec3 ray = vec3((px - u_intrinsics.zw) / u_intrinsics.xy, 1.0);
  o_colour = vec4(srgb_encode(environment(u_cam_to_world * ray)), 1.0);
  o_depth = 0.0;
  o_normal = vec4(0.0);
  o_material = 0u;
}
)";

}  // namespace ibrflow::scene_synthetic::shaders
