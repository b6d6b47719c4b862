// A learned depth correction (thesis 5.3, after Eigen, Puhrsch & Fergus
// 2014): a small two-scale CNN reads a view's colours, its checked depth
// and the photo-consistency cues of ibr.depth.errors, and predicts the log
// ratio of the true depth to the checked one per pixel. It is trained on
// synthetic streets whose true depth is known (ibr.depth.learn) and applied
// to any view (ibr.depth.refine). The network and libtorch stay inside
// refiner.cpp: users of this header need neither.
#pragma once

#include "ibrflow/data/image_set.h"  // DataError

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow::depth_learn {

// The network's input planes, in this order:
//   0-2  colour (RGB in [0, 1], minus 0.5)
//   3    log depth minus the view's median log depth (0 where no depth)
//   4    1 where the view has depth, else 0
//   5    rho(d) = 1 - exp(-d / 0.05) of ibr.depth.errors (0 where not computed)
//   6    log(front_z / depth): the best depth of the search in front (0: none)
//   7    log(back_z / depth): the same behind
//   8-9  1 where labelled missing occluder (8) or extra occluder (9)
inline constexpr int kInputChannels = 10;

// One view's input (CV_32FC(kInputChannels)) from its colour image at the
// maps' size (CV_8UC3 BGR) and its ibr.depth.errors map (CV_32FC(9):
// label, d, d*, seen_by, depth, front, front_z, back, back_z). Throws
// std::invalid_argument for maps of other types or sizes.
cv::Mat network_input(const cv::Mat& bgr, const cv::Mat& errors_map);

// The training target: log(truth / depth) where both are > 0, NaN elsewhere
// (CV_32F of depth's size; truth is sampled at the pixel centres).
cv::Mat log_ratio_target(const cv::Mat& depth, const cv::Mat& truth);

struct Example {
  cv::Mat input;   // network_input
  cv::Mat target;  // log_ratio_target (NaN: not scored)
};

struct TrainOptions {
  int steps = 1500;
  int batch = 16;
  int crop = 48;                // px, square crops at random places of random examples
  double learning_rate = 2e-3;  // Adam, cosine-decayed to 5 % over the steps
  std::uint64_t seed = 1;       // weights and crops
};

struct TrainRecord {
  std::vector<double> loss;  // per step (smooth L1 over the crops' scored pixels)
  double seconds = 0;
};

class DepthRefiner {
 public:
  // A network of `channels` feature maps at full scale (2x at the coarse
  // scale), its output layer zero: an untrained refiner changes nothing.
  DepthRefiner(int channels, std::uint64_t seed);
  DepthRefiner(DepthRefiner&&) noexcept;
  DepthRefiner& operator=(DepthRefiner&&) noexcept;
  ~DepthRefiner();

  int channels() const;
  // Throws std::invalid_argument when no example has a scored pixel or a
  // crop does not fit; check_cancel may throw to stop.
  TrainRecord train(const std::vector<Example>& examples, const TrainOptions& o,
                    const std::function<void(double)>& progress = {}, const std::function<void()>& check_cancel = {});
  // Mean smooth L1 over every scored pixel of the examples (whole views).
  double loss(const std::vector<Example>& examples) const;
  // The predicted log ratio (CV_32F of the input's size, within +-1.5).
  cv::Mat predict(const cv::Mat& input) const;

  // Written to a temporary file beside `file`, then renamed into place.
  void save(const std::filesystem::path& file) const;
  // Throws data::DataError naming the file when it is not a refiner of
  // `channels` channels.
  static DepthRefiner load(const std::filesystem::path& file, int channels);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// depth * exp(delta) where depth > 0, else 0.
cv::Mat apply_log_ratio(const cv::Mat& depth, const cv::Mat& delta);

}  // namespace ibrflow::depth_learn
