// Per-superpixel rendering labels from the Bayesian selection (thesis §3.4)
// and their on-disk form (DataType::Labels).
//
//   labels.json   {"methods": ["FPLAN", "PLAN", "SWARP"],
//                  "views": [{"name", "labels": "NNNN.labels.npy", "count",
//                             "image": "NNNN.png", "proportions": [f, p, s]}],
//                  "proportions": {"FPLAN": {"mean", "std"}, ...}}   (percent, Table 3.1 form)
//   NNNN.labels.npy  float64 [K, 8] per superpixel id:
//                    label (0 FPLAN, 1 PLAN, 2 SWARP, -1 none: no depth at all),
//                    probability of the label (posterior over the three, Eq. 3.18 normalised),
//                    log-likelihood FPLAN, PLAN, SWARP (-inf written as -1e300),
//                    views used, real samples, flags
//   NNNN.png      the label image coloured as the thesis' Fig. 3.9 (dark red FPLAN,
//                 medium red PLAN, blue SWARP, black none)
//   proportions.csv  view, FPLAN %, PLAN %, SWARP %, none % (one row per view, then mean, std)
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace ibrflow::data {

inline constexpr int kLabelNone = -1;
inline constexpr double kLogZero = -1e300;  // log(0) as stored

struct SuperpixelLabel {
  int label = kLabelNone;
  double probability = 0;
  std::array<double, 3> log_likelihood{kLogZero, kLogZero, kLogZero};
  int views = 0;  // neighbouring views the superpixel was scored in
  int real_samples = 0;
  int flags = 0;
};

struct LabelView {
  std::string name;
  std::vector<SuperpixelLabel> labels;  // by superpixel id
};

// BGR colour of a label in label images (Fig. 3.9).
cv::Vec3b label_colour(int label);
// The label image of a view: each pixel coloured by its superpixel's label.
cv::Mat label_image(const cv::Mat& superpixel_ids, const LabelView& v);

// Writes labels.json, the .npy files, the label images and proportions.csv;
// `segmentations[i]` is view i's superpixel id map (CV_32S).
void write_labels(ArtifactWriter& out, const std::vector<LabelView>& views, const std::vector<cv::Mat>& segmentations);
// Throws DataError naming the folder and file.
std::vector<LabelView> read_labels(const Artifact& a);

}  // namespace ibrflow::data
