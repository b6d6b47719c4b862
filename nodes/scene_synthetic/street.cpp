// Geometry and camera path of the procedural street (layout in street.h).
#include "ibrflow/scene_synthetic/street.h"

#include "ibrflow/node.h"
#include "ibrflow/scene_synthetic/rng.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ibrflow::scene_synthetic {
namespace {

using Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;
// At most this many pixels over all views: every view keeps RGB, depth,
// normals and material (~20 bytes a pixel) in memory for the MVS simulation.
constexpr long long kMaxTotalPixels = 64'000'000;

std::array<float, 3> f3(const Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

// Appends geometry to one part; flat-shaded faces get their own vertices.
struct Builder {
  MeshPart& part;
  std::array<float, 3> colour{1, 1, 1};

  std::uint32_t vertex(const Vector3d& p, const Vector3d& n, double u, double v) {
    part.vertices.push_back({f3(p), f3(n.normalized()), {static_cast<float>(u), static_cast<float>(v)}, colour});
    return static_cast<std::uint32_t>(part.vertices.size() - 1);
  }
  void tri(std::uint32_t a, std::uint32_t b, std::uint32_t c) { part.indices.insert(part.indices.end(), {a, b, c}); }
  // A planar polygon (convex, in order) as a fan, uv from `uv_of`.
  template <class Uv>
  void polygon(const std::vector<Vector3d>& pts, Uv&& uv_of) {
    const Vector3d n = (pts[1] - pts[0]).cross(pts[2] - pts[0]);
    const auto first = static_cast<std::uint32_t>(part.vertices.size());
    for (const auto& p : pts) {
      const auto [u, v] = uv_of(p);
      vertex(p, n, u, v);
    }
    for (std::uint32_t i = 1; i + 1 < pts.size(); ++i) tri(first, first + i, first + i + 1);
  }
  void polygon(const std::vector<Vector3d>& pts) {
    polygon(pts, [](const Vector3d& p) { return std::pair{p.x(), p.z()}; });
  }
  // Quad with uv (0,0) (1,0) (1,1) (0,1) at a, b, c, d.
  void quad(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d, double u1 = 1, double v1 = 1) {
    const Vector3d n = (b - a).cross(d - a);
    const auto i = vertex(a, n, 0, 0), j = vertex(b, n, u1, 0), k = vertex(c, n, u1, v1), l = vertex(d, n, 0, v1);
    tri(i, j, k);
    tri(i, k, l);
  }
  // Extrudes the closed polygon `section` (in the plane spanned by e1, e2)
  // along `axis` from 0 to `length`: sides and both caps.
  void prism(const Vector3d& origin, const Vector3d& e1, const Vector3d& e2, const Vector3d& axis, double length,
             const std::vector<std::array<double, 2>>& section) {
    std::vector<Vector3d> a, b;
    for (const auto& s : section) {
      a.push_back(origin + s[0] * e1 + s[1] * e2);
      b.push_back(a.back() + length * axis);
    }
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::size_t j = (i + 1) % a.size();
      quad(a[i], a[j], b[j], b[i]);
    }
    polygon(a);
    polygon(std::vector<Vector3d>(b.rbegin(), b.rend()));
  }
  // Cylinder around `axis` from `base`, smooth normals; u runs once around.
  void cylinder(const Vector3d& base, const Vector3d& axis, double radius, double height, int segments, bool caps) {
    const Vector3d a = axis.normalized();
    const Vector3d e1 = (std::abs(a.z()) < 0.9 ? a.cross(Vector3d::UnitZ()) : a.cross(Vector3d::UnitX())).normalized();
    const Vector3d e2 = a.cross(e1);
    const auto first = static_cast<std::uint32_t>(part.vertices.size());
    for (int s = 0; s <= segments; ++s) {
      const double t = 2 * kPi * s / segments;
      const Vector3d n = std::cos(t) * e1 + std::sin(t) * e2;
      vertex(base + radius * n, n, static_cast<double>(s) / segments, 0);
      vertex(base + radius * n + height * a, n, static_cast<double>(s) / segments, 1);
    }
    for (std::uint32_t s = 0; s < static_cast<std::uint32_t>(segments); ++s) {
      const std::uint32_t i = first + 2 * s;
      tri(i, i + 2, i + 3);
      tri(i, i + 3, i + 1);
    }
    if (!caps) return;
    for (int end = 0; end < 2; ++end) {
      std::vector<Vector3d> ring;
      for (int s = 0; s < segments; ++s) {
        const double t = 2 * kPi * s / segments * (end ? 1 : -1);
        ring.push_back(base + end * height * a + radius * (std::cos(t) * e1 + std::sin(t) * e2));
      }
      polygon(ring, [](const Vector3d&) { return std::pair{0.5, 0.5}; });
    }
  }
};

MeshPart& add_part(SceneModel& m, std::string name, std::uint8_t material, Shading shading, int texture = -1) {
  MeshPart p;
  p.name = std::move(name);
  p.material = material;
  p.shading = shading;
  p.texture = texture;
  m.parts.push_back(std::move(p));
  return m.parts.back();
}

int add_texture(SceneModel& m, Texture t) {
  m.textures.push_back(std::move(t));
  return static_cast<int>(m.textures.size() - 1);
}

int texel(double metres, int per_metre) {
  return std::clamp(static_cast<int>(std::lround(metres * per_metre)), 16, 8192);
}

void add_ground(SceneModel& m, std::uint32_t seed, int scale) {
  // Near the cameras the ground is seen closer than the facades: twice the
  // texel density.
  constexpr double road_m = 4, pave_m = 2, curb = 0.12;
  const int road = add_texture(m, road_texture(seed, texel(road_m, 2 * scale), road_m));
  const int pave = add_texture(m, pavement_texture(seed, texel(pave_m, 2 * scale), pave_m));
  Builder r{add_part(m, "road", kGround, Shading::kDiffuse, road)};
  auto road_uv = [&](const Vector3d& p) { return std::pair{p.x() / road_m, p.y() / road_m}; };
  r.polygon({{-40, -20, 0}, {40, -20, 0}, {40, 7, 0}, {-40, 7, 0}}, road_uv);
  r.polygon({{3, 7, 0}, {40, 7, 0}, {40, 9.5, 0}, {3, 9.5, 0}}, road_uv);
  Builder p{add_part(m, "pavement", kGround, Shading::kDiffuse, pave)};
  auto pave_uv = [&](const Vector3d& q) { return std::pair{q.x() / pave_m, q.y() / pave_m}; };
  p.polygon({{-40, 7, curb}, {3, 7, curb}, {3, 9.5, curb}, {-40, 9.5, curb}}, pave_uv);
  p.colour = {0.8f, 0.8f, 0.78f};  // curb stones, a little lighter
  p.polygon({{-40, 7, 0}, {3, 7, 0}, {3, 7, curb}, {-40, 7, curb}}, [&](const Vector3d& q) {
    return std::pair{q.x() / pave_m, q.z() / pave_m};
  });
}

void add_facades(SceneModel& m, std::uint32_t seed, int scale) {
  const int brick = add_texture(m, brick_facade_texture(seed, texel(19, scale), texel(11, scale), 19, 11));
  Builder a{add_part(m, "facade_brick", kFacade, Shading::kDiffuse, brick)};
  a.quad({-16, 9, 0}, {3, 9, 0}, {3, 9, 11}, {-16, 9, 11});
  const Vector3d b0{3, 9, 0}, b1{14, 3.5, 0};
  const double len = (b1 - b0).norm();
  const int stone = add_texture(m, stone_facade_texture(seed, texel(len, scale), texel(8, scale), len, 8));
  Builder b{add_part(m, "facade_stone", kFacade, Shading::kDiffuse, stone)};
  b.quad(b0, b1, b1 + Vector3d(0, 0, 8), b0 + Vector3d(0, 0, 8));
}

void add_pillar(SceneModel& m, std::uint32_t seed, int scale) {
  constexpr double height = 6.5, radius = 0.35;
  // The texture spans 2 m and wraps once around the 2.2 m circumference.
  const int tex = add_texture(m, pillar_texture(seed, texel(2, 2 * scale), texel(height, scale), 2, height));
  Builder p{add_part(m, "pillar", kPillar, Shading::kDiffuse, tex)};
  const Vector3d base{-2.6, 7.6, 0.12};
  p.cylinder(base, Vector3d::UnitZ(), radius, height - base.z(), 48, true);
  // Square abacus on top, plain stone.
  Builder cap{add_part(m, "pillar_cap", kPillar, Shading::kDiffuse)};
  cap.colour = {0.55f, 0.53f, 0.49f};
  cap.prism(base + Vector3d(-0.45, -0.45, height - base.z()), Vector3d::UnitX(), Vector3d::UnitY(), Vector3d::UnitZ(),
            0.25, {{0, 0}, {0.9, 0}, {0.9, 0.9}, {0, 0.9}});
}

void add_car(SceneModel& m, Rng& rng) {
  static const std::array<std::array<float, 3>, 4> paints{
      {{0.42f, 0.02f, 0.02f}, {0.02f, 0.07f, 0.32f}, {0.35f, 0.36f, 0.38f}, {0.05f, 0.18f, 0.08f}}};
  const Vector3d c{0.6, 4.4, 0};
  Builder body{add_part(m, "car_body", kCarPaint, Shading::kPaint)};
  body.colour = paints[rng.index(4)];
  // Side profile with bevelled top edges, extruded along the car.
  body.prism(c + Vector3d(-2.1, 0, 0), Vector3d::UnitY(), Vector3d::UnitZ(), Vector3d::UnitX(), 4.2,
             {{-0.9, 0.25}, {-0.9, 0.88}, {-0.78, 1.0}, {0.78, 1.0}, {0.9, 0.88}, {0.9, 0.25}});
  // Cabin: roof in paint, the four sloped sides are glass.
  auto at = [&](double x, double y, double z) -> Vector3d { return c + Vector3d(x, y, z); };
  const Vector3d b00 = at(-1.25, -0.8, 1.0), b10 = at(1.05, -0.8, 1.0), b11 = at(1.05, 0.8, 1.0),
                 b01 = at(-1.25, 0.8, 1.0);
  const Vector3d t00 = at(-0.8, -0.66, 1.5), t10 = at(0.5, -0.66, 1.5), t11 = at(0.5, 0.66, 1.5),
                 t01 = at(-0.8, 0.66, 1.5);
  body.quad(t00, t10, t11, t01);
  Builder glass{add_part(m, "car_windows", kCarWindow, Shading::kGlass)};
  glass.colour = {0.02f, 0.025f, 0.03f};
  glass.quad(b00, b10, t10, t00);  // side towards the street
  glass.quad(b11, b01, t01, t11);
  glass.quad(b10, b11, t11, t10);  // windscreen
  glass.quad(b01, b00, t00, t01);  // rear window
  Builder tyres{add_part(m, "car_tyres", kCarTyre, Shading::kDiffuse)};
  tyres.colour = {0.025f, 0.025f, 0.028f};
  for (double dx : {-1.35, 1.35})
    for (double dy : {-0.92, 0.68}) tyres.cylinder(c + Vector3d(dx, dy, 0.33), Vector3d::UnitY(), 0.33, 0.24, 24, true);
}

void add_bush(SceneModel& m, Rng& rng) {
  const Vector3d centre{6.2, 5.6, 1.8}, radii{1.3, 1.0, 1.4};
  Builder trunk{add_part(m, "trunk", kVegetation, Shading::kDiffuse)};
  trunk.colour = {0.12f, 0.08f, 0.05f};
  trunk.cylinder({centre.x(), centre.y(), 0}, Vector3d::UnitZ(), 0.1, 1.2, 12, false);
  Builder leaves{add_part(m, "leaves", kVegetation, Shading::kDiffuse)};
  constexpr int kLeaves = 3600;
  for (int i = 0; i < kLeaves; ++i) {
    Vector3d u;
    do u = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    while (u.squaredNorm() > 1.0);
    const Vector3d p = centre + u.cwiseProduct(radii);
    Vector3d n{rng.normal(), rng.normal(), rng.normal()};
    n.normalize();
    const Vector3d t1 = n.cross(std::abs(n.z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitX()).normalized();
    const Vector3d t2 = n.cross(t1);
    const double s = rng.uniform(0.07, 0.15), turn = rng.uniform(0, 2 * kPi);
    const Vector3d along = std::cos(turn) * t1 + std::sin(turn) * t2, across = n.cross(along);
    // Inner leaves are shaded by the outer ones; colours vary leaf by leaf.
    const double light = 0.35 + 0.65 * u.norm();
    const double yellow = rng.uniform() < 0.15 ? rng.uniform(0.3, 1.0) : 0.0;
    const auto jitter = [&](double base, double spread) {
      return static_cast<float>(base * light * rng.uniform(1 - spread, 1 + spread));
    };
    leaves.colour = {jitter(0.05 + 0.25 * yellow, 0.5), jitter(0.18 + 0.1 * yellow, 0.35), jitter(0.035, 0.5)};
    const auto a = leaves.vertex(p + s * along, n, 0.5, 1), b = leaves.vertex(p + 0.35 * s * across, n, 1, 0.5),
               c = leaves.vertex(p - 0.7 * s * along, n, 0.5, 0), d = leaves.vertex(p - 0.35 * s * across, n, 0, 0.5);
    leaves.tri(a, b, c);
    leaves.tri(a, c, d);
  }
}

int auto_texture_scale(const StreetSpec& s) {
  // About 1.5 texels per pixel on facades 9 m away.
  const double f = 0.5 * std::hypot(s.width, s.height) / std::tan(37.5 * kPi / 180);
  return std::clamp(static_cast<int>(std::ceil(1.5 * f / 9.0 / 16.0)) * 16, 32, 256);
}

}  // namespace

int heldout_offset(const StreetSpec& s) { return std::min(s.heldout_every / 2, (s.views - 1) / 2); }

namespace {
bool is_heldout(const StreetSpec& s, int k) { return k % s.heldout_every == heldout_offset(s); }
}  // namespace

void check_street_spec(const StreetSpec& s) {
  auto range = [](const char* name, long long v, long long lo, long long hi, const char* unit) {
    if (v < lo || v > hi)
      throw NodeError(std::string("param '") + name + "' = " + std::to_string(v) + " is out of range [" +
                      std::to_string(lo) + ", " + std::to_string(hi) + "] " + unit);
  };
  range("views", s.views, kMinViews, kMaxViews, "views");
  range("heldout_every", s.heldout_every, 2, kMaxViews, "views");
  range("width", s.width, kMinSize, kMaxSize, "px");
  range("height", s.height, kMinSize, kMaxSize, "px");
  range("texture_scale", s.texture_scale, 0, 1024, "texels/m");
  if (!(s.heldout_distance >= 1.0 && s.heldout_distance <= kMaxHeldoutDistance))
    throw NodeError("param 'heldout_distance' = " + std::to_string(s.heldout_distance) + " is out of range [1, " +
                    std::to_string(kMaxHeldoutDistance) + "]");
  const long long total = 1LL * s.views * s.width * s.height;
  if (total > kMaxTotalPixels)
    throw NodeError(std::to_string(s.views) + " views of " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                    " are " + std::to_string(total / 1'000'000) + " MPixel in all, more than the limit of " +
                    std::to_string(kMaxTotalPixels / 1'000'000) +
                    " MPixel (depth, normals and material are kept per view); lower 'views', 'width' or 'height'");
}

std::vector<PathView> street_path(const StreetSpec& s) {
  check_street_spec(s);
  Rng rng(s.seed, 2);
  const double phase = rng.uniform(0, 2 * kPi);
  const double f = 0.5 * std::hypot(s.width, s.height) / std::tan(37.5 * kPi / 180);
  std::vector<PathView> out;
  for (int k = 0; k < s.views; ++k) {
    const double t = static_cast<double>(k) / (s.views - 1);
    // A walk along the pavement: the hand-held camera bobs and sways, and
    // turns towards the part of the facades it is photographing.
    Vector3d C{-6.0 + 12.0 * t + rng.normal(0, 0.05),
               -2.5 + 0.25 * std::sin(2 * kPi * 1.3 * t + phase) + rng.normal(0, 0.05),
               1.6 + 0.06 * std::sin(2 * kPi * 2.1 * t + phase) + rng.normal(0, 0.02)};
    const Vector3d target{0.55 * C.x() + 0.8 + rng.normal(0, 0.15), 9.0, 2.4 + rng.normal(0, 0.15)};
    const Vector3d fwd = (target - C).normalized();
    if (is_heldout(s, k)) C = target + s.heldout_distance * (C - target);
    Vector3d right = fwd.cross(Vector3d::UnitZ()).normalized();
    Vector3d down = fwd.cross(right);
    const double roll = rng.normal(0, 0.6) * kPi / 180;
    const Vector3d r2 = std::cos(roll) * right + std::sin(roll) * down;
    down = fwd.cross(r2);
    right = r2;
    out.push_back(path_view(s, k, C, right, down, fwd, f));
  }
  return out;
}

PathView path_view(const StreetSpec& s, int k, const Eigen::Vector3d& C, const Eigen::Vector3d& right,
                   const Eigen::Vector3d& down, const Eigen::Vector3d& fwd, double f) {
  PathView v;
  v.index = k;
  v.heldout = is_heldout(s, k);
  char name[16];
  std::snprintf(name, sizeof name, "view_%02d", k);
  v.camera.name = name;
  v.camera.width = s.width;
  v.camera.height = s.height;
  v.camera.fx = v.camera.fy = f;
  v.camera.cx = 0.5 * s.width;
  v.camera.cy = 0.5 * s.height;
  v.camera.R.row(0) = right.transpose();
  v.camera.R.row(1) = down.transpose();
  v.camera.R.row(2) = fwd.transpose();
  v.camera.t = -v.camera.R * C;
  return v;
}

SceneModel build_street(const StreetSpec& s) {
  check_street_spec(s);
  const int scale = s.texture_scale > 0 ? s.texture_scale : auto_texture_scale(s);
  SceneModel m;
  m.lighting.environment_seed = static_cast<std::uint32_t>(hash64(s.seed + 77ull));
  add_ground(m, s.seed, scale);
  add_facades(m, s.seed, scale);
  add_pillar(m, s.seed, scale);
  Rng car_rng(s.seed, 3), bush_rng(s.seed, 4);
  add_car(m, car_rng);
  add_bush(m, bush_rng);
  return m;
}

}  // namespace ibrflow::scene_synthetic
