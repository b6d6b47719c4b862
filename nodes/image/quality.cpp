#include "ibrflow/image/quality.h"

#include <opencv2/quality/qualityssim.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::image {

double peak_value(int depth) {
  if (depth == CV_8U) return 255.0;
  if (depth == CV_16U) return 65535.0;
  throw std::invalid_argument("image quality needs 8- or 16-bit images");
}

namespace {

void expect_comparable(const cv::Mat& a, const cv::Mat& b) {
  if (a.empty() || b.empty()) throw std::invalid_argument("cannot compare an empty image");
  if (a.size() != b.size())
    throw std::invalid_argument("cannot compare images of " + std::to_string(a.cols) + "x" + std::to_string(a.rows) +
                                " and " + std::to_string(b.cols) + "x" + std::to_string(b.rows));
  if (a.type() != b.type()) throw std::invalid_argument("cannot compare images of different depth or channel count");
  peak_value(a.depth());
}

}  // namespace

Psnr psnr(const cv::Mat& a, const cv::Mat& b) {
  expect_comparable(a, b);
  const double n = static_cast<double>(a.total()) * a.channels();  // > 0: not empty
  const double sq = cv::norm(a, b, cv::NORM_L2SQR);
  Psnr r;
  r.mse = sq / n;
  if (r.mse <= 0.0) {
    r.db = kPsnrCapDb;
    r.capped = true;
    return r;
  }
  const double peak = peak_value(a.depth());
  r.db = 10.0 * std::log10(peak * peak / r.mse);
  if (r.db >= kPsnrCapDb) {
    r.db = kPsnrCapDb;
    r.capped = true;
  }
  return r;
}

double ssim(const cv::Mat& a, const cv::Mat& b) {
  expect_comparable(a, b);
  cv::Mat fa = a, fb = b;
  if (a.depth() == CV_16U) {
    a.convertTo(fa, CV_32F, 255.0 / 65535.0);
    b.convertTo(fb, CV_32F, 255.0 / 65535.0);
  }
  const cv::Scalar s = cv::quality::QualitySSIM::compute(fa, fb, cv::noArray());
  const int ch = std::min(a.channels(), 4);  // >= 1: not empty
  double sum = 0;
  for (int c = 0; c < ch; ++c) sum += s[c];
  return sum / ch;
}

data::Metrics SetQuality::to_metrics() const {
  data::Metrics m;
  data::MetricsTable& t = m.table("per_image");
  t.columns = {"name", "reference", "mse", "psnr_db", "psnr_capped", "ssim"};
  m.set("count", static_cast<double>(pairs.size()));
  if (pairs.empty()) return m;
  double psnr_sum = 0, ssim_sum = 0, mse_sum = 0;
  double psnr_min = kPsnrCapDb, ssim_min = 1.0;
  int capped = 0;
  for (const auto& p : pairs) {
    t.rows.push_back({p.name, p.reference, p.psnr.mse, p.psnr.db, p.psnr.capped, p.ssim});
    psnr_sum += p.psnr.db;
    ssim_sum += p.ssim;
    mse_sum += p.psnr.mse;
    psnr_min = std::min(psnr_min, p.psnr.db);
    ssim_min = std::min(ssim_min, p.ssim);
    capped += p.psnr.capped ? 1 : 0;
  }
  const double n = static_cast<double>(pairs.size());  // > 0 here
  m.set("psnr_db", psnr_sum / n);
  m.set("ssim", ssim_sum / n);
  m.set("mse", mse_sum / n);
  m.set("psnr_db_min", psnr_min);
  m.set("ssim_min", ssim_min);
  m.set("capped_count", capped);
  m.set("psnr_cap_db", kPsnrCapDb);
  return m;
}

}  // namespace ibrflow::image
