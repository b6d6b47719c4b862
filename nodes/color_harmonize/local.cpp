// The local correction after the global maps (the thesis' App. C
// extension, after Okura et al. 2015): what one gain per channel cannot
// fix (vignetting, shadows that moved, a lens' falloff) is corrected per
// superpixel from the points inside it, and the correction is smoothed
// along the image's edges so it never draws the superpixels' borders.
#include "ibrflow/color_harmonize/harmonize.h"

#include "ibrflow/data/stats.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::color_harmonize {

cv::Mat local_refine(const cv::Mat& harmonized, const cv::Mat& labels, const std::vector<Residual>& residuals,
                     const HarmonizeOptions& o, int* corrected) {
  if (harmonized.type() != CV_8UC3 || labels.type() != CV_32S || labels.size() != harmonized.size())
    throw std::invalid_argument("local harmonization: the superpixel labels are not of the image's size");
  if (o.local_min_points < 1 || !(o.local_max_gain > 1) || !(o.local_sigma_color > 0) || o.local_sigma_space < 0)
    throw std::invalid_argument(
        "local harmonization: local_min_points >= 1, local_max_gain > 1, local_sigma_color > 0 and "
        "local_sigma_space >= 0 are required");
  double max_id = 0;
  cv::minMaxLoc(labels, nullptr, &max_id);
  const int S = static_cast<int>(max_id) + 1;
  // Log ratios per superpixel and channel; colours near black say nothing.
  std::vector<std::array<std::vector<double>, 3>> logs(static_cast<std::size_t>(std::max(S, 0)));
  for (const Residual& r : residuals) {
    const int x = static_cast<int>(std::floor(r.xy.x())), y = static_cast<int>(std::floor(r.xy.y()));
    if (x < 0 || y < 0 || x >= labels.cols || y >= labels.rows) continue;
    const int s = labels.at<int>(y, x);
    if (s < 0 || s >= S) continue;
    for (int c = 0; c < 3; ++c)
      if (r.harmonized[static_cast<std::size_t>(c)] > 4 && r.target[static_cast<std::size_t>(c)] > 4)
        logs[static_cast<std::size_t>(s)][static_cast<std::size_t>(c)].push_back(
            std::log(r.target[static_cast<std::size_t>(c)] / r.harmonized[static_cast<std::size_t>(c)]));
  }
  const double cap = std::log(o.local_max_gain);
  std::vector<cv::Vec3f> gain(static_cast<std::size_t>(std::max(S, 0)), cv::Vec3f(0, 0, 0));  // log, BGR
  int n = 0;
  for (int s = 0; s < S; ++s) {
    bool any = false;
    for (int c = 0; c < 3; ++c) {
      auto& v = logs[static_cast<std::size_t>(s)][static_cast<std::size_t>(c)];
      if (static_cast<int>(v.size()) < o.local_min_points) continue;
      gain[static_cast<std::size_t>(s)][2 - c] = static_cast<float>(std::clamp(data::median(std::move(v)), -cap, cap));
      any = true;
    }
    n += any;
  }
  if (corrected) *corrected = n;
  if (n == 0) return harmonized.clone();
  cv::Mat g(labels.size(), CV_32FC3);
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) {
      const int s = labels.at<int>(y, x);
      g.at<cv::Vec3f>(y, x) = s >= 0 && s < S ? gain[static_cast<std::size_t>(s)] : cv::Vec3f(0, 0, 0);
    }
  const double space =
      o.local_sigma_space > 0 ? o.local_sigma_space : std::sqrt(static_cast<double>(labels.total()) / std::max(S, 1));
  cv::Mat guide, smooth;
  harmonized.convertTo(guide, CV_32FC3);
  // The filter's cost grows with its window: filter at a scale where the
  // window is a few pixels, then bring the smooth gain back to full size.
  const double k = std::max(1.0, space / 4);
  if (k > 1) {
    cv::Mat gs, gd;
    cv::resize(guide, gd, {}, 1 / k, 1 / k, cv::INTER_AREA);
    cv::resize(g, gs, gd.size(), 0, 0, cv::INTER_AREA);
    cv::ximgproc::jointBilateralFilter(gd, gs, smooth, -1, o.local_sigma_color, space / k);
    cv::resize(smooth, smooth, g.size(), 0, 0, cv::INTER_LINEAR);
  } else {
    cv::ximgproc::jointBilateralFilter(guide, g, smooth, -1, o.local_sigma_color, space);
  }
  cv::Mat e, f, out;
  cv::exp(smooth, e);
  f = guide.mul(e);
  f.convertTo(out, CV_8UC3);  // rounds and saturates
  return out;
}

}  // namespace ibrflow::color_harmonize
