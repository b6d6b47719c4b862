#include "ibrflow/color_harmonize/harmonize.h"

#include "ibrflow/data/stats.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::color_harmonize {
namespace {

struct Obs {
  int view;
  std::array<double, 3> rgb;
  Eigen::Vector2d xy;
};

// Mean colour (R, G, B) of the window around pixel position xy (continuous,
// centres at +0.5), or false when the window leaves the image.
bool sample(const cv::Mat& bgr, const Eigen::Vector2d& xy, int r, std::array<double, 3>& out) {
  const int cx = static_cast<int>(std::floor(xy.x())), cy = static_cast<int>(std::floor(xy.y()));
  if (cx - r < 0 || cy - r < 0 || cx + r >= bgr.cols || cy + r >= bgr.rows) return false;
  double s[3] = {0, 0, 0};
  for (int y = cy - r; y <= cy + r; ++y)
    for (int x = cx - r; x <= cx + r; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      s[0] += p[2], s[1] += p[1], s[2] += p[0];
    }
  const double n = (2.0 * r + 1) * (2.0 * r + 1);
  out = {s[0] / n, s[1] / n, s[2] / n};
  return true;
}

// Huber IRLS of y ~ a x (+ b). False when degenerate (no spread in x).
bool fit(const std::vector<double>& x, const std::vector<double>& y, const HarmonizeOptions& o, ChannelMap& m) {
  double a = 1, b = 0;
  std::vector<double> w(x.size(), 1.0);
  for (int it = 0; it < std::max(1, o.iterations); ++it) {
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      sw += w[i], sx += w[i] * x[i], sy += w[i] * y[i], sxx += w[i] * x[i] * x[i], sxy += w[i] * x[i] * y[i];
    if (o.affine) {
      const double det = sw * sxx - sx * sx;
      if (!(det > 1e-9 * std::max(1.0, sw * sxx))) return false;  // all x alike: no slope
      a = (sw * sxy - sx * sy) / det;
      b = (sy - a * sx) / sw;
    } else {
      if (!(sxx > 1e-9)) return false;  // black everywhere
      a = sxy / sxx;
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double r = std::abs(a * x[i] + b - y[i]);
      w[i] = r <= o.huber ? 1.0 : o.huber / r;
    }
  }
  if (!std::isfinite(a) || !std::isfinite(b)) return false;
  m.gain = a, m.offset = b;
  return true;
}

Spread spread(const std::vector<std::vector<Obs>>& points, std::size_t views, const std::vector<ViewMap>* maps) {
  Spread s;
  std::vector<double> all, sum(views, 0.0);
  std::vector<long> count(views, 0);
  const auto mapped = [&](const Obs& o, int c) {
    if (!maps) return o.rgb[static_cast<std::size_t>(c)];
    const ChannelMap& m = (*maps)[static_cast<std::size_t>(o.view)].rgb[static_cast<std::size_t>(c)];
    return std::clamp(m.gain * o.rgb[static_cast<std::size_t>(c)] + m.offset, 0.0, 255.0);
  };
  for (const auto& p : points)
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        double d = 0;
        for (int c = 0; c < 3; ++c) d += std::abs(mapped(p[i], c) - mapped(p[j], c));
        d /= 3;
        all.push_back(d);
        for (int v : {p[i].view, p[j].view})
          sum[static_cast<std::size_t>(v)] += d, ++count[static_cast<std::size_t>(v)];
      }
  s.pairs = static_cast<long>(all.size());
  for (std::size_t v = 0; v < views; ++v) s.per_view.push_back(count[v] ? sum[v] / static_cast<double>(count[v]) : -1);
  if (all.empty()) return s;
  double total = 0;
  for (double d : all) total += d;
  s.mean = total / static_cast<double>(all.size());
  const std::size_t k = std::min(all.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(all.size())));
  std::nth_element(all.begin(), all.begin() + static_cast<long>(k), all.end());
  s.p95 = all[k];
  return s;
}

// Every point seen by 2 or more views inside their images, with the colour
// each view shows at it.
std::vector<std::vector<Obs>> observations(const data::Scene& scene, const std::vector<cv::Mat>& images, int window) {
  std::vector<std::vector<Obs>> points;
  for (const auto& p : scene.points) {
    std::vector<Obs> obs;
    for (const auto& t : p.track) {
      if (t.view < 0 || static_cast<std::size_t>(t.view) >= images.size()) continue;
      Obs ob{t.view, {}, t.xy};
      if (sample(images[static_cast<std::size_t>(t.view)], t.xy, window, ob.rgb)) obs.push_back(ob);
    }
    if (obs.size() >= 2) points.push_back(std::move(obs));
  }
  return points;
}

}  // namespace

HarmonizeResult harmonize(const data::Scene& scene, const std::vector<cv::Mat>& images, const HarmonizeOptions& o) {
  if (images.size() != scene.cameras.size())
    throw std::invalid_argument("harmonize: " + std::to_string(images.size()) + " images for " +
                                std::to_string(scene.cameras.size()) + " cameras");
  for (std::size_t i = 0; i < images.size(); ++i) {
    const auto& c = scene.cameras[i];
    if (images[i].type() != CV_8UC3 || images[i].cols != c.width || images[i].rows != c.height)
      throw std::invalid_argument("harmonize: the image of camera '" + c.name + "' is not 8-bit BGR of its size");
  }
  if (o.min_points < 2 || !(o.huber > 0) || !(o.max_gain > 1) || o.window < 0 || o.window > 8)
    throw std::invalid_argument(
        "harmonize: min_points >= 2, huber > 0, max_gain > 1 and window in [0, 8] are required");
  const std::size_t V = scene.cameras.size();
  const std::vector<std::vector<Obs>> points = observations(scene, images, o.window);
  HarmonizeResult r;
  r.points = static_cast<long>(points.size());
  r.maps.resize(V);
  // Round by round: per view and channel, the colours it shows after the
  // maps so far (x) and the points' medians of those (y).
  const auto mapped = [&](const Obs& ob, int c) {
    const ChannelMap& m = r.maps[static_cast<std::size_t>(ob.view)].rgb[static_cast<std::size_t>(c)];
    return m.gain * ob.rgb[static_cast<std::size_t>(c)] + m.offset;
  };
  std::vector<bool> refused(V, !o.enabled);
  if (!o.enabled)
    for (auto& m : r.maps) m.note = "harmonization is off (enabled false)";
  for (int round = 0; round < std::max(1, o.rounds); ++round) {
    std::vector<std::array<std::vector<double>, 3>> xs(V), ys(V);
    for (const auto& p : points)
      for (int c = 0; c < 3; ++c) {
        std::vector<double> v;
        for (const auto& ob : p) v.push_back(mapped(ob, c));
        const double m = data::median(std::move(v));
        for (const auto& ob : p) {
          xs[static_cast<std::size_t>(ob.view)][static_cast<std::size_t>(c)].push_back(mapped(ob, c));
          ys[static_cast<std::size_t>(ob.view)][static_cast<std::size_t>(c)].push_back(m);
        }
      }
    for (std::size_t v = 0; v < V; ++v) {
      ViewMap& m = r.maps[v];
      if (refused[v]) continue;
      m.points = static_cast<int>(xs[v][0].size());
      if (m.points < o.min_points) {
        m.note = "sees " + std::to_string(m.points) + " reconstructed points seen by another view (min_points " +
                 std::to_string(o.min_points) + "): keeps its colours";
        refused[v] = true;
        continue;
      }
      std::array<ChannelMap, 3> f;
      bool ok = true;
      for (int c = 0; c < 3 && ok; ++c) {
        ok = fit(xs[v][static_cast<std::size_t>(c)], ys[v][static_cast<std::size_t>(c)], o,
                 f[static_cast<std::size_t>(c)]);
        // The composed gain is what the image gets.
        const double g = f[static_cast<std::size_t>(c)].gain * m.rgb[static_cast<std::size_t>(c)].gain;
        if (ok && (g < 1 / o.max_gain || g > o.max_gain)) ok = false;
      }
      if (!ok) {
        m.note = "its fit is degenerate (no spread of colours, or a gain beyond max_gain): keeps its colours";
        m.rgb = {};
        m.fitted = false;
        refused[v] = true;
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        ChannelMap& cm = m.rgb[static_cast<std::size_t>(c)];
        const ChannelMap& n = f[static_cast<std::size_t>(c)];
        cm = {n.gain * cm.gain, n.gain * cm.offset + n.offset};
      }
      m.fitted = true;
    }
  }
  r.before = spread(points, V, nullptr);
  r.after = spread(points, V, &r.maps);
  if (o.local && o.enabled) {
    r.residuals.resize(V);
    for (const auto& p : points) {
      std::array<double, 3> target{};
      for (int c = 0; c < 3; ++c) {
        std::vector<double> v;
        for (const auto& ob : p) v.push_back(mapped(ob, c));
        target[static_cast<std::size_t>(c)] = data::median(std::move(v));
      }
      for (const auto& ob : p)
        if (r.maps[static_cast<std::size_t>(ob.view)].fitted)
          r.residuals[static_cast<std::size_t>(ob.view)].push_back(
              {ob.xy, {mapped(ob, 0), mapped(ob, 1), mapped(ob, 2)}, target});
    }
  }
  return r;
}

Spread measure_spread(const data::Scene& scene, const std::vector<cv::Mat>& images, int window) {
  return spread(observations(scene, images, window), images.size(), nullptr);
}

cv::Mat apply_map(const cv::Mat& bgr, const ViewMap& m) {
  if (!m.fitted) return bgr.clone();
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3);
  f = f.mul(cv::Scalar(m.rgb[2].gain, m.rgb[1].gain, m.rgb[0].gain)) +
      cv::Scalar(m.rgb[2].offset, m.rgb[1].offset, m.rgb[0].offset);
  cv::Mat out;
  f.convertTo(out, CV_8UC3);  // rounds and saturates
  return out;
}

}  // namespace ibrflow::color_harmonize
