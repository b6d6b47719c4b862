// Per-image filters used by the image nodes; plain functions on cv::Mat so
// they can be tested and reused without the runtime.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string_view>

namespace ibrflow::image {

// Gaussian blur with standard deviation `sigma` px in x and y (kernel size
// from sigma, mirrored borders); sigma 0 returns an exact copy.
cv::Mat gaussian_blur(const cv::Mat& src, double sigma);

// The blur node's params (their defaults).
struct BlurOptions {
  double sigma = 2.0;  // px
};

enum class ResizeMode { Scale, Width };
std::optional<ResizeMode> resize_mode_from_string(std::string_view s);

// The resize node's params: `scale` applies in Scale mode, `width` in Width.
struct ResizeOptions {
  ResizeMode mode = ResizeMode::Scale;
  double scale = 0.5;
  int width = 320;  // px
};

// The output size: `scale` times the input, or `width` px wide with the
// aspect ratio kept. Rounded, and never below 1 px.
cv::Size resized_size(cv::Size in, ResizeMode mode, double scale, int width);

// INTER_AREA when shrinking (it averages, so no aliasing), INTER_LINEAR when
// enlarging; the same size returns an exact copy.
cv::Mat resize_image(const cv::Mat& src, cv::Size out);

}  // namespace ibrflow::image
