#include "ibrflow/eval/frame_metrics.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/quality/qualityssim.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::eval {

namespace {

std::string size_text(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

void expect_mask(const cv::Mat& image, const cv::Mat& mask) {
  if (mask.type() != CV_8U || mask.size() != image.size())
    throw std::invalid_argument("mask must be an 8-bit " + size_text(image) + " image, not " + size_text(mask) +
                                " of type " + std::to_string(mask.type()));
}

void expect_same(const cv::Mat& a, const cv::Mat& b, int type, const char* what) {
  if (a.empty() || b.empty()) throw std::invalid_argument(std::string(what) + ": empty image");
  if (a.size() != b.size())
    throw std::invalid_argument(std::string(what) + ": sizes differ, " + size_text(a) + " and " + size_text(b));
  if (a.type() != b.type() || (type >= 0 && a.type() != type))
    throw std::invalid_argument(std::string(what) + ": unexpected or differing pixel types");
}

}  // namespace

double coverage_fraction(const cv::Mat& mask) {
  if (mask.empty()) return 0.0;
  if (mask.type() != CV_8U) throw std::invalid_argument("coverage mask must be 8-bit single-channel");
  return cv::countNonZero(mask) / static_cast<double>(mask.total());
}

std::optional<image::Psnr> masked_psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  expect_same(a, b, -1, "masked PSNR");
  expect_mask(a, mask);
  const double peak = image::peak_value(a.depth());
  const int n = cv::countNonZero(mask);
  if (n == 0) return std::nullopt;
  image::Psnr r;
  r.mse = cv::norm(a, b, cv::NORM_L2SQR, mask) / (static_cast<double>(n) * a.channels());  // n > 0
  if (r.mse <= 0.0) {
    r.db = image::kPsnrCapDb;
    r.capped = true;
    return r;
  }
  r.db = 10.0 * std::log10(peak * peak / r.mse);
  if (r.db >= image::kPsnrCapDb) {
    r.db = image::kPsnrCapDb;
    r.capped = true;
  }
  return r;
}

std::optional<double> masked_ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  expect_same(a, b, -1, "masked SSIM");
  expect_mask(a, mask);
  if (a.depth() != CV_8U) throw std::invalid_argument("masked SSIM needs 8-bit images");
  if (cv::countNonZero(mask) == 0) return std::nullopt;
  cv::Mat map;
  cv::quality::QualitySSIM::compute(a, b, map);
  const cv::Scalar m = cv::mean(map, mask);
  const int ch = std::min(a.channels(), 4);
  double sum = 0;
  for (int c = 0; c < ch; ++c) sum += m[c];
  return sum / ch;
}

void DepthError::add(const DepthError& o) {
  pixels += o.pixels;
  sum_abs_rel += o.sum_abs_rel;
  within_1pct += o.within_1pct;
  within_5pct += o.within_5pct;
}

std::optional<double> DepthError::mean_abs_rel() const {
  if (pixels == 0) return std::nullopt;
  return sum_abs_rel / static_cast<double>(pixels);
}
std::optional<double> DepthError::fraction_within_1pct() const {
  if (pixels == 0) return std::nullopt;
  return within_1pct / static_cast<double>(pixels);
}
std::optional<double> DepthError::fraction_within_5pct() const {
  if (pixels == 0) return std::nullopt;
  return within_5pct / static_cast<double>(pixels);
}

DepthError depth_error(const cv::Mat& depth, const cv::Mat& truth) {
  expect_same(depth, truth, CV_32F, "depth error");
  DepthError e;
  for (int y = 0; y < depth.rows; ++y) {
    const float* d = depth.ptr<float>(y);
    const float* t = truth.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      const double dv = d[x], tv = t[x];
      // 0 marks "no surface" in both maps; the t > 0 test also keeps the division safe.
      if (!(std::isfinite(dv) && std::isfinite(tv) && dv > 0 && tv > 0)) continue;
      const double rel = std::abs(dv - tv) / tv;
      ++e.pixels;
      e.sum_abs_rel += rel;
      e.within_1pct += rel <= 0.01 ? 1 : 0;
      e.within_5pct += rel <= 0.05 ? 1 : 0;
    }
  }
  return e;
}

const std::vector<std::string>& material_group_names() {
  static const std::vector<std::string> names = {"facade", "vegetation", "car", "ground"};
  return names;
}

std::vector<MaterialGroup> material_groups(const data::MaterialTable& materials) {
  std::vector<MaterialGroup> groups;
  for (const std::string& g : material_group_names()) {
    MaterialGroup mg{g, {}};
    for (const auto& [id, name] : materials) {
      const bool member = name == g || (g == "car" && name.rfind("car_", 0) == 0);
      if (member && id >= 0 && id <= 255) mg.ids.push_back(static_cast<std::uint8_t>(id));
    }
    groups.push_back(std::move(mg));
  }
  return groups;
}

cv::Mat material_mask(const cv::Mat& material, const MaterialGroup& g) {
  if (material.type() != CV_8U) throw std::invalid_argument("material map must be 8-bit single-channel");
  cv::Mat mask = cv::Mat::zeros(material.size(), CV_8U);
  for (std::uint8_t id : g.ids) mask.setTo(255, material == id);
  return mask;
}

cv::Mat error_heat_map(const cv::Mat& render, const cv::Mat& reference, double max_error) {
  expect_same(render, reference, -1, "error heat map");
  if (render.depth() != CV_8U) throw std::invalid_argument("error heat map needs 8-bit images");
  if (!(max_error > 0) || !std::isfinite(max_error))
    throw std::invalid_argument("error heat map: max_error must be positive and finite");
  cv::Mat diff;
  cv::absdiff(render, reference, diff);
  cv::Mat worst = diff;
  if (diff.channels() > 1) {
    std::vector<cv::Mat> ch;
    cv::split(diff, ch);
    worst = ch[0].clone();
    for (std::size_t c = 1; c < ch.size(); ++c) cv::max(worst, ch[c], worst);
  }
  cv::Mat scaled, heat;
  worst.convertTo(scaled, CV_8U, 255.0 / max_error);  // saturates above max_error
  cv::applyColorMap(scaled, heat, cv::COLORMAP_TURBO);
  return heat;
}

std::optional<double> mean(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double s = 0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace ibrflow::eval
