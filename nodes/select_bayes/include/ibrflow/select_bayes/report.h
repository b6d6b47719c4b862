// What the labelling node reports beside the labels: the label proportions
// per view with their mean and standard deviation over views (the form of
// the thesis' Table 3.1), counts, and - with a synthetic scene's ground truth
// - the proportions per material, each superpixel counted under the material
// most of its pixels show.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/labels.h"
#include "ibrflow/data/truth.h"

#include <opencv2/core.hpp>

#include <array>
#include <map>
#include <string>
#include <vector>

namespace ibrflow::select_bayes {

// Labels in report order: FPLAN, PLAN, SWARP, none.
inline constexpr std::array<const char*, 4> kLabelNames{"FPLAN", "PLAN", "SWARP", "none"};

// Superpixel counts per label; index 3 = kLabelNone.
using LabelCounts = std::array<long long, 4>;
LabelCounts count_labels(const data::LabelView& v);

// {"per_view": [{"view", "superpixels", "FPLAN": %, ...}],
//  "mean": {"FPLAN": %, ...}, "std": {...}, "counts": {"FPLAN": n, ..., "fallback",
//  "no_real_samples", "superpixels"}, "mean_views_scored"}
// std is the population standard deviation over views (0 for one view).
json proportions_json(const std::vector<data::LabelView>& views);

// Ground-truth material ids of a synthetic scene (ibrflow/data/truth.h), by
// camera name, as the labelling node looks them up for each view it labels.
struct MaterialTruth {
  data::MaterialTable names;               // id -> name
  std::map<std::string, cv::Mat> by_view;  // camera name -> CV_8U material ids
};
// Reads only the material maps; throws std::invalid_argument naming input
// 'truth', the artifact folder, the file and the view.
MaterialTruth read_material_truth(const Artifact& truth);

// Majority material id of every superpixel (ties to the lower id).
std::vector<int> majority_material(const cv::Mat& segmentation, int superpixels, const cv::Mat& material);

// Label counts per material name, accumulated over views.
using MaterialCounts = std::map<std::string, LabelCounts>;
void add_material_counts(MaterialCounts& acc, const data::LabelView& v, const std::vector<int>& material,
                         const std::map<int, std::string>& names);
// {"facade": {"FPLAN": %, "PLAN": %, "SWARP": %, "none": %, "superpixels": n}, ...}
json materials_json(const MaterialCounts& c);
// material,superpixels,FPLAN %,PLAN %,SWARP %,none %
std::string materials_csv(const MaterialCounts& c);

}  // namespace ibrflow::select_bayes
