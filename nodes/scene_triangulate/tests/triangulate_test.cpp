// The triangulation's parts on constructed cameras and features, where the
// answer is known exactly.
#include "ibrflow/scene_triangulate/triangulate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

using namespace ibrflow;
using namespace ibrflow::scene_triangulate;

namespace {

// A 640x480 camera at `centre` looking along +Z of the world, turned by
// `yaw_deg` about the world's Y axis.
data::Camera camera_at(const Eigen::Vector3d& centre, double yaw_deg = 0) {
  data::Camera c;
  c.width = 640, c.height = 480;
  c.fx = c.fy = 500, c.cx = 320, c.cy = 240;
  c.R = Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix().transpose();
  c.t = -c.R * centre;
  return c;
}

std::vector<data::Camera> row_of_cameras(int n, double spacing,
                                         const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  std::vector<data::Camera> cams;
  for (int i = 0; i < n; ++i) cams.push_back(camera_at(offset + Eigen::Vector3d(spacing * i, 0, 0)));
  return cams;
}

data::Observation observe(const std::vector<data::Camera>& cams, int view, const Eigen::Vector3d& X) {
  Eigen::Vector2d px;
  EXPECT_TRUE(cams[static_cast<std::size_t>(view)].project(X, px));
  return {view, px};
}

}  // namespace

TEST(TriangulateTrack, ExactProjectionsGiveThePoint) {
  const auto cams = row_of_cameras(3, 0.5);
  const Eigen::Vector3d X(0.3, -0.2, 4.0);
  Rejected why{};
  const auto fit = triangulate_track(cams, {observe(cams, 0, X), observe(cams, 1, X), observe(cams, 2, X)}, {}, &why);
  ASSERT_TRUE(fit.has_value());
  EXPECT_EQ(why, Rejected::None);
  EXPECT_LT((fit->X - X).norm(), 1e-9);
  EXPECT_LT(fit->mean_error_px, 1e-6);
  EXPECT_EQ(fit->kept.size(), 3U);
  EXPECT_GT(fit->angle_deg, 10.0);
}

TEST(TriangulateTrack, AnOutlierObservationIsDropped) {
  const auto cams = row_of_cameras(4, 0.4);
  const Eigen::Vector3d X(0.5, 0.1, 5.0);
  std::vector<data::Observation> track{observe(cams, 0, X), observe(cams, 1, X), observe(cams, 2, X),
                                       observe(cams, 3, X)};
  track[2].xy += Eigen::Vector2d(25, -10);
  const auto fit = triangulate_track(cams, track, {});
  ASSERT_TRUE(fit.has_value());
  ASSERT_EQ(fit->kept.size(), 3U);
  for (const auto& ob : fit->kept) EXPECT_NE(ob.view, 2);
  EXPECT_LT((fit->X - X).norm(), 1e-8);
}

TEST(TriangulateTrack, RaysAtASmallAngleAreRejected) {
  // 1 mm apart, 5 m away: 0.01 degrees.
  const auto cams = row_of_cameras(2, 0.001);
  const Eigen::Vector3d X(0, 0, 5);
  Rejected why{};
  TriangulateOptions two;
  two.min_track = 2;
  EXPECT_FALSE(triangulate_track(cams, {observe(cams, 0, X), observe(cams, 1, X)}, two, &why).has_value());
  EXPECT_EQ(why, Rejected::Angle);
  TriangulateOptions any_angle = two;
  any_angle.min_angle_deg = 0;
  EXPECT_TRUE(triangulate_track(cams, {observe(cams, 0, X), observe(cams, 1, X)}, any_angle).has_value());
}

TEST(TriangulateTrack, TooFewViewsAndObservationsThatDisagreeAreRejected) {
  const auto cams = row_of_cameras(3, 0.5);
  const Eigen::Vector3d X(0, 0, 4);
  Rejected why{};
  TriangulateOptions two;
  two.min_track = 2;
  EXPECT_FALSE(triangulate_track(cams, {observe(cams, 0, X)}, two, &why).has_value());
  EXPECT_EQ(why, Rejected::TooFewViews);
  EXPECT_FALSE(triangulate_track(cams, {observe(cams, 0, X), observe(cams, 1, X)}, {}, &why).has_value());
  EXPECT_EQ(why, Rejected::TooFewViews) << "3 views by default";
  // Two rays that cross nowhere near each other's pixels.
  std::vector<data::Observation> bad{observe(cams, 0, X), observe(cams, 1, Eigen::Vector3d(0, 2, 4))};
  EXPECT_FALSE(triangulate_track(cams, bad, two, &why).has_value());
  EXPECT_TRUE(why == Rejected::Reprojection || why == Rejected::Degenerate);
  // A view index outside the cameras.
  EXPECT_FALSE(triangulate_track(cams, {observe(cams, 0, X), {7, {1, 1}}}, two, &why).has_value());
  EXPECT_EQ(why, Rejected::Degenerate);
}

TEST(TriangulateTrack, AMillionUnitsFromTheOriginIsAsPreciseAsAtIt) {
  const Eigen::Vector3d far(1e6, -2e6, 3e6);
  const auto cams = row_of_cameras(3, 0.5, far);
  const Eigen::Vector3d X = far + Eigen::Vector3d(0.3, -0.2, 4.0);
  const auto fit = triangulate_track(cams, {observe(cams, 0, X), observe(cams, 1, X), observe(cams, 2, X)}, {});
  ASSERT_TRUE(fit.has_value());
  EXPECT_LT((fit->X - X).norm(), 1e-6);
}

TEST(Fundamental, ProjectionsOfAPointSatisfyItAndOneCentreHasNone) {
  const data::Camera a = camera_at({0, 0, 0}), b = camera_at({0.7, 0.1, -0.2}, 12);
  const Eigen::Matrix3d F = fundamental(a, b);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d X(u(rng), u(rng), 4 + u(rng));
    Eigen::Vector2d pa, pb;
    ASSERT_TRUE(a.project(X, pa));
    ASSERT_TRUE(b.project(X, pb));
    // Pixel distance of pb to the epipolar line of pa.
    const Eigen::Vector3d l = F * pa.homogeneous();
    EXPECT_LT(std::abs(l.dot(pb.homogeneous())) / std::hypot(l.x(), l.y()), 1e-9);
  }
  EXPECT_EQ(fundamental(a, camera_at({0, 0, 0}, 30)).norm(), 0.0) << "a pure rotation has no epipolar geometry";
}

TEST(MatchPair, EpipolarGuidedMatchesAreTheTrueOnes) {
  const data::Camera a = camera_at({0, 0, 0}), b = camera_at({0.5, 0, 0});
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<float> g(0, 1);
  ViewFeatures fa, fb;
  const int n = 300;
  fa.descriptors.create(n, 128, CV_32F);
  fb.descriptors.create(n + 100, 128, CV_32F);
  std::vector<int> truth;  // index in b of a's feature i
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d X(2 * u(rng), 1.5 * u(rng), 5 + 2 * u(rng));
    Eigen::Vector2d pa, pb;
    a.project(X, pa);
    b.project(X, pb);
    fa.xy.push_back(pa);
    fb.xy.push_back(pb);
    cv::Mat d(1, 128, CV_32F);
    for (int k = 0; k < 128; ++k) d.at<float>(k) = g(rng);
    cv::normalize(d, d);
    d.copyTo(fa.descriptors.row(i));
    cv::Mat noisy = d.clone();
    for (int k = 0; k < 128; ++k) noisy.at<float>(k) += 0.02f * g(rng);
    cv::normalize(noisy, noisy);
    noisy.copyTo(fb.descriptors.row(i));
  }
  // Distractors in b: the same descriptors at positions off the epipolar lines.
  for (int i = 0; i < 100; ++i) {
    fb.xy.push_back(fb.xy[static_cast<std::size_t>(i)] + Eigen::Vector2d(0, 40));
    fa.descriptors.row(i).copyTo(fb.descriptors.row(n + i));
  }
  const auto m = match_pair(fa, fb, fundamental(a, b), {});
  ASSERT_GT(m.size(), 250U);
  for (const auto& [i, j] : m) EXPECT_EQ(i, j) << "a match off its epipolar line or to another point";
}

TEST(ChoosePairs, NearestViewsFacingTheSameWay) {
  std::vector<data::Camera> cams = row_of_cameras(6, 1.0);
  cams.push_back(camera_at({2.5, 0, 0}, 180));  // looks back: matched with nobody
  cams.push_back(camera_at({0, 0, 0}, 10));     // the first view's centre: no baseline with it
  const auto pairs = choose_pairs(cams, 2, 75);
  for (const auto& [a, b] : pairs) {
    EXPECT_LT(a, b);
    EXPECT_NE(a, 6);
    EXPECT_NE(b, 6);
    EXPECT_FALSE(a == 0 && b == 7);
  }
  const auto has = [&](int a, int b) { return std::find(pairs.begin(), pairs.end(), std::pair{a, b}) != pairs.end(); };
  EXPECT_TRUE(has(0, 1));
  EXPECT_TRUE(has(2, 3));
  EXPECT_FALSE(has(0, 5)) << "not among the 2 nearest of either";
}

TEST(DetectFeatures, TextureGivesUnitDescriptorsAndFlatGreyNone) {
  // Blobs of many sizes and greys: SIFT's own kind of feature.
  cv::Mat img(240, 320, CV_8UC3, cv::Scalar::all(128));
  cv::RNG rng(7);
  for (int i = 0; i < 150; ++i)
    cv::circle(img, {rng.uniform(0, 320), rng.uniform(0, 240)}, rng.uniform(2, 12),
               cv::Scalar::all(rng.uniform(0, 255)), cv::FILLED);
  const ViewFeatures f = detect_features(img, 200);
  ASSERT_GT(f.xy.size(), 50U);
  EXPECT_LE(f.xy.size(), 200U);
  ASSERT_EQ(f.descriptors.rows, static_cast<int>(f.xy.size()));
  for (int i = 0; i < f.descriptors.rows; ++i) EXPECT_NEAR(cv::norm(f.descriptors.row(i)), 1.0, 1e-4);
  for (const auto& p : f.xy) {
    EXPECT_GE(p.x(), 0.0);
    EXPECT_LE(p.x(), 320.0);
  }
  EXPECT_TRUE(detect_features(cv::Mat(240, 320, CV_8UC3, cv::Scalar(90, 90, 90)), 200).xy.empty());
  EXPECT_TRUE(detect_features(cv::Mat(), 200).xy.empty());
}
