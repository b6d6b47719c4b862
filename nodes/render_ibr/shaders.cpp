// GLSL of the IBR renderers. Projection convention (as the synthetic scene
// renderer): image row v goes to window row v, so readback needs no flip;
// reversed Z (window depth = near / z, glClipControl 0..1, GREATER test,
// clear 0) keeps depth precise with no far plane, and GL clips w = z <= near.
#include "shaders.h"

namespace ibrflow::render_ibr::shaders {

const char* const kVersion = "#version 450 core\n";

// Novel camera: pinhole intrinsics, image size, near plane, and its frame.
const char* const kCamera = R"(
uniform vec4 u_intrinsics;  // fx, fy, cx, cy in pixels
uniform vec2 u_size;        // width, height in pixels
uniform float u_near;
uniform mat3 u_cam_to_world;
uniform vec3 u_eye;

vec4 clip_of(vec3 xc) {
  vec2 k = 2.0 * u_intrinsics.xy / u_size;
  vec2 o = 2.0 * u_intrinsics.zw / u_size - 1.0;
  return vec4(k.x * xc.x + o.x * xc.z, k.y * xc.y + o.y * xc.z, u_near, xc.z);
}
// World point seen at window position px at camera depth z.
vec3 world_point(vec2 px, float z) {
  vec3 xc = vec3((px - u_intrinsics.zw) / u_intrinsics.xy * z, z);
  return u_cam_to_world * xc + u_eye;
}
// SIBR ulr_v3: angle between the source and novel rays plus 0.1 x the
// relative resolution loss of the source; clamped so no penalty is 0.
float ulr_penalty(vec3 p, vec3 source_centre) {
  vec3 v1 = p - source_centre, v2 = p - u_eye;
  float l1 = length(v1), l2 = length(v2);
  float c = (l1 > 1e-20 && l2 > 1e-20) ? clamp(dot(v1, v2) / (l1 * l2), -1.0, 1.0) : 1.0;
  float res = l1 > 1e-20 ? (l1 - l2) / l1 : 0.0;
  return max(1e-4, acos(c)) + 0.1 * max(1e-4, res);
}
)";

// Superpixel patches: target camera-space point and homogeneous source pixel
// per vertex; both are affine on the patch, so perspective-correct
// interpolation gives the exact camera Z and source pixel of each fragment.
const char* const kLayerVertex = R"(
layout(location = 0) in vec3 a_target;
layout(location = 1) in vec3 a_source;
layout(location = 2) in float a_weight;
layout(location = 3) in int a_superpixel;
layout(location = 4) in int a_method;
out vec3 v_source;
out float v_z;
flat out float v_weight;
flat out int v_superpixel;
flat out int v_method;
void main() {
  v_method = a_method;
  v_source = a_source;
  v_z = a_target.z;
  v_weight = a_weight;
  v_superpixel = a_superpixel;
  gl_Position = clip_of(a_target);
}
)";

// Masks by the source superpixel id: the superpixel itself at full weight,
// the ring within u_expand px of it (crack filling) at a much smaller weight
// and pushed back so a neighbour's own pixels win the depth test.
const char* const kLayerFragment = R"(
uniform sampler2DArray u_images;   // linear colour (sRGB decoded)
uniform isampler2DArray u_ids;     // r: the pixel's superpixel; gba: up to 3 others within u_expand px (-1 pads)
uniform int u_view;                // layer of the source view in both arrays
uniform vec2 u_source_size;
uniform float u_expand;            // px
uniform float u_ring_weight;
uniform float u_ring_push;
uniform int u_overlay;             // 1: tint by the warp method (Fig. 3.9 colours)
uniform vec3 u_method_colour[3];   // linear RGB of FPLAN, PLAN, SWARP
in vec3 v_source;
in float v_z;
flat in float v_weight;
flat in int v_superpixel;
flat in int v_method;
layout(location = 0) out vec4 o_colour;  // rgb linear, a = weight
layout(location = 1) out float o_depth;  // novel camera Z

void main() {
  float h = v_source.z;
  vec2 uv = v_source.xy / (abs(h) > 1e-30 ? h : 1e-30);
  // Derivatives before any discard (they are undefined in divergent flow).
  vec2 tc = uv / u_source_size;
  vec2 gx = dFdx(tc), gy = dFdy(tc);
  if (h <= 0.0 || any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, u_source_size)))
    discard;
  ivec2 px = ivec2(floor(uv));
  float w = v_weight;
  float push = 1.0;
  ivec4 ids = texelFetch(u_ids, ivec3(px, u_view), 0);
  if (ids.r != v_superpixel) {
    if (u_expand <= 0.0 || !any(equal(ids.gba, ivec3(v_superpixel)))) discard;
    w *= u_ring_weight;
    push = 1.0 + u_ring_push;
  }
  vec3 rgb = textureGrad(u_images, vec3(tc, float(u_view)), gx, gy).rgb;
  if (u_overlay != 0) rgb = mix(rgb, u_method_colour[clamp(v_method, 0, 2)], 0.6);
  o_colour = vec4(rgb, w);
  o_depth = v_z * push;
  gl_FragDepth = gl_FragCoord.z / push;
}
)";

const char* const kFullscreenVertex = R"(
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

// Per pixel over the view layers: a soft z-test against the front, the
// nearest of the layers whose weight is at least u_trust x the pixel's
// largest; then ULR best-k angle weights (1 - p / p_k, p_k the worst of the
// chosen views at the front) times each layer's own weight.
const char* const kBlendFragment = R"(
uniform sampler2DArray u_colour;
uniform sampler2DArray u_depth;
uniform int u_layers;        // <= LAYERS, the compile-time count (loops unroll)
uniform vec3 u_centre[16];
uniform float u_epsilon;
uniform float u_trust;       // front_trust
layout(location = 0) out vec4 o_colour;  // rgb linear, a = coverage
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 c[LAYERS];
  float z[LAYERS];
  float zmin = 3.0e38;
  float amax = 0.0;
  for (int l = 0; l < LAYERS; ++l) {
    c[l] = l < u_layers ? texelFetch(u_colour, ivec3(px, l), 0) : vec4(0.0);
    z[l] = texelFetch(u_depth, ivec3(px, l), 0).r;
    if (z[l] > 0.0) amax = max(amax, c[l].a);
  }
  for (int l = 0; l < LAYERS; ++l)
    if (c[l].a > 0.0 && c[l].a >= u_trust * amax && z[l] > 0.0) zmin = min(zmin, z[l]);
  if (zmin >= 3.0e38) { o_colour = vec4(0.0); return; }
  vec3 front = world_point(gl_FragCoord.xy, zmin);
  float worst = 0.0;
  for (int l = 0; l < LAYERS; ++l)
    if (l < u_layers) worst = max(worst, ulr_penalty(front, u_centre[l]));
  float thresh = worst * 1.0000001;
  vec3 sum = vec3(0.0);
  float wsum = 0.0;
  for (int l = 0; l < LAYERS; ++l) {
    if (!(c[l].a > 0.0 && z[l] > 0.0 && z[l] <= zmin * (1.0 + u_epsilon))) continue;
    float pen = ulr_penalty(world_point(gl_FragCoord.xy, z[l]), u_centre[l]);
    // The worst view keeps a trace of weight (as SIBR), so a pixel only it
    // covers still gets its colour instead of 0 / 0.
    float w = max(1e-6, 1.0 - pen / thresh) * c[l].a;
    sum += w * c[l].rgb;
    wsum += w;
  }
  o_colour = wsum > 0.0 ? vec4(sum / wsum, 1.0) : vec4(0.0);
}
)";

const char* const kResolveFragment = R"(
uniform sampler2D u_source;
layout(location = 0) out vec4 o_colour;
vec3 srgb_encode(vec3 c) {
  c = clamp(c, 0.0, 1.0);
  return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}
void main() {
  vec4 v = texelFetch(u_source, ivec2(gl_FragCoord.xy), 0);
  o_colour = vec4(srgb_encode(v.rgb), v.a > 0.5 ? 1.0 : 0.0);
}
)";

// Hole filling. Restriction: 2x2 mean of the constrained fine texels.
const char* const kRestrictFragment = R"(
uniform sampler2D u_fine;
layout(location = 0) out vec4 o_colour;
void main() {
  ivec2 c = ivec2(gl_FragCoord.xy);
  ivec2 hi = textureSize(u_fine, 0) - 1;
  vec3 s = vec3(0.0);
  float n = 0.0;
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      vec4 v = texelFetch(u_fine, min(2 * c + ivec2(dx, dy), hi), 0);
      if (v.a > 0.5) { s += v.rgb; n += 1.0; }
    }
  o_colour = n > 0.0 ? vec4(s / n, 1.0) : vec4(0.0);
}
)";

// Prolongation: constrained texels keep their value, the others start from
// the bilinearly upsampled coarser solution.
const char* const kInterpFragment = R"(
uniform sampler2D u_constraint;
uniform sampler2D u_coarse;
layout(location = 0) out vec4 o_colour;
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 c = texelFetch(u_constraint, px, 0);
  if (c.a > 0.5) { o_colour = vec4(c.rgb, 1.0); return; }
  vec2 uv = (vec2(px) + 0.5) * 0.5 / vec2(textureSize(u_coarse, 0));
  o_colour = vec4(texture(u_coarse, uv).rgb, 0.0);
}
)";

// One Jacobi sweep of the Laplace equation on the unconstrained texels.
const char* const kJacobiFragment = R"(
uniform sampler2D u_constraint;
uniform sampler2D u_solution;
layout(location = 0) out vec4 o_colour;
void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec4 c = texelFetch(u_constraint, px, 0);
  if (c.a > 0.5) { o_colour = vec4(c.rgb, 1.0); return; }
  ivec2 hi = textureSize(u_solution, 0) - 1;
  vec3 s = texelFetch(u_solution, clamp(px + ivec2(1, 0), ivec2(0), hi), 0).rgb +
           texelFetch(u_solution, clamp(px - ivec2(1, 0), ivec2(0), hi), 0).rgb +
           texelFetch(u_solution, clamp(px + ivec2(0, 1), ivec2(0), hi), 0).rgb +
           texelFetch(u_solution, clamp(px - ivec2(0, 1), ivec2(0), hi), 0).rgb;
  o_colour = vec4(0.25 * s, 0.0);
}
)";

// ULR proxy: the mesh's camera Z in some camera (novel or source).
const char* const kMeshVertex = R"(
uniform mat4 u_world_to_cam;
layout(location = 0) in vec3 a_position;
out float v_z;
void main() {
  vec3 xc = (u_world_to_cam * vec4(a_position, 1.0)).xyz;
  v_z = xc.z;
  gl_Position = clip_of(xc);
}
)";

const char* const kMeshFragment = R"(
in float v_z;
layout(location = 0) out vec4 o_colour;
layout(location = 1) out float o_depth;
void main() {
  o_colour = vec4(0.0, 0.0, 0.0, 1.0);
  o_depth = v_z;
}
)";

// ULR per pixel (SIBR ulr_v3): the proxy point projected into every source
// view, kept when in its image and in front of, and agreeing with, that
// view's own depth; best-k penalties, weights 1 - p / p_k.
const char* const kUlrFragment = R"(
struct UlrCamera {
  mat4 world_to_cam;
  vec4 intrinsics;  // fx, fy, cx, cy
  vec4 centre;      // xyz
};
layout(std430, binding = 0) readonly buffer Cameras { UlrCamera cams[]; };
uniform int u_cameras;
uniform int u_k;
uniform sampler2D u_proxy;               // novel camera Z, 0 none
uniform sampler2DArray u_images;
uniform sampler2DArray u_source_depth;   // each source's own proxy Z, 0 none
uniform vec2 u_source_size;
uniform float u_epsilon;
layout(location = 0) out vec4 o_colour;
void main() {
  float z = texelFetch(u_proxy, ivec2(gl_FragCoord.xy), 0).r;
  if (!(z > 0.0)) { o_colour = vec4(0.0); return; }
  vec3 p = world_point(gl_FragCoord.xy, z);
  float bp[8];
  vec3 bt[8];
  int found = 0;
  for (int m = 0; m < 8; ++m) { bp[m] = 3.0e38; bt[m] = vec3(0.0); }
  for (int i = 0; i < u_cameras; ++i) {
    vec3 xc = (cams[i].world_to_cam * vec4(p, 1.0)).xyz;
    if (!(xc.z > 0.0)) continue;
    vec2 uv = cams[i].intrinsics.xy * xc.xy / xc.z + cams[i].intrinsics.zw;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, u_source_size))) continue;
    float d = texelFetch(u_source_depth, ivec3(ivec2(floor(uv)), i), 0).r;
    if (!(d > 0.0) || abs(d - xc.z) > u_epsilon * xc.z) continue;
    float pen = ulr_penalty(p, cams[i].centre.xyz);
    if (found == u_k && pen >= bp[u_k - 1]) continue;
    int m = min(found, u_k - 1);
    while (m > 0 && bp[m - 1] > pen) { bp[m] = bp[m - 1]; bt[m] = bt[m - 1]; --m; }
    bp[m] = pen;
    bt[m] = vec3(uv / u_source_size, float(i));
    found = min(found + 1, u_k);
  }
  if (found == 0) { o_colour = vec4(0.0); return; }
  float thresh = bp[found - 1] * 1.0000001;
  vec3 sum = vec3(0.0);
  float wsum = 0.0;
  for (int m = 0; m < found; ++m) {
    float w = max(1e-6, 1.0 - bp[m] / thresh);
    sum += w * textureLod(u_images, bt[m], 0.0).rgb;
    wsum += w;
  }
  o_colour = vec4(sum / wsum, 1.0);
}
)";

}  // namespace ibrflow::render_ibr::shaders
