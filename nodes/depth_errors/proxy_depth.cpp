#include "ibrflow/depth_errors/proxy_depth.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

namespace ibrflow::depth_errors {

cv::Mat plane_depth(const data::Camera& full, const data::Camera& small, const cv::Mat& sp,
                    const data::PlaneView& planes, bool with_synthesized) {
  cv::Mat depth(small.height, small.width, CV_32F, cv::Scalar(0));
  for (int y = 0; y < small.height; ++y)
    for (int x = 0; x < small.width; ++x) {
      const double u = (x + 0.5) * full.width / small.width, v = (y + 0.5) * full.height / small.height;
      const int px = std::min(static_cast<int>(u), full.width - 1), py = std::min(static_cast<int>(v), full.height - 1);
      const int id = sp.at<int>(py, px);
      if (id < 0 || id >= static_cast<int>(planes.planes.size())) continue;
      const data::SuperpixelPlane& p = planes.planes[static_cast<std::size_t>(id)];
      if ((p.flags & data::kDepthSynthetic) && !with_synthesized) continue;
      double z = 0;
      if (p.flags & data::kPlaneValid) {
        const Eigen::Vector3d r((u - full.cx) / full.fx, (v - full.cy) / full.fy, 1);
        const double nr = p.n.dot(r);
        if (std::abs(nr) > 1e-9) z = -p.d / nr;
      }
      if (!(z > 0) || !std::isfinite(z)) z = (p.flags & data::kFrontoValid) ? p.median_depth : 0;
      depth.at<float>(y, x) = static_cast<float>(z > 0 ? z : 0);
    }
  return depth;
}

}  // namespace ibrflow::depth_errors
