#include "ibrflow/mvs/patchmatch.h"

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace ibrflow::mvs {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// A source seen from the reference: x_s = R x_r + t (camera frames).
struct SourceGeometry {
  Mat3 A;  // K_s R K_r^-1: the homography of the plane at infinity
  Vec3 b;  // K_s t
  Mat3 R, Ks, Ks_inv;
  Vec3 t;
  int width = 0, height = 0;
};

SourceGeometry geometry(const data::Camera& ref, const data::Camera& src) {
  SourceGeometry g;
  g.R = src.R * ref.R.transpose();
  g.t = src.t - g.R * ref.t;
  g.Ks = src.K();
  g.Ks_inv = g.Ks.inverse();
  g.A = g.Ks * g.R * ref.K().inverse();
  g.b = g.Ks * g.t;
  g.width = src.width;
  g.height = src.height;
  return g;
}

// splitmix64: a deterministic stream per pixel and sweep, whatever thread runs it.
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double gauss() {
    const double u1 = std::max(uniform(), 1e-12), u2 = uniform();
    return std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
};

// The reference window around a pixel: offsets, grey values and bilateral
// weights, gathered once and scored against every hypothesis of the pixel.
struct Window {
  std::vector<float> du, dv, a, w;
  double sum_w = 0, mean_a = 0, var_a = 0;
};

// Four window samples at a time (GCC vector extensions: SSE on x86-64,
// NEON on arm64, scalar elsewhere). Float inside the window: grey in
// [0, 1] over a few dozen samples loses nothing to it, and the
// homography's rounding stays under 1e-4 px.
constexpr std::size_t kLanes = 4;
using F4 = float __attribute__((vector_size(16)));
using I4 = int __attribute__((vector_size(16)));

inline F4 load4(const float* p) {
  F4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

// The weighted sums of the source grey b under the window mapped by H
// (sum w b, sum w b^2, sum w a b); false when a sample falls outside the
// source (or behind it).
inline bool window_moments(const Window& w, const Eigen::Matrix3f& H, const cv::Mat& img, float& sb, float& sbb,
                           float& sab) {
  const F4 xmax = F4{} + static_cast<float>(img.cols - 1), ymax = F4{} + static_cast<float>(img.rows - 1);
  const I4 cmax = I4{} + (img.cols - 2), rmax = I4{} + (img.rows - 2);
  const float* base = img.ptr<float>(0);
  const auto stride = static_cast<std::ptrdiff_t>(img.step1());
  F4 vb{}, vbb{}, vab{};
  for (std::size_t i = 0; i < w.a.size(); i += kLanes) {
    const F4 u = load4(&w.du[i]), v = load4(&w.dv[i]);
    const F4 qz = H(2, 0) * u + H(2, 1) * v + H(2, 2);
    const F4 iz = 1.0f / qz;
    // Pixel i covers [i, i+1): its centre is at i + 0.5.
    const F4 px = (H(0, 0) * u + H(0, 1) * v + H(0, 2)) * iz - 0.5f;
    const F4 py = (H(1, 0) * u + H(1, 1) * v + H(1, 2)) * iz - 0.5f;
    const I4 ok = (qz > 0.0f) & (px >= 0.0f) & (py >= 0.0f) & (px <= xmax) & (py <= ymax);
    if ((ok[0] & ok[1] & ok[2] & ok[3]) == 0) return false;
    I4 x0 = __builtin_convertvector(px, I4), y0 = __builtin_convertvector(py, I4);
    x0 = x0 < cmax ? x0 : cmax;
    y0 = y0 < rmax ? y0 : rmax;
    const F4 fx = px - __builtin_convertvector(x0, F4), fy = py - __builtin_convertvector(y0, F4);
    F4 g00, g01, g10, g11;
    for (std::size_t k = 0; k < kLanes; ++k) {
      const float* r0 = base + y0[k] * stride + x0[k];
      g00[k] = r0[0], g01[k] = r0[1], g10[k] = r0[stride], g11[k] = r0[stride + 1];
    }
    const F4 b = (1.0f - fy) * ((1.0f - fx) * g00 + fx * g01) + fy * ((1.0f - fx) * g10 + fx * g11);
    const F4 wb = load4(&w.w[i]) * b;
    vb += wb, vbb += wb * b, vab += wb * load4(&w.a[i]);
  }
  sb = (vb[0] + vb[1]) + (vb[2] + vb[3]);
  sbb = (vbb[0] + vbb[1]) + (vbb[2] + vbb[3]);
  sab = (vab[0] + vab[1]) + (vab[2] + vab[3]);
  return true;
}

class Matcher {
 public:
  Matcher(const StereoView& ref, const std::vector<StereoView>& sources, const PatchMatchOptions& o,
          const std::vector<const DepthNormal*>& maps)
      : ref_(ref), sources_(sources), o_(o), maps_(maps) {
    Kinv_ = ref.camera.K().inverse();
    Kr_ = ref.camera.K();
    for (const auto& s : sources) geo_.push_back(geometry(ref.camera, s.camera));
    k_ = o.best_sources > 0 ? std::min<int>(o.best_sources, static_cast<int>(sources.size()))
                            : std::max(1, static_cast<int>(sources.size()) / 2);
    for (int dy = -o.window_radius; dy <= o.window_radius; dy += o.window_step)
      for (int dx = -o.window_radius; dx <= o.window_radius; dx += o.window_step) offsets_.push_back({dx, dy});
  }

  void window(int x, int y, Window& w) const {
    w.du.clear(), w.dv.clear(), w.a.clear(), w.w.clear();
    const cv::Mat& I = ref_.grey;
    const float centre = I.at<float>(y, x);
    const double inv_c = 1.0 / (2 * o_.sigma_colour * o_.sigma_colour);
    const double inv_s = 1.0 / (2 * o_.sigma_spatial * o_.sigma_spatial);
    double sw = 0, sa = 0, saa = 0;
    for (const auto& [dx, dy] : offsets_) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= I.cols || yy >= I.rows) continue;
      const float a = I.at<float>(yy, xx);
      const double wt = std::exp(-(a - centre) * (a - centre) * inv_c - (dx * dx + dy * dy) * inv_s);
      w.du.push_back(static_cast<float>(xx + 0.5));
      w.dv.push_back(static_cast<float>(yy + 0.5));
      w.a.push_back(a);
      w.w.push_back(static_cast<float>(wt));
      sw += wt, sa += wt * a, saa += wt * a * a;
    }
    // Padded to whole lanes with weight-0 copies of a real sample, so the
    // padding is inside the source exactly when the window is.
    while (!w.a.empty() && w.a.size() % kLanes) {
      w.du.push_back(w.du[0]), w.dv.push_back(w.dv[0]), w.a.push_back(w.a[0]);
      w.w.push_back(0.0f);
    }
    w.sum_w = sw;
    w.mean_a = sw > 0 ? sa / sw : 0;
    w.var_a = sw > 0 ? std::max(0.0, saa / sw - w.mean_a * w.mean_a) : 0;
  }

  // Aggregated cost of plane (d, n) at pixel (x, y) with its window.
  double cost(const Window& w, int x, int y, double d, const Vec3& n) const {
    if (!(d > 0) || !std::isfinite(d) || w.var_a < o_.min_variance) return o_.cost_max;
    const Vec3 r = Kinv_ * Vec3(x + 0.5, y + 0.5, 1.0);
    const double rho = n.dot(d * r);
    // A plane seen edge-on induces no usable homography.
    if (!(std::abs(n.dot(r.normalized())) > 0.05) || rho == 0) return o_.cost_max;
    const Eigen::RowVector3d m = (n.transpose() * Kinv_) / rho;
    std::array<double, 32> costs{};
    const std::size_t ns = std::min<std::size_t>(sources_.size(), costs.size());
    for (std::size_t s = 0; s < ns; ++s) {
      const SourceGeometry& g = geo_[s];
      const Eigen::Matrix3f H = (g.A + g.b * m).cast<float>();
      float sb = 0, sbb = 0, sab = 0;
      const bool inside = window_moments(w, H, sources_[s].grey, sb, sbb, sab);
      double c = o_.cost_max;
      if (inside) {
        const double mb = sb / w.sum_w, var_b = sbb / w.sum_w - mb * mb;
        if (var_b >= o_.min_variance) {
          const double ncc = (sab / w.sum_w - w.mean_a * mb) / std::sqrt(w.var_a * var_b);
          c = std::clamp(1.0 - ncc, 0.0, o_.cost_max);
        }
      }
      if (s < maps_.size() && maps_[s]) c += o_.geometric_weight * reprojection_px(s, x, y, d, r);
      costs[s] = c;
    }
    std::partial_sort(costs.begin(), costs.begin() + k_, costs.begin() + static_cast<long>(ns));
    double sum = 0;
    for (int i = 0; i < k_; ++i) sum += costs[static_cast<std::size_t>(i)];
    return std::min(sum / k_, o_.cost_max + o_.geometric_weight * o_.geometric_max_px);
  }

 private:
  // Forward-backward error (px, clamped): the point into source s, its depth
  // there back into the reference.
  double reprojection_px(std::size_t s, int x, int y, double d, const Vec3& r) const {
    const SourceGeometry& g = geo_[s];
    const DepthNormal& map = *maps_[s];
    const Vec3 Xs = g.R * (d * r) + g.t;
    if (!(Xs.z() > 0)) return o_.geometric_max_px;
    const Vec3 q = g.Ks * Xs;
    const int qx = static_cast<int>(std::floor(q.x() / q.z())), qy = static_cast<int>(std::floor(q.y() / q.z()));
    if (qx < 0 || qy < 0 || qx >= map.depth.cols || qy >= map.depth.rows) return o_.geometric_max_px;
    const float ds = map.depth.at<float>(qy, qx);
    if (!(ds > 0)) return o_.geometric_max_px;
    const Vec3 back = g.R.transpose() * (ds * (g.Ks_inv * Vec3(qx + 0.5, qy + 0.5, 1.0)) - g.t);
    if (!(back.z() > 0)) return o_.geometric_max_px;
    const Vec3 p = Kr_ * (back / back.z());
    return std::min(std::hypot(p.x() - (x + 0.5), p.y() - (y + 0.5)), o_.geometric_max_px);
  }

  const StereoView& ref_;
  const std::vector<StereoView>& sources_;
  const PatchMatchOptions& o_;
  const std::vector<const DepthNormal*>& maps_;
  Mat3 Kinv_, Kr_;
  std::vector<SourceGeometry> geo_;
  std::vector<std::pair<int, int>> offsets_;
  int k_ = 1;
};

Vec3 random_normal(Rng& rng, const Vec3& ray) {
  for (int tries = 0; tries < 16; ++tries) {
    Vec3 n(rng.gauss(), rng.gauss(), rng.gauss());
    if (n.norm() < 1e-9) continue;
    n.normalize();
    if (n.dot(ray) > 0) n = -n;
    if (-n.dot(ray) > 0.1) return n;
  }
  return -ray;
}

inline Vec3 normal_at(const cv::Mat& N, int x, int y) {
  const cv::Vec3f& v = N.at<cv::Vec3f>(y, x);
  return {v[0], v[1], v[2]};
}

void check(const StereoView& ref, const std::vector<StereoView>& sources, double dmin, double dmax) {
  const auto ok = [](const StereoView& v) {
    return !v.grey.empty() && v.grey.type() == CV_32F && v.grey.cols == v.camera.width &&
           v.grey.rows == v.camera.height && v.grey.cols >= 2 && v.grey.rows >= 2;
  };
  if (!ok(ref))
    throw std::invalid_argument("patchmatch: the reference image is empty, not CV_32F or not its camera's size");
  if (sources.empty()) throw std::invalid_argument("patchmatch: no source views");
  if (sources.size() > 32) throw std::invalid_argument("patchmatch: more than 32 source views");
  for (const auto& s : sources)
    if (!ok(s))
      throw std::invalid_argument("patchmatch: source '" + s.camera.name +
                                  "' is empty, not CV_32F or not its camera's size");
  if (!(dmin > 0) || !(dmax > dmin) || !std::isfinite(dmax))
    throw std::invalid_argument("patchmatch: bad depth range [" + std::to_string(dmin) + ", " + std::to_string(dmax) +
                                "]");
}

}  // namespace

double plane_cost(const StereoView& ref, const std::vector<StereoView>& sources, int x, int y, double d,
                  const Eigen::Vector3d& n, const PatchMatchOptions& o) {
  const std::vector<const DepthNormal*> none;
  const Matcher m(ref, sources, o, none);
  Window w;
  m.window(x, y, w);
  return m.cost(w, x, y, d, n.normalized());
}

DepthNormal patchmatch(const StereoView& ref, const std::vector<StereoView>& sources, double dmin, double dmax,
                       const PatchMatchOptions& o, const DepthNormal* previous,
                       const std::vector<const DepthNormal*>& source_maps, const std::function<void()>& on_sweep) {
  check(ref, sources, dmin, dmax);
  const int W = ref.grey.cols, H = ref.grey.rows;
  const Matcher m(ref, sources, o, source_maps);
  const Eigen::Matrix3d Kinv = ref.camera.K().inverse();
  DepthNormal out;
  out.depth = cv::Mat(H, W, CV_32F);
  out.normal = cv::Mat(H, W, CV_32FC3);
  out.cost = cv::Mat(H, W, CV_32F);
  const double inv_lo = 1.0 / dmax, inv_hi = 1.0 / dmin;
  const auto seed_of = [&](int x, int y, int sweep) {
    return Rng{o.seed * 0x9E3779B97F4A7C15ULL + (static_cast<std::uint64_t>(sweep) * H + y) * W + x};
  };
  const bool start =
      previous && previous->depth.size() == ref.grey.size() && previous->normal.size() == ref.grey.size();
  tbb::parallel_for(0, H, [&](int y) {
    Window w;
    for (int x = 0; x < W; ++x) {
      const Vec3 ray = (Kinv * Vec3(x + 0.5, y + 0.5, 1.0)).normalized();
      Rng rng = seed_of(x, y, 0);
      double d = 0;
      Vec3 n;
      if (start && previous->depth.at<float>(y, x) > 0) {
        d = previous->depth.at<float>(y, x);
        n = normal_at(previous->normal, x, y);
      } else {
        d = 1.0 / (inv_lo + rng.uniform() * (inv_hi - inv_lo));
        n = random_normal(rng, ray);
      }
      m.window(x, y, w);
      out.depth.at<float>(y, x) = static_cast<float>(d);
      out.normal.at<cv::Vec3f>(y, x) =
          cv::Vec3f(static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()));
      out.cost.at<float>(y, x) = static_cast<float>(m.cost(w, x, y, d, n));
    }
  });
  static constexpr std::array<std::array<int, 2>, 8> kNeighbours = {
      {{-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-5, 0}, {5, 0}, {0, -5}, {0, 5}}};
  for (int it = 0; it < o.iterations; ++it) {
    if (on_sweep) on_sweep();
    const double depth_step = 0.1 * std::pow(0.5, it), normal_step = 0.4 * std::pow(0.5, it);
    for (int colour = 0; colour < 2; ++colour) {
      tbb::parallel_for(0, H, [&](int y) {
        Window w;
        for (int x = (y + colour) % 2; x < W; x += 2) {
          m.window(x, y, w);
          float& best_d = out.depth.at<float>(y, x);
          cv::Vec3f& best_n = out.normal.at<cv::Vec3f>(y, x);
          float& best_c = out.cost.at<float>(y, x);
          const auto consider = [&](double d, const Vec3& n) {
            const double c = m.cost(w, x, y, d, n);
            if (c < best_c) {
              best_c = static_cast<float>(c);
              best_d = static_cast<float>(d);
              best_n = cv::Vec3f(static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()));
            }
          };
          // Propagation copies planes, so neighbours often offer the plane
          // this pixel holds or one offered already: same normal, depth
          // equal up to the re-intersection's rounding. Its cost is known
          // not to win, so it is not paid for again.
          std::array<cv::Vec4f, kNeighbours.size() + 1> tried;
          std::size_t n_tried = 0;
          tried[n_tried++] = {best_d, best_n[0], best_n[1], best_n[2]};
          const auto seen = [&](double d, const Vec3& n) {
            const cv::Vec4f h(static_cast<float>(d), static_cast<float>(n.x()), static_cast<float>(n.y()),
                              static_cast<float>(n.z()));
            for (std::size_t i = 0; i < n_tried; ++i)
              if (tried[i][1] == h[1] && tried[i][2] == h[2] && tried[i][3] == h[3] &&
                  std::abs(tried[i][0] - h[0]) <= 1e-5f * h[0])
                return true;
            tried[n_tried++] = h;
            return false;
          };
          const Vec3 r = Kinv * Vec3(x + 0.5, y + 0.5, 1.0), ray = r.normalized();
          for (const auto& [dx, dy] : kNeighbours) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
            // The neighbour's plane, re-intersected with this pixel's ray.
            const Vec3 n = normal_at(out.normal, xx, yy);
            const double dn = out.depth.at<float>(yy, xx);
            const Vec3 Xn = dn * (Kinv * Vec3(xx + 0.5, yy + 0.5, 1.0));
            const double denom = n.dot(r);
            if (std::abs(denom) < 1e-9) continue;
            const double d = n.dot(Xn) / denom;
            if (!(d > 0) || seen(d, n)) continue;
            consider(d, n);
          }
          Rng rng = seed_of(x, y, it + 1);
          // Depth and normal perturbed apart and together (COLMAP's
          // refinement): a slanted plane's normal improves at a fixed depth.
          for (int k = 0; k < o.perturbations; ++k) {
            const double d = best_d * std::exp(depth_step * (2 * rng.uniform() - 1));
            Vec3 n = normal_at(out.normal, x, y) + normal_step * Vec3(rng.gauss(), rng.gauss(), rng.gauss());
            if (n.norm() < 1e-9) continue;
            n.normalize();
            if (n.dot(ray) > -0.1) continue;
            const double d0 = best_d;
            const Vec3 n0 = normal_at(out.normal, x, y);
            consider(d, n0);
            consider(d0, n);
            consider(d, n);
          }
          // A fresh random plane now and then, so a pixel is never stuck.
          consider(1.0 / (inv_lo + rng.uniform() * (inv_hi - inv_lo)), random_normal(rng, ray));
        }
      });
    }
  }
  return out;
}

std::vector<int> choose_sources(const data::Scene& scene, int ref, int k, double min_angle_deg) {
  const int n = static_cast<int>(scene.cameras.size());
  if (ref < 0 || ref >= n) throw std::invalid_argument("choose_sources: no view " + std::to_string(ref));
  std::vector<double> score(static_cast<std::size_t>(n), 0.0);
  const Vec3 cr = scene.cameras[static_cast<std::size_t>(ref)].centre();
  const double min_rad = min_angle_deg * M_PI / 180, full = 5 * M_PI / 180;
  for (const auto& p : scene.points) {
    bool seen = false;
    for (const auto& o : p.track) seen |= o.view == ref;
    if (!seen) continue;
    for (const auto& o : p.track) {
      if (o.view == ref || o.view < 0 || o.view >= n) continue;
      const Vec3 a = cr - p.X, b = scene.cameras[static_cast<std::size_t>(o.view)].centre() - p.X;
      const double na = a.norm(), nb = b.norm();
      if (na <= 0 || nb <= 0) continue;
      const double angle = std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0));
      if (angle >= min_rad) score[static_cast<std::size_t>(o.view)] += std::min(1.0, angle / full);
    }
  }
  std::vector<int> order;
  for (int v = 0; v < n; ++v)
    if (v != ref) order.push_back(v);
  const bool any = std::any_of(score.begin(), score.end(), [](double s) { return s > 0; });
  const Vec3 zr = scene.cameras[static_cast<std::size_t>(ref)].R.row(2).transpose();
  if (any) {
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return score[a] > score[b]; });
    order.erase(std::remove_if(order.begin(), order.end(), [&](int v) { return score[v] <= 0; }), order.end());
  } else {
    order.erase(std::remove_if(order.begin(), order.end(),
                               [&](int v) { return scene.cameras[static_cast<std::size_t>(v)].R.row(2).dot(zr) <= 0; }),
                order.end());
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return (scene.cameras[static_cast<std::size_t>(a)].centre() - cr).norm() <
             (scene.cameras[static_cast<std::size_t>(b)].centre() - cr).norm();
    });
  }
  if (static_cast<int>(order.size()) > k) order.resize(static_cast<std::size_t>(std::max(0, k)));
  return order;
}

std::pair<double, double> depth_range(const data::Scene& scene, int ref, double margin) {
  const data::Camera& c = scene.cameras.at(static_cast<std::size_t>(ref));
  std::vector<double> z;
  for (const auto& p : scene.points)
    for (const auto& o : p.track)
      if (o.view == ref) {
        const double d = c.to_camera(p.X).z();
        if (d > 0 && std::isfinite(d)) z.push_back(d);
        break;
      }
  if (z.size() < 10) return {0, 0};
  std::sort(z.begin(), z.end());
  const double lo = z[z.size() / 100], hi = z[z.size() - 1 - z.size() / 100];
  return {lo / (1 + margin), hi * (1 + margin)};
}

}  // namespace ibrflow::mvs
