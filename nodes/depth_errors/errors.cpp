#include "ibrflow/depth_errors/errors.h"

#include "ibrflow/depth_errors/expansion.h"

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ibrflow::depth_errors {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using feature_daisy::DaisyLayers;

void check(const std::vector<ErrorView>& views, const ErrorOptions& o) {
  if (views.size() < 2)
    throw std::invalid_argument("depth errors: " + std::to_string(views.size()) +
                                " view(s): photo-consistency needs 2 or more");
  if (views.size() > 255) throw std::invalid_argument("depth errors: more than 255 views");
  if (!(o.sigma > 0 && o.sigma < 1)) throw std::invalid_argument("depth errors: sigma must be in (0, 1)");
  if (!(o.lambda_single >= 0) || !(o.lambda_multi >= 0) || !(o.gamma_colour >= 0) || !(o.gamma_depth >= 0))
    throw std::invalid_argument("depth errors: lambdas and gammas must be >= 0");
  if (!(o.consistency_tau > 0)) throw std::invalid_argument("depth errors: consistency_tau must be > 0");
  if (!(o.depth_tolerance > 0)) throw std::invalid_argument("depth errors: depth_tolerance must be > 0");
  if (o.search_steps < 0 || o.search_views < 1 || !(o.search_front > 0) || !(o.search_back > 0 && o.search_back < 1))
    throw std::invalid_argument(
        "depth errors: search_steps must be >= 0, search_views >= 1, search_front > 0 and search_back in (0, 1)");
  const feature_daisy::DaisyOptions* first = nullptr;
  for (const auto& v : views) {
    const std::string at = "depth errors: view '" + v.camera.name + "'";
    const cv::Size size(v.camera.width, v.camera.height);
    if (v.depth.type() != CV_32F || v.depth.size() != size)
      throw std::invalid_argument(at + ": depth is not CV_32F of its camera's size");
    if (v.guide.type() != CV_32FC3 || v.guide.size() != size)
      throw std::invalid_argument(at + ": guide is not CV_32FC3 of its camera's size");
    if (!v.daisy || v.daisy->layers.empty()) throw std::invalid_argument(at + ": no DAISY layers");
    if (v.daisy->width() != v.daisy_camera.width || v.daisy->height() != v.daisy_camera.height)
      throw std::invalid_argument(at + ": DAISY layers are not the size of their camera");
    const auto& d = v.daisy->options;
    if (first &&
        (d.rings != first->rings || d.ring_points != first->ring_points || d.orientations != first->orientations))
      throw std::invalid_argument(at + ": DAISY options differ from the first view's");
    first = &d;
  }
}

struct Geometry {
  Eigen::Matrix3d Kinv;
  Vector3d centre;
};

// The point's descriptor in view v, or false when it projects off the layers.
bool describe(const ErrorView& v, const Vector3d& X, float* out) {
  Vector2d px;
  if (!v.daisy_camera.project(X, px)) return false;
  if (px.x() < 0 || px.y() < 0 || px.x() > v.daisy_camera.width || px.y() > v.daisy_camera.height) return false;
  feature_daisy::descriptor(*v.daisy, px.x() - 0.5, px.y() - 0.5, 0, out);
  return true;
}

// The pixel of view v where X lands and whether v's depth there agrees.
bool sees(const ErrorView& v, const Vector3d& X, double tolerance, int& px, int& py) {
  Vector2d p;
  double z = 0;
  if (!v.camera.project(X, p, &z) || !(z > 0)) return false;
  px = static_cast<int>(std::floor(p.x())), py = static_cast<int>(std::floor(p.y()));
  if (px < 0 || py < 0 || px >= v.camera.width || py >= v.camera.height) return false;
  const float zn = v.depth.at<float>(py, px);
  return zn > 0 && std::abs(zn - z) <= tolerance * z;
}

double ray_cosine(const Vector3d& X, const Vector3d& a, const Vector3d& b) {
  const Vector3d u = a - X, w = b - X;
  const double nu = u.norm(), nw = w.norm();
  return nu > 0 && nw > 0 ? std::max(0.0, u.dot(w) / (nu * nw)) : 0.0;
}

double colour_weight(const cv::Vec3f& a, const cv::Vec3f& b, double gamma) {
  const cv::Vec3f d = a - b;
  return std::exp(-gamma * static_cast<double>(d.dot(d)));
}

struct Link {
  int view, x, y;
};

// The cosine-weighted mean chi-square distance between this view's
// descriptor and those of `others` at the point of depth z on the pixel's
// ray; -1 when no other view describes it.
double consistency_at(const std::vector<ErrorView>& views, const std::vector<Geometry>& geo, int m, const Vector3d& ray,
                      double z, const float* own, const std::vector<int>& others, float* buf) {
  const ErrorView& vm = views[static_cast<std::size_t>(m)];
  const Vector3d X = vm.camera.R.transpose() * (z * ray - vm.camera.t);
  double sw = 0, s = 0;
  for (int n : others) {
    if (!describe(views[static_cast<std::size_t>(n)], X, buf)) continue;
    const double w = ray_cosine(X, geo[static_cast<std::size_t>(m)].centre, geo[static_cast<std::size_t>(n)].centre);
    sw += w, s += w * feature_daisy::chi2_distance(own, buf, vm.daisy->options);
  }
  return sw > 0 ? s / sw : -1;
}

struct Search {
  double at = -1, front = -1, front_z = -1, back = -1, back_z = -1;
};

// Depths along the ray, evenly spaced in inverse depth, against the nearest
// views that see the checked point's pixel footprint (visibility unknown).
Search search_ray(const std::vector<ErrorView>& views, const std::vector<Geometry>& geo, int m,
                  const std::vector<int>& near, const Vector3d& ray, double z, const float* own, const ErrorOptions& o,
                  float* buf) {
  const ErrorView& vm = views[static_cast<std::size_t>(m)];
  const Vector3d X = vm.camera.R.transpose() * (z * ray - vm.camera.t);
  std::vector<int> others;
  for (int n : near) {
    if (static_cast<int>(others.size()) >= o.search_views) break;
    if (n != m && describe(views[static_cast<std::size_t>(n)], X, buf)) others.push_back(n);
  }
  Search s;
  if (others.empty()) return s;
  s.at = consistency_at(views, geo, m, ray, z, own, others, buf);
  // Costs at steps 0 (the checked depth) .. search_steps on each side; the
  // best step is refined by a parabola through its neighbours (in inverse
  // depth, where the steps are even), so the depth found is not held to the
  // grid.
  const int S = o.search_steps;
  for (int side = 0; side < 2; ++side) {
    const double range = side == 0 ? o.search_front : -o.search_back;
    std::vector<double> c(static_cast<std::size_t>(S) + 1, -1);
    c[0] = s.at;
    int best = -1;
    for (int k = 1; k <= S; ++k) {
      c[static_cast<std::size_t>(k)] = consistency_at(views, geo, m, ray, z / (1 + range * k / S), own, others, buf);
      if (c[static_cast<std::size_t>(k)] >= 0 &&
          (best < 0 || c[static_cast<std::size_t>(k)] < c[static_cast<std::size_t>(best)]))
        best = k;
    }
    if (best < 0) continue;
    double step = best;
    if (best < S) {
      const double a = c[static_cast<std::size_t>(best) - 1], b = c[static_cast<std::size_t>(best)],
                   d = c[static_cast<std::size_t>(best) + 1];
      const double curve = a - 2 * b + d;
      if (a >= 0 && d >= 0 && curve > 1e-12) step += std::clamp(0.5 * (a - d) / curve, -0.5, 0.5);
    }
    const double zk = z / (1 + range * step / S);
    (side == 0 ? s.front : s.back) = c[static_cast<std::size_t>(best)];
    (side == 0 ? s.front_z : s.back_z) = zk;
  }
  return s;
}

}  // namespace

const char* label_name(int label) {
  switch (label) {
    case kReconstructed:
      return "reconstructed";
    case kMissingOccluder:
      return "missing_occluder";
    case kExtraOccluder:
      return "extra_occluder";
    case kNoGeometry:
      return "no_geometry";
    default:
      return "unknown";
  }
}

ErrorResult label_depth_errors(const std::vector<ErrorView>& views, const ErrorOptions& o,
                               const std::function<void()>& check_cancel) {
  check(views, o);
  const int V = static_cast<int>(views.size());
  const int dsize = feature_daisy::descriptor_size(views[0].daisy->options);
  std::vector<Geometry> geo(static_cast<std::size_t>(V));
  std::vector<long> offset(static_cast<std::size_t>(V) + 1, 0);
  for (int v = 0; v < V; ++v) {
    const auto& c = views[static_cast<std::size_t>(v)].camera;
    geo[static_cast<std::size_t>(v)] = {c.K().inverse(), c.centre()};
    offset[static_cast<std::size_t>(v) + 1] =
        offset[static_cast<std::size_t>(v)] + static_cast<long>(c.width) * c.height;
  }
  ErrorResult result;
  result.views.resize(static_cast<std::size_t>(V));
  PottsMrf mrf;
  mrf.nodes = static_cast<int>(offset.back());
  mrf.labels = kErrorLabels;
  mrf.unary.assign(static_cast<std::size_t>(mrf.nodes) * kErrorLabels, 0.0);
  std::vector<std::vector<std::vector<Link>>> links(static_cast<std::size_t>(V));
  // Chi-square distances of blurred DAISY histograms are small in absolute
  // terms (under 1e-3 for a match, 1e-2 to 1e-1 for a mismatch), so they
  // are mapped to rho = 1 - exp(-d / consistency_tau) in [0, 1), where
  // sigma applies (unknown d: sigma).
  const auto rho = [&](double d) { return d < 0 ? o.sigma : 1 - std::exp(-d / o.consistency_tau); };
  for (int m = 0; m < V; ++m) {
    if (check_cancel) check_cancel();
    const ErrorView& vm = views[static_cast<std::size_t>(m)];
    const int W = vm.camera.width, H = vm.camera.height;
    ErrorViewResult& r = result.views[static_cast<std::size_t>(m)];
    r.d = cv::Mat(H, W, CV_32F, cv::Scalar(-1));
    r.d_star = cv::Mat(H, W, CV_32F, cv::Scalar(-1));
    r.seen_by = cv::Mat(H, W, CV_8U, cv::Scalar(0));
    for (cv::Mat* mp : {&r.front, &r.front_z, &r.back, &r.back_z}) *mp = cv::Mat(H, W, CV_32F, cv::Scalar(-1));
    // Multi-view links only when they are weighted: one vector per pixel.
    const bool linking = o.lambda_multi > 0 && o.multi_links > 0;
    if (linking) links[static_cast<std::size_t>(m)].assign(static_cast<std::size_t>(W) * H, {});
    // Views by distance from this one: the multi-view links take the nearest.
    std::vector<int> near(static_cast<std::size_t>(V));
    std::iota(near.begin(), near.end(), 0);
    std::stable_sort(near.begin(), near.end(), [&](int a, int b) {
      return (geo[static_cast<std::size_t>(a)].centre - geo[static_cast<std::size_t>(m)].centre).norm() <
             (geo[static_cast<std::size_t>(b)].centre - geo[static_cast<std::size_t>(m)].centre).norm();
    });
    tbb::parallel_for(0, H, [&](int y) {
      std::vector<float> desc(static_cast<std::size_t>(V) * dsize), own(static_cast<std::size_t>(dsize));
      std::vector<int> seen;
      for (int x = 0; x < W; ++x) {
        double* u =
            &mrf.unary[static_cast<std::size_t>(offset[static_cast<std::size_t>(m)] + y * W + x) * kErrorLabels];
        const float z = vm.depth.at<float>(y, x);
        if (!(z > 0)) {
          u[0] = u[1] = u[2] = kForbidden, u[3] = 0;
          continue;
        }
        u[3] = kForbidden;  // the data terms follow once the scale of d is known
        const Vector3d ray = geo[static_cast<std::size_t>(m)].Kinv * Vector3d(x + 0.5, y + 0.5, 1);
        const Vector3d X = vm.camera.R.transpose() * (z * ray - vm.camera.t);
        seen.clear();
        std::vector<Link>* lk =
            linking ? &links[static_cast<std::size_t>(m)][static_cast<std::size_t>(y * W + x)] : nullptr;
        for (int n : near) {
          if (n == m) continue;
          int px = 0, py = 0;
          if (!sees(views[static_cast<std::size_t>(n)], X, o.depth_tolerance, px, py)) continue;
          if (!describe(views[static_cast<std::size_t>(n)], X, &desc[static_cast<std::size_t>(n) * dsize])) continue;
          seen.push_back(n);
          if (lk && static_cast<int>(lk->size()) < o.multi_links) lk->push_back({n, px, py});
        }
        const bool described = describe(vm, X, own.data());
        double d = -1, d_star = 1;  // unknown: reconstructed and extra tie, missing cannot win
        if (described && !seen.empty()) {
          double sw = 0, s = 0;
          for (int n : seen) {
            const double w =
                ray_cosine(X, geo[static_cast<std::size_t>(m)].centre, geo[static_cast<std::size_t>(n)].centre);
            sw += w, s += w * feature_daisy::chi2_distance(own.data(), &desc[static_cast<std::size_t>(n) * dsize],
                                                           vm.daisy->options);
          }
          if (sw > 0) d = s / sw;
          // d*: the other views among themselves. The thesis takes the view
          // nearest this one as the reference (m'); near views see a missing
          // occluder in front of the point too, so every view of N is tried
          // as the reference and the best agreeing one kept.
          for (std::size_t a = 0; a < seen.size() && seen.size() > 1; ++a) {
            const int ref = seen[a];
            double sw2 = 0, s2 = 0;
            for (std::size_t k = 0; k < seen.size(); ++k) {
              if (k == a) continue;
              const int n = seen[k];
              const double w =
                  ray_cosine(X, geo[static_cast<std::size_t>(ref)].centre, geo[static_cast<std::size_t>(n)].centre);
              sw2 += w,
                  s2 += w * feature_daisy::chi2_distance(&desc[static_cast<std::size_t>(ref) * dsize],
                                                         &desc[static_cast<std::size_t>(n) * dsize], vm.daisy->options);
            }
            if (sw2 > 0) d_star = std::min(d_star, s2 / sw2);
          }
        }
        if (described && o.search_steps > 0 && (d < 0 || rho(d) >= o.search_gate)) {
          const Search sr = search_ray(views, geo, m, near, ray, z, own.data(), o, desc.data());
          if (d < 0) d = sr.at;  // nobody sees the point: judge it by the nearest views
          r.front.at<float>(y, x) = static_cast<float>(sr.front),
                               r.front_z.at<float>(y, x) = static_cast<float>(sr.front_z);
          r.back.at<float>(y, x) = static_cast<float>(sr.back),
                              r.back_z.at<float>(y, x) = static_cast<float>(sr.back_z);
        }
        r.d.at<float>(y, x) = static_cast<float>(d);
        r.d_star.at<float>(y, x) = static_cast<float>(d_star);
        r.seen_by.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(seen.size());
      }
    });
  }
  // The median of d is reported, to set consistency_tau on other material.
  std::vector<float> all_d;
  for (const auto& r : result.views)
    for (int i = 0; i < r.d.rows * r.d.cols; ++i)
      if (reinterpret_cast<const float*>(r.d.data)[i] >= 0)
        all_d.push_back(reinterpret_cast<const float*>(r.d.data)[i]);
  if (!all_d.empty()) {
    std::nth_element(all_d.begin(), all_d.begin() + static_cast<long>(all_d.size() / 2), all_d.end());
    result.median_d = all_d[all_d.size() / 2];
  }
  for (int m = 0; m < V; ++m) {
    const ErrorViewResult& r = result.views[static_cast<std::size_t>(m)];
    for (int i = 0; i < r.d.rows * r.d.cols; ++i) {
      double* u = &mrf.unary[static_cast<std::size_t>(offset[static_cast<std::size_t>(m)] + i) * kErrorLabels];
      if (u[3] == 0) continue;  // no geometry: already forced
      const float d = reinterpret_cast<const float*>(r.d.data)[i],
                  ds = reinterpret_cast<const float*>(r.d_star.data)[i];
      const bool known = d >= 0;
      const double rd = known ? rho(d) : o.sigma;
      u[0] = std::exp((rd - 1) / o.sigma);
      // Eq. 5.6 takes rho = d* for label 1; on a surface every view agrees
      // on, d* is as low as d and the two labels would tie. "The others agree
      // *and this view does not*": the larger of rho(d*) and 1 - rho(d). The
      // search's best depth in front (behind) is read the same way.
      double r1 = known && ds >= 0 && ds < 1 ? std::max(rho(ds), 1 - rd) : 1.0, r2 = o.sigma;
      const float fr = reinterpret_cast<const float*>(r.front.data)[i],
                  bk = reinterpret_cast<const float*>(r.back.data)[i];
      if (known && fr >= 0) r1 = std::min(r1, std::max(rho(fr), 1 - rd));
      if (known && bk >= 0) r2 = std::min(r2, std::max(rho(bk), 1 - rd));
      u[1] = std::exp((r1 - 1) / o.sigma);
      u[2] = std::exp((r2 - 1) / o.sigma);
    }
  }
  // Smoothness: Eq. 5.7 within a view, without the depth weight between views.
  for (int m = 0; m < V; ++m) {
    const ErrorView& vm = views[static_cast<std::size_t>(m)];
    const int W = vm.camera.width, H = vm.camera.height;
    const auto node = [&](int v, int x, int y) {
      return static_cast<int>(offset[static_cast<std::size_t>(v)] +
                              y * views[static_cast<std::size_t>(v)].camera.width + x);
    };
    const auto depth_weight = [&](float a, float b) {
      if (!(a > 0) || !(b > 0)) return 1.0;
      const double rel = (a - b) / std::max(a, b);
      return std::exp(-o.gamma_depth * rel * rel);
    };
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const cv::Vec3f& g = vm.guide.at<cv::Vec3f>(y, x);
        const float z = vm.depth.at<float>(y, x);
        if (o.lambda_single > 0) {
          if (x + 1 < W)
            mrf.edges.push_back({node(m, x, y), node(m, x + 1, y),
                                 o.lambda_single * depth_weight(z, vm.depth.at<float>(y, x + 1)) *
                                     colour_weight(g, vm.guide.at<cv::Vec3f>(y, x + 1), o.gamma_colour)});
          if (y + 1 < H)
            mrf.edges.push_back({node(m, x, y), node(m, x, y + 1),
                                 o.lambda_single * depth_weight(z, vm.depth.at<float>(y + 1, x)) *
                                     colour_weight(g, vm.guide.at<cv::Vec3f>(y + 1, x), o.gamma_colour)});
        }
        if (!links[static_cast<std::size_t>(m)].empty())
          for (const Link& l : links[static_cast<std::size_t>(m)][static_cast<std::size_t>(y * W + x)])
            mrf.edges.push_back(
                {node(m, x, y), node(l.view, l.x, l.y),
                 o.lambda_multi * colour_weight(g,
                                                views[static_cast<std::size_t>(l.view)].guide.at<cv::Vec3f>(l.y, l.x),
                                                o.gamma_colour)});
      }
  }
  if (check_cancel) check_cancel();
  ExpansionStats st;
  const std::vector<int> labels = alpha_expansion(mrf, {}, o.max_cycles, &st);
  result.energy_initial = st.initial_energy;
  result.energy_final = st.final_energy;
  result.cycles = st.cycles;
  result.nodes = mrf.nodes;
  result.edges = static_cast<long>(mrf.edges.size());
  for (int m = 0; m < V; ++m) {
    const ErrorView& vm = views[static_cast<std::size_t>(m)];
    cv::Mat& L = result.views[static_cast<std::size_t>(m)].labels;
    L = cv::Mat(vm.camera.height, vm.camera.width, CV_8U);
    for (int i = 0; i < vm.camera.width * vm.camera.height; ++i)
      L.data[i] = static_cast<std::uint8_t>(labels[static_cast<std::size_t>(offset[static_cast<std::size_t>(m)] + i)]);
  }
  return result;
}

}  // namespace ibrflow::depth_errors
