// Per-frame quality of a render against its reference view: PSNR and SSIM on
// the whole image and on the covered pixels only, depth error against ground
// truth, PSNR per material group, and an error heat map. Plain functions on
// cv::Mat; size or type mismatches throw std::invalid_argument.
#pragma once

#include "ibrflow/data/truth.h"
#include "ibrflow/image/quality.h"

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::eval {

// Fraction of non-zero pixels of an 8-bit mask; 0 for an empty mask.
double coverage_fraction(const cv::Mat& mask);

// PSNR over the pixels where `mask` (CV_8U, image size) is non-zero, with the
// cap and peak of image::psnr. nullopt when no pixel is set: there is nothing
// to measure, and a made-up number would pull a mean.
std::optional<image::Psnr> masked_psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask);

// Mean of the SSIM map (the map image::ssim averages: 11x11 Gaussian windows
// over the whole image) over the pixels where `mask` is set and over
// channels; windows near the mask border still see uncovered pixels, as the
// metric is defined on the full images. nullopt when no pixel is set.
std::optional<double> masked_ssim(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask);

// Depth error on pixels where both the rendered and the true depth are
// positive and finite. Sums, so frames pool into a run.
struct DepthError {
  std::size_t pixels = 0;
  double sum_abs_rel = 0;  // sum of |d - t| / t
  std::size_t within_1pct = 0, within_5pct = 0;

  void add(const DepthError& o);
  // nullopt when no pixel had both depths.
  std::optional<double> mean_abs_rel() const;
  std::optional<double> fraction_within_1pct() const;
  std::optional<double> fraction_within_5pct() const;
};
// Both CV_32F of one size.
DepthError depth_error(const cv::Mat& depth, const cv::Mat& truth);

// A named set of truth material ids whose PSNR is reported.
struct MaterialGroup {
  std::string name;
  std::vector<std::uint8_t> ids;
};
// The reported groups, always these columns: facade, vegetation, car, ground.
const std::vector<std::string>& material_group_names();
// The groups' ids from the truth's own table (id -> name, as depth.json
// lists it): a material belongs to the group of its name, "car_*" to car
// (paint, window, tyre; not a pillar). A group no material names is empty.
std::vector<MaterialGroup> material_groups(const data::MaterialTable& materials);
// 255 where `material` (CV_8U) holds one of the group's ids, else 0.
cv::Mat material_mask(const cv::Mat& material, const MaterialGroup& g);

// |render - reference| (largest over channels) colour-mapped with
// COLORMAP_TURBO: 0 dark blue, `max_error` grey levels and above dark red.
// A fixed scale, so maps of different methods compare. max_error > 0.
cv::Mat error_heat_map(const cv::Mat& render, const cv::Mat& reference, double max_error);

// Mean of values; nullopt for none.
std::optional<double> mean(const std::vector<double>& v);

}  // namespace ibrflow::eval
