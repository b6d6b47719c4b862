// Procedural textures of the street. Each is a function of (seed, position in
// metres), evaluated at texel centres in linear RGB and stored sRGB-encoded.
// Every surface carries texture at all scales from centimetres to metres
// (multi-octave noise on top of bricks, blocks, slabs), so that diffuse
// surfaces are well textured for MVS at any image size, as real walls are.
#include "ibrflow/scene_synthetic/street.h"

#include "ibrflow/scene_synthetic/rng.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace ibrflow::scene_synthetic {
namespace {

struct Rgb {
  double r = 0, g = 0, b = 0;
};
Rgb operator*(Rgb c, double k) { return {c.r * k, c.g * k, c.b * k}; }
Rgb operator+(Rgb a, Rgb b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
Rgb mix(Rgb a, Rgb b, double t) { return a * (1.0 - t) + b * t; }

double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

std::int64_t wrap(std::int64_t i, std::int64_t period) {
  if (period <= 0) return i;
  const std::int64_t m = i % period;
  return m < 0 ? m + period : m;
}

// Value noise in [0, 1) on the integer lattice; periodic in x (y) with
// `px` (`py`) cells when > 0, so tiled textures have no seams.
double vnoise(double x, double y, std::uint64_t salt, std::int64_t px = 0, std::int64_t py = 0) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = smooth(x - fx), ty = smooth(y - fy);
  auto at = [&](std::int64_t a, std::int64_t b) { return hash01(wrap(a, px), wrap(b, py), salt); };
  const double a = at(ix, iy) + (at(ix + 1, iy) - at(ix, iy)) * tx;
  const double b = at(ix, iy + 1) + (at(ix + 1, iy + 1) - at(ix, iy + 1)) * tx;
  return a + (b - a) * ty;
}

// Octaves of value noise, each twice the frequency (and period) of the last;
// normalised to [0, 1).
double fbm(double x, double y, std::uint64_t salt, int octaves, std::int64_t px = 0, std::int64_t py = 0) {
  double sum = 0, amp = 1, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * vnoise(x, y, salt + static_cast<std::uint64_t>(o) * 7919u, px, py);
    norm += amp;
    amp *= 0.5;
    x *= 2, y *= 2, px *= 2, py *= 2;
  }
  return sum / norm;
}

double srgb_encode(double c) {
  c = std::clamp(c, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

// Evaluates `shade(x_metres, y_metres)` at every texel centre; row 0 is y = 0.
template <class F>
Texture paint(std::string name, int w, int h, double metres_w, double metres_h, F&& shade) {
  Texture t;
  t.name = std::move(name);
  t.width = w;
  t.height = h;
  t.rgba.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  tbb::parallel_for(0, h, [&](int j) {
    std::uint8_t* row = t.rgba.data() + static_cast<std::size_t>(j) * static_cast<std::size_t>(w) * 4;
    const double y = (j + 0.5) / h * metres_h;
    for (int i = 0; i < w; ++i) {
      const Rgb c = shade((i + 0.5) / w * metres_w, y);
      row[4 * i + 0] = static_cast<std::uint8_t>(std::lround(255.0 * srgb_encode(c.r)));
      row[4 * i + 1] = static_cast<std::uint8_t>(std::lround(255.0 * srgb_encode(c.g)));
      row[4 * i + 2] = static_cast<std::uint8_t>(std::lround(255.0 * srgb_encode(c.b)));
      row[4 * i + 3] = 255;
    }
  });
  return t;
}

// Dirt and weathering at metre scale plus grain at centimetre scale: the
// texture that makes every patch of a wall distinct. Integer frequencies, so
// a texture `period_x` metres wide can wrap around seamlessly.
double weathering(double x, double y, std::uint64_t salt, std::int64_t period_x = 0) {
  const double large = fbm(x, y, salt, 4, period_x);
  const double grain = vnoise(x * 45.0, y * 45.0, salt + 99, period_x * 45);
  return (0.72 + 0.5 * large) * (0.88 + 0.24 * grain);
}

// A window pane: dark glass mirroring a blurred sky, with a curtain behind
// some of them. (lx, ly) in [0, 1] inside the pane.
Rgb window_pane(double lx, double ly, double x, double y, double key, std::uint64_t salt) {
  const double sky = std::pow(ly, 1.5) * (0.55 + 0.9 * fbm(x * 1.3, y * 1.3, salt + 5, 3));
  Rgb c = Rgb{0.03, 0.04, 0.055} + Rgb{0.20, 0.23, 0.28} * sky;
  if (key < 0.55) {
    const double open = 0.18 + 0.3 * std::fmod(key * 7.3, 1.0);
    if (lx < open || lx > 1.0 - open) {
      const double folds = 0.75 + 0.25 * std::sin(x * 6.283185307 / 0.07);
      const Rgb cloth = mix(Rgb{0.55, 0.48, 0.36}, Rgb{0.42, 0.12, 0.1}, std::fmod(key * 13.1, 1.0));
      c = cloth * folds * (0.85 + 0.3 * vnoise(x * 30, y * 30, salt + 6));
    }
  }
  return c;
}

struct Rect {
  double x0, y0, x1, y1;
  bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  double lx(double x) const { return (x - x0) / (x1 - x0); }
  double ly(double y) const { return (y - y0) / (y1 - y0); }
};

// Shades a window with frame and cross bars, or returns false outside it.
bool framed_window(const Rect& r, double x, double y, double key, std::uint64_t salt, Rgb frame, Rgb& out) {
  if (!r.contains(x, y)) return false;
  const double f = 0.07;
  const double mx = 0.5 * (r.x0 + r.x1), my = r.y0 + 0.62 * (r.y1 - r.y0);
  const bool bar = std::abs(x - mx) < 0.03 || std::abs(y - my) < 0.03;
  if (x < r.x0 + f || x > r.x1 - f || y < r.y0 + f || y > r.y1 - f || bar) {
    out = frame * (0.9 + 0.2 * vnoise(x * 40, y * 40, salt + 7));
    return true;
  }
  out = window_pane(r.lx(x), r.ly(y), x, y, key, salt);
  return true;
}

Rgb random_tint(double k) {  // brick colours from red-brown to ochre
  return mix(Rgb{0.36, 0.11, 0.07}, Rgb{0.48, 0.28, 0.14}, k);
}

}  // namespace

Texture brick_facade_texture(std::uint32_t seed, int w, int h, double mw, double mh) {
  const std::uint64_t salt = hash64(seed * 1000003ull + 11);
  constexpr double bh = 0.075, bw = 0.24, mortar = 0.011;
  constexpr double ground = 4.0, floor_h = 3.4, pitch = 2.5, margin = 0.9;
  return paint("facade_brick", w, h, mw, mh, [&](double x, double y) {
    const double wear = weathering(x, y, salt);
    // Plinth and shop fronts on the ground floor.
    if (y < 0.6) {
      const auto bx = static_cast<std::int64_t>(std::floor(x / 0.8));
      const double k = hash01(bx, 0, salt + 1);
      return Rgb{0.38, 0.37, 0.36} * (0.8 + 0.4 * k) * wear;
    }
    if (y < ground) {
      const double shop = 4.8;
      const double sx = std::fmod(x, shop);
      const auto si = static_cast<std::int64_t>(std::floor(x / shop));
      const double key = hash01(si, 1, salt + 2);
      if (y > 3.35 && y < 3.85 && sx > 0.5 && sx < shop - 0.5) {  // shop sign
        const Rgb sign = mix(Rgb{0.1, 0.2, 0.45}, Rgb{0.45, 0.1, 0.08}, key);
        const bool letter = hash01(static_cast<std::int64_t>(std::floor(x / 0.18)),
                                   static_cast<std::int64_t>(std::floor(y / 0.12)), salt + 3) < 0.4 &&
                            y > 3.45 && y < 3.75;
        return (letter ? Rgb{0.85, 0.82, 0.7} : sign) * wear;
      }
      Rgb c;
      if (framed_window({si * shop + 0.8, 0.7, si * shop + shop - 0.8, 3.2}, x, y, key, salt, Rgb{0.12, 0.12, 0.13}, c))
        return c;
    }
    // Upper floors: window grid with stone sills and cornices.
    if (y >= ground) {
      const double fy = std::fmod(y - ground, floor_h);
      const auto fi = static_cast<std::int64_t>(std::floor((y - ground) / floor_h));
      if (fy < 0.22) return Rgb{0.62, 0.6, 0.56} * wear;  // cornice band
      const auto ci = static_cast<std::int64_t>(std::floor((x - margin) / pitch));
      const double cx = margin + ci * pitch + 0.5 * pitch;
      const Rect win{cx - 0.62, 0.95, cx + 0.62, 2.7};
      if (fy >= 0.82 && fy < 0.95 && std::abs(x - cx) < 0.75) return Rgb{0.6, 0.58, 0.54} * wear;  // sill
      Rgb c;
      if (framed_window(win, x, fy, hash01(ci, fi, salt + 4), salt, Rgb{0.72, 0.7, 0.66}, c)) return c;
    }
    // Running-bond bricks.
    const auto row = static_cast<std::int64_t>(std::floor(y / bh));
    const double off = (row & 1) ? 0.5 * bw : 0.0;
    const auto col = static_cast<std::int64_t>(std::floor((x + off) / bw));
    const double lx = x + off - static_cast<double>(col) * bw, ly = y - static_cast<double>(row) * bh;
    if (lx < mortar || ly < mortar) return Rgb{0.5, 0.48, 0.45} * wear;
    const double k = hash01(col, row, salt + 8);
    const double shade = 0.72 + 0.5 * hash01(col, row, salt + 9);
    return random_tint(k) * shade * wear;
  });
}

Texture stone_facade_texture(std::uint32_t seed, int w, int h, double mw, double mh) {
  const std::uint64_t salt = hash64(seed * 1000003ull + 22);
  constexpr double block_w = 0.6, block_h = 0.3, joint = 0.014;
  constexpr double floor_h = 3.2, pitch = 2.2;
  return paint("facade_stone", w, h, mw, mh, [&](double x, double y) {
    // Rain streaks: noise stretched vertically.
    const double streak = 0.8 + 0.35 * fbm(x * 4.0, y * 0.25, salt + 1, 3);
    const double wear = weathering(x, y, salt) * streak;
    const double fy = std::fmod(y, floor_h);
    const auto fi = static_cast<std::int64_t>(std::floor(y / floor_h));
    const auto ci = static_cast<std::int64_t>(std::floor(x / pitch));
    const double cx = (static_cast<double>(ci) + 0.5) * pitch;
    if (fi >= 0 && fy > 0.9 && fy < 2.6) {
      const double dx = x - cx;
      if (std::abs(dx) < 0.5) {
        Rgb c;
        if (framed_window({cx - 0.5, 0.9, cx + 0.5, 2.6}, x, fy, hash01(ci, fi, salt + 2), salt, Rgb{0.8, 0.78, 0.74},
                          c))
          return c;
      }
      if (std::abs(dx) < 0.95) {  // shutters with slats
        const double slat = 0.7 + 0.3 * std::sin(fy * 6.283185307 / 0.05);
        const Rgb green = mix(Rgb{0.08, 0.2, 0.1}, Rgb{0.1, 0.12, 0.25}, hash01(ci, fi, salt + 3));
        return green * slat * wear;
      }
    }
    const auto row = static_cast<std::int64_t>(std::floor(y / block_h));
    const double off = (row & 1) ? 0.5 * block_w : 0.0;
    const auto col = static_cast<std::int64_t>(std::floor((x + off) / block_w));
    const double lx = x + off - static_cast<double>(col) * block_w;
    const double ly = y - static_cast<double>(row) * block_h;
    if (lx < joint || ly < joint) return Rgb{0.35, 0.32, 0.28} * wear;
    const double k = hash01(col, row, salt + 4);
    const Rgb stone = mix(Rgb{0.6, 0.52, 0.4}, Rgb{0.7, 0.66, 0.58}, k);
    const double speck = 0.85 + 0.3 * fbm(x * 12.0, y * 12.0, salt + 5 + static_cast<std::uint64_t>(k * 8), 2);
    return stone * speck * wear;
  });
}

Texture road_texture(std::uint32_t seed, int size, double metres) {
  const std::uint64_t salt = hash64(seed * 1000003ull + 33);
  // Integer lattice periods per metre, so the tile repeats seamlessly.
  const auto period = static_cast<std::int64_t>(std::lround(metres));
  return paint("road", size, size, metres, metres, [&](double x, double y) {
    const double patches = 0.65 + 0.7 * fbm(x * 0.5, y * 0.5, salt, 4, period / 2, period / 2);
    const double grain = 0.65 + 0.7 * vnoise(x * 60.0, y * 60.0, salt + 1, period * 60, period * 60);
    const double stones = fbm(x * 9.0, y * 9.0, salt + 2, 2, period * 9, period * 9);
    const double crack = std::abs(fbm(x * 1.5, y * 1.5, salt + 3, 3, period * 3 / 2, period * 3 / 2) - 0.5);
    const double dark = crack < 0.012 ? 0.55 : 1.0;
    return Rgb{0.085, 0.085, 0.09} * patches * grain * (0.6 + 0.8 * stones) * dark;
  });
}

Texture pavement_texture(std::uint32_t seed, int size, double metres) {
  const std::uint64_t salt = hash64(seed * 1000003ull + 44);
  constexpr double slab = 0.5, joint = 0.012;
  const auto period = static_cast<std::int64_t>(std::lround(metres));
  const auto slabs = static_cast<std::int64_t>(std::lround(metres / slab));
  return paint("pavement", size, size, metres, metres, [&](double x, double y) {
    const auto sx = static_cast<std::int64_t>(std::floor(x / slab));
    const auto sy = static_cast<std::int64_t>(std::floor(y / slab));
    const double lx = x - static_cast<double>(sx) * slab, ly = y - static_cast<double>(sy) * slab;
    const double grain = 0.75 + 0.5 * vnoise(x * 50.0, y * 50.0, salt, period * 50, period * 50);
    if (lx < joint || ly < joint) return Rgb{0.12, 0.12, 0.12} * grain;
    const double k = hash01(wrap(sx, slabs), wrap(sy, slabs), salt + 1);
    const double stain = 0.8 + 0.35 * fbm(x * 2.0, y * 2.0, salt + 2, 3, period * 2, period * 2);
    return Rgb{0.36, 0.35, 0.33} * (0.8 + 0.4 * k) * grain * stain;
  });
}

Texture pillar_texture(std::uint32_t seed, int w, int h, double mw, double mh) {
  const std::uint64_t salt = hash64(seed * 1000003ull + 55);
  constexpr int flutes = 20;
  // The texture wraps around the column: noise periodic over the circumference.
  const auto period = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::lround(mw)));
  return paint("pillar", w, h, mw, mh, [&](double x, double y) {
    const double u = x / mw;
    const double flute = 0.72 + 0.28 * std::cos(6.283185307 * flutes * u);
    const double veins = fbm(x * 3.0, y * 0.8, salt, 4, period * 3, 0);
    const double vein = std::abs(veins - 0.5) < 0.02 ? 0.7 : 1.0;
    const double grain = 0.85 + 0.3 * vnoise(x * 50.0, y * 50.0, salt + 1, period * 50, 0);
    Rgb stone = Rgb{0.66, 0.63, 0.57} * (0.8 + 0.4 * veins) * vein * grain;
    // Base and capital rings.
    const double ring = std::fmod(y, mh);
    if (ring < 0.5 || ring > mh - 0.6) return stone * (0.8 + 0.2 * std::sin(y * 6.283185307 / 0.15));
    return stone * flute * weathering(x, y, salt + 2, period);
  });
}

}  // namespace ibrflow::scene_synthetic
