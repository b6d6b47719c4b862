#include "ibrflow/segment_slic/slic.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/slic.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

namespace ibrflow::segment_slic {

std::optional<SlicAlgorithm> slic_algorithm_from_string(std::string_view s) {
  if (s == "slic") return SlicAlgorithm::Slic;
  if (s == "slico") return SlicAlgorithm::Slico;
  if (s == "mslic") return SlicAlgorithm::Mslic;
  return std::nullopt;
}

std::string_view to_string(SlicAlgorithm a) {
  switch (a) {
    case SlicAlgorithm::Slic:
      return "slic";
    case SlicAlgorithm::Slico:
      return "slico";
    case SlicAlgorithm::Mslic:
      return "mslic";
  }
  return "?";
}

int slic_region_size(cv::Size size, const SlicParams& p) {
  const int side = std::min(size.width, size.height);
  if (side < 1) return 1;
  double s = p.region_size;
  if (!p.by_size) {
    const double pixels = static_cast<double>(size.width) * static_cast<double>(size.height);
    s = std::sqrt(pixels / std::max(1, p.count));
  }
  return std::clamp(static_cast<int>(std::lround(s)), 1, side);
}

int compact_labels(cv::Mat& labels) {
  CV_Assert(labels.type() == CV_32S);
  std::unordered_map<int, int> map;
  int last_in = std::numeric_limits<int>::min(), last_out = -1;
  for (int y = 0; y < labels.rows; ++y) {
    int* row = labels.ptr<int>(y);
    for (int x = 0; x < labels.cols; ++x) {
      // Labels come in runs along rows: skip the hash lookup inside a run.
      if (row[x] != last_in) {
        last_in = row[x];
        last_out = map.try_emplace(last_in, static_cast<int>(map.size())).first->second;
      }
      row[x] = last_out;
    }
  }
  return static_cast<int>(map.size());
}

namespace {

cv::Mat to_bgr8(const cv::Mat& in) {
  if (in.empty() || in.depth() != CV_8U) throw std::invalid_argument("segment_slic: need a non-empty 8-bit image");
  cv::Mat out;
  switch (in.channels()) {
    case 1:
      cv::cvtColor(in, out, cv::COLOR_GRAY2BGR);
      break;
    case 3:
      out = in;
      break;
    case 4:
      cv::cvtColor(in, out, cv::COLOR_BGRA2BGR);
      break;
    default:
      throw std::invalid_argument("segment_slic: need 1, 3 or 4 channels");
  }
  return out;
}

cv::Mat pixel_labels(cv::Size size) {
  cv::Mat L(size, CV_32S);
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x) L.at<int>(y, x) = y * L.cols + x;
  return L;
}

int opencv_algorithm(SlicAlgorithm a) {
  switch (a) {
    case SlicAlgorithm::Slic:
      return cv::ximgproc::SLIC;
    case SlicAlgorithm::Slico:
      return cv::ximgproc::SLICO;
    case SlicAlgorithm::Mslic:
      return cv::ximgproc::MSLIC;
  }
  return cv::ximgproc::SLICO;
}

}  // namespace

data::SuperpixelView segment(const cv::Mat& image, const SlicParams& p) {
  const cv::Mat bgr = to_bgr8(image);
  const int S = slic_region_size(bgr.size(), p);
  SlicAlgorithm algo = p.algorithm;
  // OpenCV 4.6's MSLIC segfaults on images less than about two grid steps
  // across (found by sweeping small sizes); keep three, else use SLICO.
  if (algo == SlicAlgorithm::Mslic && 3 * S > std::min(bgr.cols, bgr.rows)) algo = SlicAlgorithm::Slico;
  cv::Mat labels;
  if (S <= 1) {
    // As many superpixels as pixels were asked for: SLIC cannot do better
    // than one per pixel, and with S = 1 its connectivity pass misbehaves.
    labels = pixel_labels(bgr.size());
  } else {
    cv::Mat src;  // never blur into `bgr`: it may share the caller's pixels
    if (p.blur)
      cv::GaussianBlur(bgr, src, {3, 3}, 0);
    else
      src = bgr;
    cv::Mat lab;
    cv::cvtColor(src, lab, cv::COLOR_BGR2Lab);
    auto slic = cv::ximgproc::createSuperpixelSLIC(lab, opencv_algorithm(algo), S, static_cast<float>(p.ruler));
    slic->iterate(std::max(1, p.iterations));
    if (p.min_size_percent > 0) slic->enforceLabelConnectivity(p.min_size_percent);
    slic->getLabels(labels);
  }
  // Connectivity merging leaves gaps in the ids.
  const int k = compact_labels(labels);
  return superpixel_features(bgr, labels, k, p.hist_bins);
}

data::SuperpixelView superpixel_features(const cv::Mat& image, const cv::Mat& labels, int count, int hist_bins) {
  const cv::Mat bgr = to_bgr8(image);
  CV_Assert(labels.type() == CV_32S && labels.size() == bgr.size() && count >= 1);
  const int bins = std::max(1, hist_bins);
  cv::Mat lab;
  cv::cvtColor(bgr, lab, cv::COLOR_BGR2Lab);

  const auto K = static_cast<std::size_t>(count);
  struct Acc {
    long long n = 0;
    double sx = 0, sy = 0, sl[3] = {0, 0, 0};
    int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max(), x1 = -1, y1 = -1;
  };
  std::vector<Acc> acc(K);
  std::vector<std::uint32_t> hist(K * 3 * static_cast<std::size_t>(bins), 0);
  std::vector<std::vector<int>> nb(K);
  auto link = [&](int a, int b) {
    // Borders run for many pixels: skip repeats of the last pair cheaply.
    auto& va = nb[static_cast<std::size_t>(a)];
    if (va.empty() || va.back() != b) va.push_back(b);
    auto& vb = nb[static_cast<std::size_t>(b)];
    if (vb.empty() || vb.back() != a) vb.push_back(a);
  };
  for (int y = 0; y < labels.rows; ++y) {
    const int* row = labels.ptr<int>(y);
    const int* below = y + 1 < labels.rows ? labels.ptr<int>(y + 1) : nullptr;
    const cv::Vec3b* c = lab.ptr<cv::Vec3b>(y);
    for (int x = 0; x < labels.cols; ++x) {
      const int id = row[x];
      CV_Assert(id >= 0 && id < count);
      Acc& a = acc[static_cast<std::size_t>(id)];
      ++a.n;
      a.sx += x + 0.5;
      a.sy += y + 0.5;
      a.x0 = std::min(a.x0, x), a.x1 = std::max(a.x1, x);
      a.y0 = std::min(a.y0, y), a.y1 = std::max(a.y1, y);
      std::uint32_t* h = &hist[static_cast<std::size_t>(id) * 3 * static_cast<std::size_t>(bins)];
      for (int ch = 0; ch < 3; ++ch) {
        a.sl[ch] += c[x][ch];
        ++h[ch * bins + c[x][ch] * bins / 256];
      }
      if (x + 1 < labels.cols && row[x + 1] != id) link(id, row[x + 1]);
      if (below && below[x] != id) link(id, below[x]);
    }
  }

  data::SuperpixelView v;
  v.labels = labels.clone();
  v.superpixels.resize(K);
  for (std::size_t k = 0; k < K; ++k) {
    const Acc& a = acc[k];
    data::Superpixel& s = v.superpixels[k];
    s.id = static_cast<int>(k);
    s.pixels = static_cast<int>(a.n);
    s.hist.assign(3 * static_cast<std::size_t>(bins), 0.0f);
    auto& n = nb[k];
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    s.neighbours = std::move(n);
    if (a.n == 0) continue;  // an id without pixels keeps zero features
    const double inv = 1.0 / static_cast<double>(a.n);
    s.centroid = {a.sx * inv, a.sy * inv};
    s.bbox = cv::Rect(a.x0, a.y0, a.x1 - a.x0 + 1, a.y1 - a.y0 + 1);
    // OpenCV's 8-bit Lab stores L * 255/100 and a, b offset by 128.
    s.mean_lab = {a.sl[0] * inv * 100.0 / 255.0, a.sl[1] * inv - 128.0, a.sl[2] * inv - 128.0};
    const std::uint32_t* h = &hist[k * 3 * static_cast<std::size_t>(bins)];
    for (std::size_t b = 0; b < s.hist.size(); ++b) s.hist[b] = static_cast<float>(static_cast<double>(h[b]) * inv);
  }
  return v;
}

cv::Mat boundary_overlay(const cv::Mat& image, const cv::Mat& labels) {
  cv::Mat out = to_bgr8(image).clone();
  CV_Assert(labels.type() == CV_32S && labels.size() == out.size());
  for (int y = 0; y < labels.rows; ++y) {
    const int* row = labels.ptr<int>(y);
    const int* below = y + 1 < labels.rows ? labels.ptr<int>(y + 1) : nullptr;
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < labels.cols; ++x)
      if ((x + 1 < labels.cols && row[x + 1] != row[x]) || (below && below[x] != row[x])) o[x] = cv::Vec3b(0, 255, 255);
  }
  return out;
}

}  // namespace ibrflow::segment_slic
