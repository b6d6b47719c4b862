#include "ibrflow/cad_database/hog.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::cad_database {

HogMap hog(const cv::Mat& image, int cell) {
  if (cell < 2) throw std::invalid_argument("hog: cell must be >= 2 px");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    throw std::invalid_argument("hog: an 8-bit grey or colour image is required");
  HogMap m;
  m.cell = cell;
  m.rows = image.rows / cell;
  m.cols = image.cols / cell;
  if (m.rows <= 0 || m.cols <= 0) {
    m.rows = m.cols = 0;
    return m;
  }
  const int W = image.cols, H = image.rows, ch = image.channels();
  std::vector<float> hist(static_cast<std::size_t>(m.rows) * m.cols * kHogBins, 0.0f);
  constexpr double kPi = 3.14159265358979323846;
  const double bin_width = kPi / kHogBins;
  for (int y = 0; y < H; ++y) {
    const auto* up = image.ptr<std::uint8_t>(std::max(y - 1, 0));
    const auto* row = image.ptr<std::uint8_t>(y);
    const auto* down = image.ptr<std::uint8_t>(std::min(y + 1, H - 1));
    const double cy = (y + 0.5) / cell - 0.5;
    const int r0 = static_cast<int>(std::floor(cy));
    const double wy = cy - r0;
    for (int x = 0; x < W; ++x) {
      const int xl = std::max(x - 1, 0), xr = std::min(x + 1, W - 1);
      double gx = 0, gy = 0, best = -1;
      for (int c = 0; c < ch; ++c) {
        const double dx = double(row[xr * ch + c]) - row[xl * ch + c];
        const double dy = double(down[x * ch + c]) - up[x * ch + c];
        const double mag = dx * dx + dy * dy;
        if (mag > best) best = mag, gx = dx, gy = dy;
      }
      const double mag = std::sqrt(best);
      if (mag == 0) continue;
      double angle = std::atan2(gy, gx);
      if (angle < 0) angle += kPi;
      if (angle >= kPi) angle -= kPi;
      const double b = angle / bin_width - 0.5;
      const int b0 = static_cast<int>(std::floor(b));
      const double wb = b - b0;
      const int bins[2] = {(b0 + kHogBins) % kHogBins, (b0 + 1) % kHogBins};
      const double cx = (x + 0.5) / cell - 0.5;
      const int c0 = static_cast<int>(std::floor(cx));
      const double wx = cx - c0;
      for (int dr = 0; dr < 2; ++dr) {
        const int r = r0 + dr;
        if (r < 0 || r >= m.rows) continue;
        const double wr = dr ? wy : 1 - wy;
        for (int dc = 0; dc < 2; ++dc) {
          const int c = c0 + dc;
          if (c < 0 || c >= m.cols) continue;
          const double w = mag * wr * (dc ? wx : 1 - wx);
          float* h = hist.data() + (static_cast<std::size_t>(r) * m.cols + c) * kHogBins;
          h[bins[0]] += static_cast<float>(w * (1 - wb));
          h[bins[1]] += static_cast<float>(w * wb);
        }
      }
    }
  }
  // Energy per cell, then per 2x2 block; blocks reaching past the border use
  // the border cells again.
  std::vector<double> energy(static_cast<std::size_t>(m.rows) * m.cols, 0.0);
  for (std::size_t i = 0; i < energy.size(); ++i)
    for (int k = 0; k < kHogBins; ++k) energy[i] += double(hist[i * kHogBins + k]) * hist[i * kHogBins + k];
  const auto e = [&](int r, int c) {
    r = std::clamp(r, 0, m.rows - 1);
    c = std::clamp(c, 0, m.cols - 1);
    return energy[static_cast<std::size_t>(r) * m.cols + c];
  };
  const auto block = [&](int r, int c) { return e(r, c) + e(r + 1, c) + e(r, c + 1) + e(r + 1, c + 1); };
  m.data.assign(static_cast<std::size_t>(m.rows) * m.cols * kHogDims, 0.0f);
  constexpr double kEps = 1e-4;  // keeps flat regions at zero instead of amplifying noise
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      const float* h = hist.data() + (static_cast<std::size_t>(r) * m.cols + c) * kHogBins;
      float* out = m.data.data() + (static_cast<std::size_t>(r) * m.cols + c) * kHogDims;
      const double norms[4] = {block(r - 1, c - 1), block(r - 1, c), block(r, c - 1), block(r, c)};
      for (int k = 0; k < 4; ++k) {
        const double n = 1.0 / std::sqrt(norms[k] + kEps);
        for (int b = 0; b < kHogBins; ++b) out[k * kHogBins + b] = static_cast<float>(std::min(h[b] * n, 0.2));
      }
    }
  return m;
}

std::vector<float> hog_window(const HogMap& m, int r0, int c0, int rows, int cols) {
  std::vector<float> v(static_cast<std::size_t>(std::max(rows, 0)) * std::max(cols, 0) * kHogDims, 0.0f);
  for (int r = 0; r < rows; ++r) {
    const int mr = r0 + r;
    if (mr < 0 || mr >= m.rows) continue;
    for (int c = 0; c < cols; ++c) {
      const int mc = c0 + c;
      if (mc < 0 || mc >= m.cols) continue;
      std::copy_n(m.at(mr, mc), kHogDims, v.data() + (static_cast<std::size_t>(r) * cols + c) * kHogDims);
    }
  }
  return v;
}

void normalise_l2(std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += double(x) * x;
  if (s <= 0 || !std::isfinite(s)) return;
  const float k = static_cast<float>(1.0 / std::sqrt(s));
  for (float& x : v) x *= k;
}

}  // namespace ibrflow::cad_database
