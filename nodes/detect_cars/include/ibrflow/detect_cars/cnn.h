// The CNN car detector (classifier "cnn" of ibr.detect.train): a small fully
// convolutional network on Debian's libtorch, evaluated over the same image
// pyramid as the HOG filters. A trunk of four 3x3 convolutions (three 2x2
// max-pools: one output cell per 8-px cell, as HOG) learns the features;
// each viewpoint component's head is one linear filter over them, the size
// of its window, so a head is a DPM root filter on learned features instead
// of HOG (Felzenszwalb et al. 2010; the sliding-window CNN of Sermanet et
// al. 2014, OverFeat). Trained on the composited positives of train.h, random
// and mined background windows, and positives cut by a simulated border.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/detect_cars/detector.h"
#include "ibrflow/detect_cars/train.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow::detect_cars {

// Grey the network sees past the image border (and in cut positives).
inline constexpr int kBorderGrey = 128;

// `progress(fraction, message)` may throw to cancel. Throws
// std::invalid_argument when there are no backgrounds or no renders.
// `examples`' whole cars are positives, and their images are mined for hard
// negatives away from every car (IoU < 0.3: parts and neighbours included).
DetectorModel train_cnn_detector(const cad_database::Database& db, const std::vector<cv::Mat>& backgrounds,
                                 const TrainOptions& o,
                                 const std::function<void(double, const std::string&)>& progress = {},
                                 const std::vector<SceneExample>& examples = {});

// An untrained network (weights from `seed`) with one head per component.
std::shared_ptr<CnnNet> make_cnn(int channels, const std::vector<Component>& components, std::uint64_t seed);

// The step size at fraction `t` (clamped to [0, 1]) of a training stage: a
// half cosine from `lr` down to `floor` * lr (SGDR, Loshchilov & Hutter 2017,
// restarted at each mining round).
double cosine_step(double lr, double floor, double t);

// An exponential moving average of a network's weights over optimiser steps
// (Polyak averaging): the detector's ranking of windows then no longer
// depends on where the last few batches left the weights. `swap()`
// exchanges the network's weights with the average; calling it again
// restores them.
class WeightAverage {
 public:
  WeightAverage(CnnNet& net, double decay);
  ~WeightAverage();
  WeightAverage(const WeightAverage&) = delete;
  WeightAverage& operator=(const WeightAverage&) = delete;
  void update();  // after each step: average = d * average + (1 - d) * weights
  void swap();
  // d of the n-th update (from 0): min(decay, (1 + n) / (10 + n)), so that a
  // short training is not averaged with its random start.
  static double decay_at(double decay, long n);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Raw margins (logits) of every component at every window of `level`, padded
// by `border` grey cells: the same layout as filter_response.
std::vector<cv::Mat> cnn_responses(const CnnNet& net, const cv::Mat& level_bgr, int border);

// cnn.pt + the architecture in `model_json["cnn"]`.
void write_cnn(ArtifactWriter& out, const DetectorModel& m, json& model_json);
// Throws data::DataError naming the artifact and what is wrong.
std::shared_ptr<CnnNet> read_cnn(const Artifact& a, const json& model_json, const std::vector<Component>& components);

}  // namespace ibrflow::detect_cars
