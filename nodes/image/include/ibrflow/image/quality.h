// Full-reference image quality: PSNR and SSIM per image pair and over sets.
#pragma once

#include "ibrflow/data/metrics.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace ibrflow::image {

// Identical images have infinite PSNR, which JSON cannot hold and which
// would swamp a mean: it is reported as this cap, with a flag.
inline constexpr double kPsnrCapDb = 100.0;

struct Psnr {
  double mse = 0;       // mean over pixels and channels, in the image's units
  double db = 0;        // 10 log10(peak^2 / mse), at most kPsnrCapDb
  bool capped = false;  // true when mse == 0 or the value hit the cap
};

// Peak value of an image depth: 255 for CV_8U, 65535 for CV_16U.
double peak_value(int depth);

// Images of the same size and type (CV_8U or CV_16U); else std::invalid_argument.
Psnr psnr(const cv::Mat& a, const cv::Mat& b);
// SSIM (Gaussian 11x11, sigma 1.5, via cv::quality::QualitySSIM), averaged
// over channels; 16-bit images are scaled to the 8-bit range first because
// QualitySSIM's constants assume it.
double ssim(const cv::Mat& a, const cv::Mat& b);

struct PairQuality {
  std::string name;       // of the compared image
  std::string reference;  // of the reference image
  Psnr psnr;
  double ssim = 0;
};

struct SetQuality {
  std::vector<PairQuality> pairs;
  void add(PairQuality p) { pairs.push_back(std::move(p)); }
  // values: psnr_db, ssim, mse (means over images; mean of per-image PSNR,
  // not PSNR of the mean MSE), psnr_db_min, ssim_min, count, capped_count,
  // psnr_cap_db; table "per_image". An empty set gives only count = 0.
  data::Metrics to_metrics() const;
};

}  // namespace ibrflow::image
