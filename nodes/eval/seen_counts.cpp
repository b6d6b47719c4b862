#include "ibrflow/eval/seen_counts.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::eval {

namespace {

std::string size_text(const cv::Mat& m) { return std::to_string(m.cols) + "x" + std::to_string(m.rows); }

// Camera i's pixel of world point X, when in front and inside; its depth in `z`.
bool pixel_of(const data::Camera& c, const Eigen::Vector3d& X, int& px, int& py, double& z) {
  const Eigen::Vector3d xc = c.to_camera(X);
  // In front by more than round-off: at z ~ 0 the projection is meaningless.
  if (!(xc.z() > 1e-12)) return false;
  const Eigen::Vector2d p = c.project_camera(xc);
  if (!(p.x() >= 0 && p.y() >= 0 && p.x() < c.width && p.y() < c.height)) return false;  // also NaN
  px = static_cast<int>(p.x());
  py = static_cast<int>(p.y());
  z = xc.z();
  return true;
}

}  // namespace

cv::Mat seen_counts(const data::Camera& view, const cv::Mat& depth, const std::vector<data::Camera>& training,
                    const std::vector<cv::Mat>& training_depth, double tolerance) {
  if (depth.type() != CV_32F || depth.cols != view.width || depth.rows != view.height)
    throw std::invalid_argument("depth of view '" + view.name + "' must be float " + std::to_string(view.width) + "x" +
                                std::to_string(view.height) + ", not " + size_text(depth));
  if (training_depth.size() != training.size())
    throw std::invalid_argument("seen counts: " + std::to_string(training_depth.size()) + " depth maps for " +
                                std::to_string(training.size()) + " training cameras");
  for (std::size_t i = 0; i < training.size(); ++i) {
    const cv::Mat& d = training_depth[i];
    if (!d.empty() && (d.type() != CV_32F || d.cols != training[i].width || d.rows != training[i].height))
      throw std::invalid_argument("depth of training view '" + training[i].name + "' must be float " +
                                  std::to_string(training[i].width) + "x" + std::to_string(training[i].height) +
                                  ", not " + size_text(d));
  }
  if (!(view.fx != 0 && view.fy != 0)) throw std::invalid_argument("view '" + view.name + "' has a zero focal length");
  const Eigen::Matrix3d Rt = view.R.transpose();
  cv::Mat counts(depth.size(), CV_32S, cv::Scalar(kNoGeometry));
  cv::parallel_for_(cv::Range(0, depth.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* d = depth.ptr<float>(y);
      int* out = counts.ptr<int>(y);
      for (int x = 0; x < depth.cols; ++x) {
        const double z = d[x];
        if (!(std::isfinite(z) && z > 0)) continue;
        // Pixel centres at integer + 0.5 (the scene convention); fx, fy != 0 checked above.
        const Eigen::Vector3d xc((x + 0.5 - view.cx) / view.fx * z, (y + 0.5 - view.cy) / view.fy * z, z);
        const Eigen::Vector3d X = Rt * (xc - view.t);
        int n = 0;
        for (std::size_t i = 0; i < training.size(); ++i) {
          int px = 0, py = 0;
          double zi = 0;
          if (!pixel_of(training[i], X, px, py, zi)) continue;
          const cv::Mat& td = training_depth[i];
          if (!td.empty()) {
            const double surface = td.at<float>(py, px);
            if (std::isfinite(surface) && surface > 0 && zi > surface * (1.0 + tolerance)) continue;  // occluded
          }
          ++n;
        }
        out[x] = n;
      }
    }
  });
  return counts;
}

cv::Mat splat_depth(const data::Camera& cam, const std::vector<Eigen::Vector3d>& points, double radius_px) {
  cv::Mat depth = cv::Mat::zeros(std::max(cam.height, 0), std::max(cam.width, 0), CV_32F);
  const double r = std::max(0.5, radius_px);
  const int ri = static_cast<int>(std::ceil(r));
  for (const auto& X : points) {
    const Eigen::Vector3d xc = cam.to_camera(X);
    if (!(xc.z() > 1e-12)) continue;
    const Eigen::Vector2d p = cam.project_camera(xc);
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) continue;
    if (p.x() < -r || p.y() < -r || p.x() >= cam.width + r || p.y() >= cam.height + r) continue;
    const int cx = static_cast<int>(std::floor(p.x())), cy = static_cast<int>(std::floor(p.y()));
    const float z = static_cast<float>(xc.z());
    for (int y = std::max(0, cy - ri); y <= std::min(cam.height - 1, cy + ri); ++y) {
      float* row = depth.ptr<float>(y);
      for (int x = std::max(0, cx - ri); x <= std::min(cam.width - 1, cx + ri); ++x) {
        const double dx = x + 0.5 - p.x(), dy = y + 0.5 - p.y();
        if (dx * dx + dy * dy > r * r) continue;
        if (row[x] == 0.0f || z < row[x]) row[x] = z;
      }
    }
  }
  return depth;
}

double share_at_least(const cv::Mat& counts, int k) {
  if (counts.empty()) return 0.0;
  return cv::countNonZero(counts >= k) / static_cast<double>(counts.total());
}

double geometry_share(const cv::Mat& counts) {
  if (counts.empty()) return 0.0;
  return cv::countNonZero(counts != kNoGeometry) / static_cast<double>(counts.total());
}

cv::Mat mask_at_least(const cv::Mat& counts, int k) {
  cv::Mat m = counts >= k;
  return m;
}

cv::Mat seen_map_image(const cv::Mat& counts) {
  if (counts.type() != CV_32S) throw std::invalid_argument("seen map: counts must be CV_32S");
  // Viridis index per count: 2 -> 0, 10 and more -> 255.
  cv::Mat lut_in(1, 256, CV_8U), viridis;
  for (int i = 0; i < 256; ++i) lut_in.at<uchar>(0, i) = static_cast<uchar>(i);
  cv::applyColorMap(lut_in, viridis, cv::COLORMAP_VIRIDIS);
  cv::Mat out(counts.size(), CV_8UC3);
  for (int y = 0; y < counts.rows; ++y) {
    const int* c = counts.ptr<int>(y);
    cv::Vec3b* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < counts.cols; ++x) {
      const int n = c[x];
      if (n < 0)
        o[x] = {128, 128, 128};
      else if (n == 0)
        o[x] = {0, 0, 0};
      else if (n == 1)
        o[x] = {0, 0, 220};
      else
        o[x] = viridis.at<cv::Vec3b>(0, std::min(255, (n - 2) * 255 / 8));
    }
  }
  return out;
}

}  // namespace ibrflow::eval
