// Per-image affine colour fit of a render to its reference photo.
//
// Real captures change exposure and white balance between photos; a render
// made from the training photos carries their exposure, so its PSNR against a
// held-out photo measures the exposure difference as much as the geometry.
// Fitting photo ~ gain * render + offset per channel by least squares over
// the covered pixels, then scoring the fitted render, separates the two (the
// "colour-corrected" scores of view-synthesis benchmarks; cf. Waechter et al.,
// "Virtual rephotography", ACM TOG 2017, who discuss the same confound).
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace ibrflow::eval {

struct ChannelFit {
  double gain = 1, offset = 0;  // photo ~ gain * render + offset, grey levels
  bool fitted = false;          // false: identity (constant channel or too few pixels)
};

struct ColorFit {
  std::vector<ChannelFit> channels;  // in the image's channel order (BGR)
  std::size_t pixels = 0;            // covered pixels the fit used
  // "fitted", or why some or all channels kept the identity:
  // "too few pixels (N < MIN)", "constant render channel r", ...
  std::string status = "fitted";
  bool identity() const;  // no channel fitted
};

// Least squares per channel over the pixels where `mask` (CV_8U, image size)
// is set. Fewer than `min_pixels` pixels (or none): identity for all
// channels; a channel whose render values are constant over the mask (zero
// variance: the gain is undetermined): identity for that channel; the same
// for a non-finite result. Both images 8-bit of one size and channel count;
// std::invalid_argument otherwise.
ColorFit fit_color(const cv::Mat& render, const cv::Mat& photo, const cv::Mat& mask, std::size_t min_pixels);

// gain * render + offset per channel on every pixel, rounded and saturated to 8 bits.
cv::Mat apply_color_fit(const cv::Mat& render, const ColorFit& fit);

}  // namespace ibrflow::eval
