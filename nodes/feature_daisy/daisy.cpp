#include "ibrflow/feature_daisy/daisy.h"

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ibrflow::feature_daisy {
namespace {

void check(const DaisyOptions& o) {
  if (!(o.radius > 0) || !std::isfinite(o.radius))
    throw std::invalid_argument("daisy: radius must be > 0, got " + std::to_string(o.radius));
  if (o.rings < 1 || o.rings > 16) throw std::invalid_argument("daisy: rings must be in [1, 16]");
  if (o.ring_points < 1 || o.ring_points > 64) throw std::invalid_argument("daisy: ring_points must be in [1, 64]");
  if (o.orientations < 2 || o.orientations > 64) throw std::invalid_argument("daisy: orientations must be in [2, 64]");
}

cv::Mat grey01(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("daisy: empty image");
  if (image.depth() != CV_8U && image.depth() != CV_32F)
    throw std::invalid_argument("daisy: the image must be 8-bit or float, got depth " + std::to_string(image.depth()));
  cv::Mat g = image;
  if (g.channels() == 3)
    cv::cvtColor(g, g, cv::COLOR_BGR2GRAY);
  else if (g.channels() == 4)
    cv::cvtColor(g, g, cv::COLOR_BGRA2GRAY);
  else if (g.channels() != 1)
    throw std::invalid_argument("daisy: the image must have 1, 3 or 4 channels");
  cv::Mat f;
  g.convertTo(f, CV_32F, g.depth() == CV_8U ? 1.0 / 255 : 1.0);
  return f;
}

// Ring q's blur (Tola et al.: sigma grows with the ring radius, so the
// histograms of neighbouring points overlap without gaps).
double ring_sigma(const DaisyOptions& o, int q) { return o.radius * (q + 1) / (2.0 * o.rings); }

inline void bilinear(const cv::Mat& layer, double x, double y, int bins, float* h) {
  const double cx = std::clamp(x, 0.0, layer.cols - 1.0), cy = std::clamp(y, 0.0, layer.rows - 1.0);
  const int x0 = std::min(static_cast<int>(cx), std::max(0, layer.cols - 2)),
            y0 = std::min(static_cast<int>(cy), std::max(0, layer.rows - 2));
  const int x1 = std::min(x0 + 1, layer.cols - 1), y1 = std::min(y0 + 1, layer.rows - 1);
  const float fx = static_cast<float>(cx - x0), fy = static_cast<float>(cy - y0);
  const float* a = layer.ptr<float>(y0) + static_cast<std::ptrdiff_t>(x0) * bins;
  const float* b = layer.ptr<float>(y0) + static_cast<std::ptrdiff_t>(x1) * bins;
  const float* c = layer.ptr<float>(y1) + static_cast<std::ptrdiff_t>(x0) * bins;
  const float* d = layer.ptr<float>(y1) + static_cast<std::ptrdiff_t>(x1) * bins;
  for (int k = 0; k < bins; ++k) h[k] = (1 - fy) * ((1 - fx) * a[k] + fx * b[k]) + fy * ((1 - fx) * c[k] + fx * d[k]);
}

}  // namespace

int histogram_count(const DaisyOptions& o) { return 1 + o.rings * o.ring_points; }
int descriptor_size(const DaisyOptions& o) { return histogram_count(o) * o.orientations; }

DaisyLayers compute_layers(const cv::Mat& image, const DaisyOptions& o) {
  check(o);
  const cv::Mat I = grey01(image);
  cv::Mat gx, gy;
  // Central differences of the image as given (Tola et al. take the input
  // as already at the base blur).
  cv::Sobel(I, gx, CV_32F, 1, 0, 1, 0.5, 0, cv::BORDER_REPLICATE);
  cv::Sobel(I, gy, CV_32F, 0, 1, 1, 0.5, 0, cv::BORDER_REPLICATE);
  const int H = o.orientations;
  // The half-rectified directional derivatives, interleaved: layer q's
  // histogram at a pixel is then H contiguous floats.
  cv::Mat g(I.size(), CV_32FC(H));
  std::vector<float> c(static_cast<std::size_t>(H)), s(static_cast<std::size_t>(H));
  for (int k = 0; k < H; ++k)
    c[static_cast<std::size_t>(k)] = static_cast<float>(std::cos(2 * M_PI * k / H)),
    s[static_cast<std::size_t>(k)] = static_cast<float>(std::sin(2 * M_PI * k / H));
  tbb::parallel_for(0, I.rows, [&](int y) {
    const float* px = gx.ptr<float>(y);
    const float* py = gy.ptr<float>(y);
    float* out = g.ptr<float>(y);
    for (int x = 0; x < I.cols; ++x, out += H)
      for (int k = 0; k < H; ++k)
        out[k] = std::max(0.0f, c[static_cast<std::size_t>(k)] * px[x] + s[static_cast<std::size_t>(k)] * py[x]);
  });
  DaisyLayers d;
  d.options = o;
  // Each ring blurs the previous one by the sigma still missing.
  double have = 0;
  for (int q = 0; q < o.rings; ++q) {
    const double want = ring_sigma(o, q), step = std::sqrt(want * want - have * have);
    cv::Mat layer;
    cv::GaussianBlur(q == 0 ? g : d.layers.back(), layer, {0, 0}, step, step, cv::BORDER_REPLICATE);
    d.layers.push_back(layer);
    have = want;
  }
  return d;
}

void descriptor(const DaisyLayers& d, double x, double y, int rotation_bins, float* out) {
  const DaisyOptions& o = d.options;
  const int H = o.orientations;
  if (d.layers.empty()) throw std::invalid_argument("daisy: no layers");
  const int shift = ((rotation_bins % H) + H) % H;
  const double phi = 2 * M_PI * rotation_bins / H;
  float h[64];
  const auto put = [&](int index, const cv::Mat& layer, double px, double py) {
    bilinear(layer, px, py, H, h);
    float* dst = out + static_cast<std::ptrdiff_t>(index) * H;
    float sum = 0;
    for (int k = 0; k < H; ++k) sum += (dst[k] = h[(k + shift) % H]);
    // A flat patch has no gradient to share out: its histogram stays 0.
    if (sum > 1e-12f)
      for (int k = 0; k < H; ++k) dst[k] /= sum;
  };
  put(0, d.layers[0], x, y);
  int index = 1;
  for (int q = 0; q < o.rings; ++q) {
    const double r = o.radius * (q + 1) / o.rings;
    for (int t = 0; t < o.ring_points; ++t) {
      const double a = 2 * M_PI * t / o.ring_points + phi;
      put(index++, d.layers[static_cast<std::size_t>(q)], x + r * std::cos(a), y + r * std::sin(a));
    }
  }
}

double chi2_distance(const float* a, const float* b, const DaisyOptions& o) {
  const int n = histogram_count(o), H = o.orientations;
  double total = 0;
  for (int i = 0; i < n * H; ++i) {
    const double s = static_cast<double>(a[i]) + b[i];
    if (s > 0) total += (a[i] - b[i]) * static_cast<double>(a[i] - b[i]) / s;
  }
  return 0.5 * total / n;
}

}  // namespace ibrflow::feature_daisy
