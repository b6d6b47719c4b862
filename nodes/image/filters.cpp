#include "ibrflow/image/filters.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ibrflow::image {

cv::Mat gaussian_blur(const cv::Mat& src, double sigma) {
  if (!(sigma >= 0.0) || !std::isfinite(sigma))
    throw std::invalid_argument("blur sigma must be finite and >= 0, got " + std::to_string(sigma));
  if (sigma == 0.0) return src.clone();
  cv::Mat dst;
  cv::GaussianBlur(src, dst, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT_101);
  return dst;
}

std::optional<ResizeMode> resize_mode_from_string(std::string_view s) {
  if (s == "scale") return ResizeMode::Scale;
  if (s == "width") return ResizeMode::Width;
  return std::nullopt;
}

cv::Size resized_size(cv::Size in, ResizeMode mode, double scale, int width) {
  if (in.width < 1 || in.height < 1) throw std::invalid_argument("cannot resize an empty image");
  double sx, sy;
  if (mode == ResizeMode::Scale) {
    if (!(scale > 0.0) || !std::isfinite(scale))
      throw std::invalid_argument("resize scale must be > 0, got " + std::to_string(scale));
    sx = sy = scale;
  } else {
    if (width < 1) throw std::invalid_argument("resize width must be >= 1, got " + std::to_string(width));
    sx = sy = static_cast<double>(width) / in.width;  // in.width >= 1 checked above
  }
  auto side = [](int n, double s) { return static_cast<int>(std::max(1.0, std::min(1e9, std::round(n * s)))); };
  cv::Size out(side(in.width, sx), side(in.height, sy));
  if (mode == ResizeMode::Width) out.width = width;  // exact, whatever the rounding above
  return out;
}

cv::Mat resize_image(const cv::Mat& src, cv::Size out) {
  if (out == src.size()) return src.clone();
  const bool shrink = out.width < src.cols || out.height < src.rows;
  cv::Mat dst;
  cv::resize(src, dst, out, 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return dst;
}

}  // namespace ibrflow::image
