#include "ibrflow/depth_learn/refiner.h"

#include "ibrflow/depth_errors/evaluate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace ibrflow::depth_learn {
namespace {

// rho's scale (ibr.depth.errors' default consistency_tau): fixed here, so
// a model reads the same cue whatever the labelling node was set to.
constexpr double kTau = 0.05;
constexpr int kErrorChannels = 9;

float log_ratio(float num, float den) { return num > 0 && den > 0 ? std::log(num / den) : 0.0f; }

}  // namespace

cv::Mat network_input(const cv::Mat& bgr, const cv::Mat& errors_map) {
  if (errors_map.type() != CV_32FC(kErrorChannels))
    throw std::invalid_argument("depth refiner input: the errors map has " + std::to_string(errors_map.channels()) +
                                " channels, not the " + std::to_string(kErrorChannels) + " of ibr.depth.errors");
  if (bgr.type() != CV_8UC3 || bgr.size() != errors_map.size())
    throw std::invalid_argument("depth refiner input: the colour image is not 8-bit BGR of the errors map's size");
  const int H = errors_map.rows, W = errors_map.cols;
  std::vector<float> logs;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float z = errors_map.ptr<float>(y)[x * kErrorChannels + 4];
      if (z > 0) logs.push_back(std::log(z));
    }
  float centre = 0;
  if (!logs.empty()) {
    std::nth_element(logs.begin(), logs.begin() + static_cast<long>(logs.size() / 2), logs.end());
    centre = logs[logs.size() / 2];
  }
  cv::Mat in = cv::Mat::zeros(H, W, CV_32FC(kInputChannels));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float* e = errors_map.ptr<float>(y) + static_cast<std::ptrdiff_t>(x) * kErrorChannels;
      const cv::Vec3b c = bgr.at<cv::Vec3b>(y, x);
      float* o = in.ptr<float>(y) + static_cast<std::ptrdiff_t>(x) * kInputChannels;
      o[0] = c[2] / 255.0f - 0.5f, o[1] = c[1] / 255.0f - 0.5f, o[2] = c[0] / 255.0f - 0.5f;
      const float z = e[4];
      if (!(z > 0)) continue;
      o[3] = std::log(z) - centre;
      o[4] = 1;
      o[5] = e[1] >= 0 ? static_cast<float>(1 - std::exp(-e[1] / kTau)) : 0.0f;
      o[6] = log_ratio(e[6], z);
      o[7] = log_ratio(e[8], z);
      const int label = static_cast<int>(e[0]);
      o[8] = label == 1, o[9] = label == 2;
    }
  return in;
}

cv::Mat log_ratio_target(const cv::Mat& depth, const cv::Mat& truth) {
  if (depth.type() != CV_32F || truth.type() != CV_32F || truth.empty())
    throw std::invalid_argument("depth refiner target: depth and truth must be CV_32F");
  cv::Mat t(depth.size(), CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const float z = depth.at<float>(y, x), g = depth_errors::truth_at(truth, x, y, depth.cols, depth.rows);
      if (z > 0 && g > 0) t.at<float>(y, x) = std::log(g / z);
    }
  return t;
}

cv::Mat apply_log_ratio(const cv::Mat& depth, const cv::Mat& delta) {
  if (depth.type() != CV_32F || delta.type() != CV_32F || depth.size() != delta.size())
    throw std::invalid_argument("apply_log_ratio: depth and delta must be CV_32F of one size");
  cv::Mat out(depth.size(), CV_32F, cv::Scalar(0));
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x) {
      const float z = depth.at<float>(y, x);
      if (z > 0) out.at<float>(y, x) = z * std::exp(delta.at<float>(y, x));
    }
  return out;
}

}  // namespace ibrflow::depth_learn
