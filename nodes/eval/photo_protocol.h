// The photo protocol of ibr.eval.metrics (private to the node): what the
// training views make of each held-out frame. Colour-fitted scores, the
// frame's place along the capture (capture_views.h) and how many training
// views see each of its pixels (seen_counts.h).
#pragma once

#include "ibrflow/eval/capture_views.h"
#include "ibrflow/eval/color_fit.h"
#include "ibrflow/eval/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/data/truth.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::eval {

// The training scene as the metrics use it.
struct TrainingViews {
  std::vector<data::Camera> cameras;
  std::vector<Eigen::Vector3d> centres, points;
  std::vector<cv::Mat> depth;  // per camera: truth depth by name, else splatted points, else empty
  std::string depth_source;    // "truth", "points", "truth+points" or "none" (frustum only)
  CaptureAxis axis;
};

// The truth (may be empty) supplies training depth by camera name.
TrainingViews training_views(const data::Scene& training, const data::Truth& truth, const MetricsOptions& o);

// Disc radius for splatting points into an image `width` pixels wide.
double splat_radius(const MetricsOptions& o, int width);

// One frame's photo-protocol figures. Optional values are absent when there
// is nothing to measure (no training input, no geometry, empty mask).
struct PhotoFrame {
  ColorFit fit;
  std::optional<double> psnr_fit, ssim_fit, psnr_masked_fit, ssim_masked_fit;
  std::optional<bool> interpolated;  // no training input: unknown
  std::optional<double> position;    // along the capture axis, when there is one
  std::string geometry;              // "truth", "render", "points", "none"; empty without training
  std::optional<double> geometry_share, seen2_share, psnr_seen2, psnr_seen2_fit;
  cv::Mat counts;  // CV_32S seen counts, empty without training or geometry
};

struct PhotoFrameInputs {
  const cv::Mat& image;      // the render
  const cv::Mat& coverage;   // its mask (all set when the render has none)
  const cv::Mat& reference;  // the held-out photo
  const data::Camera& camera;
  const cv::Mat* truth_depth;     // null or empty without truth
  const cv::Mat& render_depth;    // empty when the render has none
  const TrainingViews* training;  // null without the training input
};

// std::invalid_argument from the maths names what did not match.
PhotoFrame measure_photo(const PhotoFrameInputs& in, const MetricsOptions& o);

}  // namespace ibrflow::eval
