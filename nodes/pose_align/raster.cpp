#include "ibrflow/pose_align/raster.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ibrflow::pose_align {

data::Camera scaled_camera(const data::Camera& c, double s) {
  data::Camera o = c;
  o.width = std::max(1, static_cast<int>(std::lround(c.width * s)));
  o.height = std::max(1, static_cast<int>(std::lround(c.height * s)));
  o.fx *= s, o.fy *= s, o.cx *= s, o.cy *= s;
  return o;
}

Raster rasterize(const std::vector<Eigen::Vector3d>& vertices, const std::vector<Eigen::Vector3i>& faces,
                 const data::Camera& c, double near) {
  Raster r;
  r.mask = cv::Mat::zeros(c.height, c.width, CV_8U);
  r.depth = cv::Mat::zeros(c.height, c.width, CV_32F);
  r.face = cv::Mat(c.height, c.width, CV_32S, cv::Scalar(-1));
  std::vector<Eigen::Vector3d> cam(vertices.size());
  for (std::size_t i = 0; i < vertices.size(); ++i) cam[i] = c.to_camera(vertices[i]);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Eigen::Vector3i& t = faces[f];
    Eigen::Vector2d p[3];
    double z[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const int v = t[k];
      if (v < 0 || v >= static_cast<int>(cam.size())) {
        ok = false;
        break;
      }
      z[k] = cam[static_cast<std::size_t>(v)].z();
      if (!(z[k] > near)) {
        ok = false;
        break;
      }
      p[k] = c.project_camera(cam[static_cast<std::size_t>(v)]);
    }
    if (!ok) continue;
    const double area = (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
    if (!(std::abs(area) > 1e-12)) continue;
    const double minx = std::min({p[0].x(), p[1].x(), p[2].x()}), maxx = std::max({p[0].x(), p[1].x(), p[2].x()});
    const double miny = std::min({p[0].y(), p[1].y(), p[2].y()}), maxy = std::max({p[0].y(), p[1].y(), p[2].y()});
    // Pixel (x, y) has its centre at (x + 0.5, y + 0.5).
    const int x0 = std::max(0, static_cast<int>(std::ceil(minx - 0.5)));
    const int x1 = std::min(c.width - 1, static_cast<int>(std::floor(maxx - 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::ceil(miny - 0.5)));
    const int y1 = std::min(c.height - 1, static_cast<int>(std::floor(maxy - 0.5)));
    for (int y = y0; y <= y1; ++y) {
      float* dr = r.depth.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d q(x + 0.5, y + 0.5);
        double b[3];
        for (int k = 0; k < 3; ++k) {
          const Eigen::Vector2d& a = p[(k + 1) % 3];
          const Eigen::Vector2d& e = p[(k + 2) % 3];
          b[k] = ((e - a).x() * (q - a).y() - (e - a).y() * (q - a).x()) / area;
        }
        if (b[0] < 0 || b[1] < 0 || b[2] < 0) continue;
        // Perspective-correct: 1/z is affine in the image.
        const double zi = 1.0 / (b[0] / z[0] + b[1] / z[1] + b[2] / z[2]);
        if (dr[x] > 0 && dr[x] <= zi) continue;
        dr[x] = static_cast<float>(zi);
        r.mask.at<std::uint8_t>(y, x) = 255;
        r.face.at<int>(y, x) = static_cast<int>(f);
      }
    }
  }
  r.box = cv::boundingRect(r.mask);
  return r;
}

MaskGradient mask_gradient(const cv::Mat& mask) {
  MaskGradient g;
  cv::Mat soft;
  mask.convertTo(soft, CV_32F, 1.0 / 255);
  cv::GaussianBlur(soft, soft, {0, 0}, 1.5);
  cv::Sobel(soft, g.gx, CV_32F, 1, 0);
  cv::Sobel(soft, g.gy, CV_32F, 0, 1);
  return g;
}

std::vector<Eigen::Vector3d> transformed(const std::vector<Eigen::Vector3d>& v, const Eigen::Matrix4d& T) {
  std::vector<Eigen::Vector3d> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = T.topLeftCorner<3, 3>() * v[i] + T.topRightCorner<3, 1>();
  return out;
}

std::vector<ContourPoint> silhouette(const Raster& r, const data::Camera& c, int step, const MaskGradient& mg) {
  std::vector<ContourPoint> out;
  if (r.box.empty()) return out;
  step = std::max(1, step);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(r.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const cv::Mat &gx = mg.gx, &gy = mg.gy;
  const Eigen::Matrix3d Rt = c.R.transpose();
  for (const auto& contour : contours)
    for (std::size_t i = 0; i < contour.size(); i += static_cast<std::size_t>(step)) {
      const cv::Point& p = contour[i];
      // The image border cuts the car there: no silhouette to match.
      if (p.x <= 0 || p.y <= 0 || p.x >= r.mask.cols - 1 || p.y >= r.mask.rows - 1) continue;
      const Eigen::Vector2d g(gx.at<float>(p), gy.at<float>(p));
      const double n = g.norm();
      if (!(n > 1e-6)) continue;
      const double z = r.depth.at<float>(p);
      if (!(z > 0)) continue;
      ContourPoint cp;
      cp.normal = -g / n;  // the mask rises inwards
      // The outline runs half a pixel out from the boundary pixel's centre.
      cp.px = Eigen::Vector2d(p.x + 0.5, p.y + 0.5) + 0.5 * cp.normal;
      cp.depth = z;
      const Eigen::Vector3d xc((cp.px.x() - c.cx) / c.fx * z, (cp.px.y() - c.cy) / c.fy * z, z);
      cp.X = Rt * (xc - c.t);
      out.push_back(cp);
    }
  return out;
}

double mask_iou(const cv::Mat& a, const cv::Mat& b) {
  CV_Assert(a.size() == b.size() && a.type() == CV_8U && b.type() == CV_8U);
  const int inter = cv::countNonZero(a & b), uni = cv::countNonZero(a | b);
  return uni > 0 ? static_cast<double>(inter) / uni : 0.0;
}

}  // namespace ibrflow::pose_align
