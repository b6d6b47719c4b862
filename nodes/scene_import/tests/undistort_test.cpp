// Lens undistortion: points and images agree on the pixel-centre convention.
#include "ibrflow/scene_import/colmap.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow/scene_import/lens.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::scene_import;

namespace {

Lens radial_lens() {
  Lens l;
  l.model = "SIMPLE_RADIAL";
  l.width = 200, l.height = 150;
  l.fx = l.fy = 180;
  l.cx = 100, l.cy = 75;  // the image centre, with pixel centres at integer + 0.5
  l.kind = Lens::Kind::Brown;
  l.coeffs = {-0.2, 0, 0, 0};
  return l;
}

}  // namespace

TEST(Undistort, PointsInvertTheForwardModel) {
  const Lens l = radial_lens();
  std::vector<Eigen::Vector2d> und, px;
  for (double x = 0.5; x < l.width; x += 13.25)
    for (double y = 0.5; y < l.height; y += 11.5) {
      und.emplace_back(x, y);
      px.push_back(distort_pixel(l, {(x - l.cx) / l.fx, (y - l.cy) / l.fy}));
    }
  const UndistortStats st = undistort_pixels(l, px);
  EXPECT_EQ(st.inexact, 0u);
  for (std::size_t i = 0; i < px.size(); ++i) ASSERT_LT((px[i] - und[i]).norm(), 1e-8);
}

// An image whose value is its own x coordinate (pixel centres at +0.5) is
// linear, so bilinear remapping is exact on it: each undistorted pixel must
// hold the x at which the distorted camera saw that pixel's ray. A half-pixel
// slip in either direction would show as an error of 0.5; what is left is
// cv::remap's 1/32 px quantisation of sample positions (at most 1/64).
TEST(Undistort, ImageUsesTheSamePixelCentresAsPoints) {
  const Lens l = radial_lens();
  cv::Mat xs(l.height, l.width, CV_32F), ys(l.height, l.width, CV_32F);
  for (int r = 0; r < l.height; ++r)
    for (int c = 0; c < l.width; ++c) xs.at<float>(r, c) = c + 0.5f, ys.at<float>(r, c) = r + 0.5f;
  const UndistortMaps maps = undistort_maps(l);
  const cv::Mat ux = undistort_image(xs, maps), uy = undistort_image(ys, maps);
  double worst = 0;
  for (int r = 20; r < l.height - 20; ++r)
    for (int c = 20; c < l.width - 20; ++c) {
      const Eigen::Vector2d d = distort_pixel(l, {(c + 0.5 - l.cx) / l.fx, (r + 0.5 - l.cy) / l.fy});
      worst = std::max({worst, std::abs(ux.at<float>(r, c) - d.x()), std::abs(uy.at<float>(r, c) - d.y())});
    }
  EXPECT_LT(worst, 1.0 / 64 + 1e-3);
}

// The whole import: a dot drawn at a distorted observation ends up, after
// image undistortion, at the undistorted observation.
TEST(Undistort, ImportedImageAndObservationAgree) {
  test::TempDir tmp;
  const Lens l = radial_lens();
  const Eigen::Vector2d seen = distort_pixel(l, {0.3, -0.2});  // off-centre, where distortion is strong
  cv::Mat img(l.height, l.width, CV_8UC3, cv::Scalar::all(0));
  for (int r = 0; r < l.height; ++r)
    for (int c = 0; c < l.width; ++c) {
      const double d2 = (Eigen::Vector2d(c + 0.5, r + 0.5) - seen).squaredNorm();
      img.at<cv::Vec3b>(r, c) = cv::Vec3b::all(static_cast<uchar>(std::lround(250 * std::exp(-d2 / (2 * 1.5 * 1.5)))));
    }
  fs::create_directories(tmp / "images");
  ASSERT_TRUE(cv::imwrite((tmp / "images/a.png").string(), img));
  ColmapModel m;
  m.cameras.push_back({1, "SIMPLE_RADIAL", 200, 150, {l.fx, l.cx, l.cy, l.coeffs[0]}, 0});
  ColmapImage im;
  im.id = 1, im.camera_id = 1, im.name = "a.png";
  im.t = Eigen::Vector3d(0, 0, 0);
  im.points2d = {{seen.x(), seen.y(), 1}};
  m.images.push_back(im);
  m.points.push_back({1, Eigen::Vector3d(0.3, -0.2, 1.0), {255, 255, 255}, 0, {{1, 0}}, 0});
  write_colmap_text(m, tmp / "sparse");
  ImportOptions o;
  o.normalise = false;
  const Imported r = import_scene(tmp / "sparse", o);
  const Eigen::Vector2d obs = r.scene.points[0].track[0].xy;
  EXPECT_LT((obs - Eigen::Vector2d(l.fx * 0.3 + l.cx, l.fy * -0.2 + l.cy)).norm(), 1e-9);
  cv::Mat g;
  cv::cvtColor(r.images[0], g, cv::COLOR_BGR2GRAY);
  const cv::Moments mo = cv::moments(g);
  ASSERT_GT(mo.m00, 0);
  // moments() treats pixel i as the point i: add the +0.5 of our convention.
  const Eigen::Vector2d centroid(mo.m10 / mo.m00 + 0.5, mo.m01 / mo.m00 + 0.5);
  EXPECT_LT((centroid - obs).norm(), 0.05) << "centroid " << centroid.transpose() << " obs " << obs.transpose();
}
