#include "ibrflow/image/pattern.h"

#include "ibrflow/node.h"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

namespace ibrflow::image {

double uniform01(std::mt19937& g) { return static_cast<double>(g()) * 0x1.0p-32; }

double uniform(std::mt19937& g, double lo, double hi) { return lo + (hi - lo) * uniform01(g); }

int uniform_int(std::mt19937& g, int lo, int hi) {
  // Multiply-shift: bias below 2^-32 per value, and no platform-defined steps.
  const std::uint64_t range = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
  return lo + static_cast<int>((static_cast<std::uint64_t>(g()) * range) >> 32);
}

void check_pattern_spec(const PatternSpec& s) {
  if (s.count < 1 || s.count > 256)
    throw NodeError("param 'count' = " + std::to_string(s.count) + " is out of range [1, 256]");
  if (s.width < 8 || s.width > 8192 || s.height < 8 || s.height > 8192)
    throw NodeError("image size " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                    " is out of range: 'width' and 'height' must be in [8, 8192] px");
  if (!(s.overlap >= 0.0 && s.overlap <= 0.95))
    throw NodeError("param 'overlap' = " + std::to_string(s.overlap) + " is out of range [0, 0.95]");
  check_pixel_budget(s.count, {s.width, s.height}, "", "lower 'count', 'width' or 'height'");
}

namespace {

// Scene layout, in world units with the facades at depth 1 and the focal
// length equal to the image height, so the scene looks the same at any size.
constexpr double kFacadeZ = 1.0;
constexpr double kSkylineZ = 3.5;
constexpr double kPostZ = 0.55;
constexpr double kCameraHeight = 0.35;
constexpr double kHorizonRow = 0.42;  // fraction of the image height
constexpr double kCurbZ = 0.8;
constexpr double kPostHeight = 0.5;
constexpr double kPostHalfWidth = 0.008;

struct Rgb {
  double r, g, b;
};
Rgb operator*(Rgb c, double k) { return {c.r * k, c.g * k, c.b * k}; }
Rgb mix(Rgb a, Rgb b, double t) { return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t}; }

std::uint64_t mix64(std::uint64_t z) {  // splitmix64 finaliser
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double lattice(std::int64_t x, std::int64_t y, std::uint64_t salt) {
  const std::uint64_t h =
      mix64(static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ULL ^ mix64(static_cast<std::uint64_t>(y) + salt));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double value_noise(double x, double y, std::uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0 - 2.0 * tx);  // smoothstep hides the lattice
  ty = ty * ty * (3.0 - 2.0 * ty);
  const double a = lattice(ix, iy, salt), b = lattice(ix + 1, iy, salt);
  const double c = lattice(ix, iy + 1, salt), d = lattice(ix + 1, iy + 1, salt);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

double fbm(double x, double y, std::uint64_t salt) {  // in [0, 1)
  return 0.5 * value_noise(x, y, salt) + 0.3 * value_noise(2.0 * x + 17.3, 2.0 * y + 5.1, salt) +
         0.2 * value_noise(4.0 * x + 3.7, 4.0 * y + 11.9, salt);
}

double frac(double x) { return x - std::floor(x); }

// One random stream per layer, so a longer sequence (more views) keeps the
// buildings of a shorter one.
std::mt19937 layer_rng(std::uint32_t seed, std::uint32_t layer) {
  std::seed_seq seq{seed, layer};
  return std::mt19937(seq);
}

using Building = StreetScene::Building;

const Building* find_span(const std::vector<Building>& v, double x) {
  auto it = std::upper_bound(v.begin(), v.end(), x, [](double a, const Building& b) { return a < b.x0; });
  if (it == v.begin()) return nullptr;
  --it;
  return x < it->x1 ? &*it : nullptr;
}

}  // namespace

// Shades one pixel ray; friend of StreetScene for its layout.
struct SceneShader {
  const StreetScene& s;
  std::uint64_t salt;

  Rgb sky(double px, double elevation) const {
    const double t = std::clamp(elevation / 0.5, 0.0, 1.0);
    Rgb c = mix({0.86, 0.86, 0.84}, {0.36, 0.56, 0.86}, t);
    // Clouds are at infinity: they depend on the direction only.
    const double n = fbm(px * 3.0, elevation * 7.0, salt + 1);
    const double cloud = std::max(0.0, n - 0.55) * 1.6;
    return mix(c, {0.97, 0.97, 0.97}, std::min(cloud, 1.0));
  }

  Rgb skyline(const Building& b, double x, double y) const {
    const Rgb haze{0.62, 0.67, 0.75};
    const double n = 0.94 + 0.1 * fbm(x * 20.0, y * 20.0, salt + 2);
    return mix(Rgb{b.r, b.g, b.b}, haze, 0.65) * n;
  }

  Rgb facade(const Building& b, double x, double y) const {
    const double lx = x - b.x0, w = b.x1 - b.x0;
    const double plaster = 0.88 + 0.24 * fbm(x * 60.0, y * 60.0, salt + 3);
    Rgb c = Rgb{b.r, b.g, b.b} * plaster;
    if (y > b.height - 0.015) return c * 0.7;  // cornice
    const double ground_floor = b.floor_h * 1.3;
    const int ncols = std::max(1, static_cast<int>((w - 0.04) / b.column_w));
    const double margin = (w - ncols * b.column_w) * 0.5;
    double fx, fy, ww, wh;
    std::int64_t row, col;
    if (y < ground_floor) {
      // Shop windows: twice the column pitch, taller.
      const double pitch = b.column_w * 2.0;
      if (lx < margin || lx > w - margin || y < 0.012) return c * 0.8;
      const double cx = (lx - margin) / pitch;
      col = static_cast<std::int64_t>(std::floor(cx));
      fx = cx - std::floor(cx);
      fy = y / ground_floor;
      row = -1;
      ww = 0.8, wh = 0.7;
    } else {
      const double cy = (y - ground_floor) / b.floor_h;
      row = static_cast<std::int64_t>(std::floor(cy));
      fy = cy - std::floor(cy);
      if (fy < 0.06) return c * 0.78;  // ledge between floors
      if (ground_floor + (static_cast<double>(row) + 1.0) * b.floor_h > b.height - 0.02) return c;
      if (lx < margin || lx > w - margin) return c;
      const double cx = (lx - margin) / b.column_w;
      col = static_cast<std::int64_t>(std::floor(cx));
      fx = cx - std::floor(cx);
      ww = b.win_w, wh = b.win_h;
    }
    const double x0 = (1.0 - ww) * 0.5, y0 = (1.0 - wh) * 0.5 + 0.03;
    if (fx < x0 || fx > x0 + ww || fy < y0 || fy > y0 + wh) return c;
    const double ex = std::min(fx - x0, x0 + ww - fx) / ww;
    const double ey = std::min(fy - y0, y0 + wh - fy) / wh;
    if (ex < 0.1 || ey < 0.1) return Rgb{0.92, 0.9, 0.86} * (0.8 + 0.2 * plaster);  // frame
    const double h = lattice(row * 131 + col, static_cast<std::int64_t>(b.id), salt + 4);
    if (h < 0.22) return Rgb{0.98, 0.86, 0.55} * (0.85 + 0.15 * fy);  // a lit room
    // Dark glass with a sky reflection that brightens towards the top.
    return mix(Rgb{0.12, 0.16, 0.22}, Rgb{0.45, 0.55, 0.68}, 0.15 + 0.5 * fy * h);
  }

  Rgb ground(double x, double z, double t) const {
    Rgb c;
    if (z > kCurbZ + 0.02) {  // pavement with a tile grid
      const double tx = frac(x / 0.08), tz = frac(z / 0.06);
      c = Rgb{0.63, 0.6, 0.56} * (0.92 + 0.12 * fbm(x * 50.0, z * 50.0, salt + 5));
      if (tx < 0.06 || tz < 0.08) c = c * 0.8;
    } else if (z > kCurbZ) {
      c = {0.76, 0.76, 0.74};
    } else {
      c = Rgb{0.27, 0.27, 0.29} * (0.8 + 0.4 * fbm(x * 80.0, z * 80.0, salt + 6));
      if (z > 0.66 && z < 0.672 && frac(x / 0.3) < 0.5) c = {0.86, 0.86, 0.8};  // lane dashes
    }
    return c * (0.78 + 0.3 * t);  // brighter towards the camera
  }

  Rgb post(double dx, double y) const {
    const double shade = 0.35 + 0.25 * (1.0 - std::abs(dx / kPostHalfWidth + 0.3));
    return Rgb{0.2, 0.22, 0.2} * (shade + 0.4 * (y > kPostHeight ? 1.0 : 0.0));
  }

  Rgb shade(int u, int v) const {
    const PatternSpec& p = s.spec_;
    const double f = p.height;
    const double cam = s.camera_x(view);
    const double px = (u + 0.5 - 0.5 * p.width) / f;           // ray direction, x
    const double py = (v + 0.5 - kHorizonRow * p.height) / f;  // ray direction, y (down)
    auto at = [&](double z) { return std::pair{cam + px * z, kCameraHeight - py * z}; };

    if (auto [x, y] = at(kPostZ); y >= 0.0 && y <= kPostHeight + 0.02) {
      auto it = std::lower_bound(s.posts_.begin(), s.posts_.end(), x - 0.07);
      for (; it != s.posts_.end() && *it <= x + kPostHalfWidth; ++it) {
        const double dx = x - *it;
        if (std::abs(dx) < kPostHalfWidth && y <= kPostHeight) return post(dx, y);
        if (y > kPostHeight && dx > -kPostHalfWidth && dx < 0.07) return post(0.0, y);  // lamp arm
      }
    }
    if (py > 0.0) {
      const double zg = kCameraHeight / py;
      if (zg <= kFacadeZ) {
        const double t = (v + 0.5 - (kHorizonRow * f + kCameraHeight * f)) /
                         std::max(1.0, p.height - (kHorizonRow + kCameraHeight) * f);
        return ground(cam + px * zg, zg, std::clamp(t, 0.0, 1.0));
      }
    }
    if (auto [x, y] = at(kFacadeZ); y >= 0.0)
      if (const Building* b = find_span(s.facades_, x); b && y < b->height) return facade(*b, x, y);
    if (auto [x, y] = at(kSkylineZ); y >= 0.0)
      if (const Building* b = find_span(s.skyline_, x); b && y < b->height) return skyline(*b, x, y);
    return sky(px, -py);
  }

  int view = 0;
};

StreetScene::StreetScene(const PatternSpec& s) : spec_(s) {
  check_pattern_spec(s);
  const double view_w = static_cast<double>(s.width) / s.height;  // at depth 1
  step_ = (1.0 - s.overlap) * view_w * kFacadeZ;
  auto span = [&](double z) {
    const double half = 0.5 * view_w * z + 0.1;
    return std::pair{-half, camera_x(s.count - 1) + half};
  };

  const Rgb palette[] = {{0.78, 0.7, 0.58}, {0.66, 0.42, 0.34}, {0.82, 0.8, 0.74},
                         {0.55, 0.6, 0.64}, {0.74, 0.6, 0.42},  {0.6, 0.52, 0.48}};
  std::mt19937 g = layer_rng(s.seed, 1);
  double x, end;
  std::tie(x, end) = span(kFacadeZ);
  x -= uniform(g, 0.0, 0.5);
  while (x < end) {
    Building b{};
    b.x0 = x;
    b.x1 = x + uniform(g, 0.35, 1.0);
    b.height = uniform(g, 0.3, 0.72);
    const Rgb base = palette[uniform_int(g, 0, 5)];
    b.r = base.r + uniform(g, -0.05, 0.05);
    b.g = base.g + uniform(g, -0.05, 0.05);
    b.b = base.b + uniform(g, -0.05, 0.05);
    b.floor_h = uniform(g, 0.075, 0.11);
    b.column_w = uniform(g, 0.06, 0.1);
    b.win_w = uniform(g, 0.45, 0.7);
    b.win_h = uniform(g, 0.45, 0.65);
    b.id = static_cast<std::uint32_t>(g());
    facades_.push_back(b);
    x = b.x1 + (uniform01(g) < 0.25 ? uniform(g, 0.04, 0.12) : 0.0);  // alleys show the skyline
  }

  g = layer_rng(s.seed, 2);
  std::tie(x, end) = span(kSkylineZ);
  x -= uniform(g, 0.0, 1.0);
  while (x < end) {
    Building b{};
    b.x0 = x;
    b.x1 = x + uniform(g, 0.5, 1.6);
    b.height = uniform(g, 0.35, 1.3);
    const double grey = uniform(g, 0.35, 0.6);
    b.r = grey, b.g = grey + 0.03, b.b = grey + 0.08;
    skyline_.push_back(b);
    x = b.x1;
  }

  g = layer_rng(s.seed, 3);
  std::tie(x, end) = span(kPostZ);
  for (x += uniform(g, 0.0, 0.6) - 0.6; x < end; x += uniform(g, 0.9, 1.4)) posts_.push_back(x);
}

double StreetScene::camera_x(int view) const { return view * step_; }

cv::Mat StreetScene::render(int view) const {
  if (view < 0 || view >= spec_.count)
    throw NodeError("view " + std::to_string(view) + " is out of range [0, " + std::to_string(spec_.count) + ")");
  cv::Mat out(spec_.height, spec_.width, CV_8UC3);
  SceneShader sh{*this, mix64(spec_.seed), view};
  auto byte = [](double c) { return static_cast<std::uint8_t>(std::clamp(c, 0.0, 1.0) * 255.0 + 0.5); };
  // Rows are independent, so the result does not depend on the thread count.
  cv::parallel_for_(cv::Range(0, spec_.height), [&](const cv::Range& rows) {
    for (int v = rows.start; v < rows.end; ++v) {
      auto* p = out.ptr<std::uint8_t>(v);
      for (int u = 0; u < spec_.width; ++u) {
        const Rgb c = sh.shade(u, v);
        p[3 * u + 0] = byte(c.b);
        p[3 * u + 1] = byte(c.g);
        p[3 * u + 2] = byte(c.r);
      }
    }
  });
  return out;
}

std::vector<cv::Mat> render_pattern(const PatternSpec& s) {
  const StreetScene scene(s);
  std::vector<cv::Mat> out;
  for (int i = 0; i < s.count; ++i) out.push_back(scene.render(i));
  return out;
}

}  // namespace ibrflow::image
