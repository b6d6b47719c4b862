#include "ibrflow/depth_correct/correct.h"

#include "ibrflow/depth_errors/errors.h"

#include <algorithm>
#include <stdexcept>

namespace ibrflow::depth_correct {

using depth_errors::kExtraOccluder;
using depth_errors::kMissingOccluder;

data::DepthSampleView correct_samples(const data::DepthSampleView& in, const data::FeatureView& errors,
                                      const data::Camera& camera, const CorrectOptions& o, CorrectStats* stats) {
  if (errors.map.empty() || errors.map.depth() != CV_32F || errors.map.channels() < 1)
    throw std::invalid_argument("depth correction: view '" + in.name + "' has no float label map");
  if (camera.width <= 0 || camera.height <= 0)
    throw std::invalid_argument("depth correction: view '" + in.name + "' has a camera of no size");
  const cv::Mat& L = errors.map;
  const int C = L.channels();
  CorrectStats s;
  data::DepthSampleView out;
  out.name = in.name;
  out.superpixels = in.superpixels;
  for (const auto& sample : in.samples) {
    if (sample.flags & data::kSampleSynthetic) {
      ++s.passed;
      out.samples.push_back(sample);
      continue;
    }
    // Sample pixel coordinates are continuous (centres at + 0.5): scale to the map.
    const int x = std::clamp(static_cast<int>(sample.xy.x() * L.cols / camera.width), 0, L.cols - 1);
    const int y = std::clamp(static_cast<int>(sample.xy.y() * L.rows / camera.height), 0, L.rows - 1);
    const int label = static_cast<int>(L.ptr<float>(y)[static_cast<std::ptrdiff_t>(x) * C]);
    if (label == kExtraOccluder && o.drop_extra) {
      ++s.dropped_extra;
    } else if (label == kMissingOccluder && o.drop_missing) {
      ++s.dropped_missing;
    } else {
      ++s.kept;
      out.samples.push_back(sample);
    }
  }
  if (stats) *stats = s;
  return out;
}

std::vector<data::DepthSample> fill_samples(const cv::Mat& labels, const cv::Mat& depth, const cv::Mat& superpixels,
                                            const std::function<bool(int label)>& fill_on) {
  if (labels.type() != CV_32F || depth.type() != CV_32F || labels.size() != depth.size())
    throw std::invalid_argument("depth correction fill: labels and depth must be CV_32F maps of one size");
  if (superpixels.type() != CV_32S || superpixels.empty())
    throw std::invalid_argument("depth correction fill: superpixel labels must be CV_32S");
  std::vector<data::DepthSample> out;
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) {
      const float z = depth.at<float>(y, x);
      if (!(z > 0) || !fill_on(static_cast<int>(labels.at<float>(y, x)))) continue;
      data::DepthSample s;
      s.xy = {(x + 0.5) * superpixels.cols / labels.cols, (y + 0.5) * superpixels.rows / labels.rows};
      const int px = std::min(static_cast<int>(s.xy.x()), superpixels.cols - 1),
                py = std::min(static_cast<int>(s.xy.y()), superpixels.rows - 1);
      s.superpixel = superpixels.at<int>(py, px);
      if (s.superpixel < 0) continue;
      s.depth = z;
      out.push_back(s);
    }
  return out;
}

}  // namespace ibrflow::depth_correct
