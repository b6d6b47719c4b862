// Depth samples and the mesh rasteriser on constructed scenes with known answers.
#include "ibrflow/depth_samples/depth_samples.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::depth_samples;

namespace {

constexpr int kW = 80, kH = 60, kBlock = 16;

data::Camera camera(int i) {
  data::Camera c;
  c.name = "v" + std::to_string(i);
  c.width = kW, c.height = kH, c.fx = c.fy = 70, c.cx = 40, c.cy = 30;
  c.R = Eigen::AngleAxisd(0.04 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
  c.t = -c.R * Eigen::Vector3d(0.4 * i, 0.05 * i, 0);
  return c;
}

// Three cameras looking down +Z at a grid of points on the plane z = 5,
// each point tracked in every view it projects into.
data::Scene plane_scene() {
  data::Scene s;
  for (int i = 0; i < 3; ++i) s.cameras.push_back(camera(i));
  for (int y = -6; y <= 6; ++y)
    for (int x = -8; x <= 10; ++x) {
      data::ScenePoint p;
      p.X = {0.3 * x + 0.01 * y, 0.3 * y, 5.0};
      for (int v = 0; v < 3; ++v) {
        Eigen::Vector2d px;
        const auto& c = s.cameras[static_cast<std::size_t>(v)];
        if (c.project(p.X, px) && px.x() >= 0 && px.x() < kW && px.y() >= 0 && px.y() < kH) p.track.push_back({v, px});
      }
      s.points.push_back(p);
    }
  return s;
}

// Square blocks: superpixel id from the pixel, so tests can predict it.
cv::Mat block_labels() {
  cv::Mat L(kH, kW, CV_32S);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) L.at<int>(y, x) = (y / kBlock) * ((kW + kBlock - 1) / kBlock) + x / kBlock;
  return L;
}
constexpr int kBlocks = ((kW + kBlock - 1) / kBlock) * ((kH + kBlock - 1) / kBlock);

int block_of(const Eigen::Vector2d& px) {
  return (static_cast<int>(px.y()) / kBlock) * ((kW + kBlock - 1) / kBlock) + static_cast<int>(px.x()) / kBlock;
}

data::DepthSampleView run_view(const data::Scene& s, int v, const DepthSampleParams& p = {},
                               const cv::Mat& mesh_depth = {}) {
  const auto lists = points_per_view(s, p.visibility);
  return samples_for_view(s, v, lists[static_cast<std::size_t>(v)], block_labels(), kBlocks, p, mesh_depth);
}

// A quad (two triangles) with corners a, b, c, d in order.
void add_quad(data::TriMesh& m, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
              const Eigen::Vector3d& d) {
  const int n = static_cast<int>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), {a, b, c, d});
  m.faces.push_back({n, n + 1, n + 2});
  m.faces.push_back({n, n + 2, n + 3});
}

// Depth along the ray through pixel centre (c, r) of `cam` (camera 0 is at
// the origin with R = I) to the plane n.X = k.
double ray_depth(const data::Camera& cam, int c, int r, const Eigen::Vector3d& n, double k) {
  const Eigen::Vector3d d((c + 0.5 - cam.cx) / cam.fx, (r + 0.5 - cam.cy) / cam.fy, 1.0);
  return k / n.dot(d);  // X = z d, so z = k / (n.d)
}

}  // namespace

TEST(DepthSamples, SamplesSitAtTheProjectedPositions) {
  const data::Scene s = plane_scene();
  for (int v = 0; v < 3; ++v) {
    const auto out = run_view(s, v);
    const auto& cam = s.cameras[static_cast<std::size_t>(v)];
    EXPECT_EQ(out.name, cam.name);
    EXPECT_EQ(out.superpixels, kBlocks);
    std::size_t expected = 0;
    for (const auto& p : s.points)
      for (const auto& o : p.track) expected += o.view == v;
    ASSERT_EQ(out.samples.size(), expected) << "view " << v;
    ASSERT_GT(expected, 50u);
    for (const auto& smp : out.samples) {
      // Find the point this sample came from: the one projecting there.
      bool found = false;
      for (const auto& p : s.points) {
        Eigen::Vector2d px;
        double z = 0;
        if (!cam.project(p.X, px, &z) || (px - smp.xy).norm() > 1e-9) continue;
        found = true;
        EXPECT_NEAR(smp.depth, z, 1e-9);
        EXPECT_NEAR(smp.depth, cam.to_camera(p.X).z(), 1e-9);
      }
      EXPECT_TRUE(found);
      EXPECT_EQ(smp.superpixel, block_of(smp.xy));
      EXPECT_EQ(smp.weight, 1.0);
      EXPECT_EQ(smp.flags, data::kSampleReal);
    }
    for (std::size_t k = 1; k < out.samples.size(); ++k)
      EXPECT_LE(out.samples[k - 1].superpixel, out.samples[k].superpixel);
  }
}

TEST(DepthSamples, PointsNotInTheTrackAreSkipped) {
  data::Scene s = plane_scene();
  // The centre point is seen by every camera but reconstructed from view 0 only.
  data::ScenePoint& p = s.points[s.points.size() / 2];
  Eigen::Vector2d px;
  ASSERT_TRUE(s.cameras[1].project(p.X, px));
  const std::size_t before = run_view(s, 1).samples.size();
  std::erase_if(p.track, [](const data::Observation& o) { return o.view != 0; });
  const auto after = run_view(s, 1);
  EXPECT_EQ(after.samples.size(), before - 1);
  for (const auto& smp : after.samples) EXPECT_GT((smp.xy - px).norm(), 1e-9);
  DepthSampleParams all;
  all.visibility = Visibility::ProjectAll;
  EXPECT_EQ(run_view(s, 1, all).samples.size(), before);
}

TEST(DepthSamples, PointsBehindTheCameraOrOutsideAreSkipped) {
  data::Scene s = plane_scene();
  const std::size_t before = run_view(s, 0).samples.size();
  data::ScenePoint behind;
  behind.X = {0.1, 0.1, -5.0};  // would project inside the image if z were flipped
  behind.track = {{0, {40, 30}}};
  data::ScenePoint outside;
  outside.X = {50, 0, 5};
  outside.track = {{0, {0, 0}}};
  data::ScenePoint too_near;
  too_near.X = {0, 0, 1e-7};
  too_near.track = {{0, {40, 30}}};
  s.points.insert(s.points.end(), {behind, outside, too_near});
  EXPECT_EQ(run_view(s, 0).samples.size(), before);
  DepthSampleParams all;
  all.visibility = Visibility::ProjectAll;
  for (const auto& smp : run_view(s, 0, all).samples) EXPECT_GT(smp.depth, 0.0);
}

TEST(DepthSamples, EmptyPointCloudGivesNoSamples) {
  data::Scene s = plane_scene();
  s.points.clear();
  const auto out = run_view(s, 2);
  EXPECT_TRUE(out.samples.empty());
  const SampleStats st = sample_stats(out);
  EXPECT_EQ(st.samples, 0u);
  EXPECT_EQ(st.fraction_with_three(), 0.0);
  EXPECT_EQ(st.mean_per_superpixel(), 0.0);
}

TEST(DepthSamples, DuplicateTrackEntriesGiveOneSample) {
  data::Scene s = plane_scene();
  s.points.resize(1);
  s.points[0].X = {0, 0, 5};
  s.points[0].track = {{0, {40, 30}}, {0, {40, 30}}};
  EXPECT_EQ(run_view(s, 0).samples.size(), 1u);
}

TEST(Rasterize, FrontoParallelQuadHasExactDepth) {
  data::TriMesh m;
  add_quad(m, {-1, -1, 2}, {1, -1, 2}, {1, 1, 2}, {-1, 1, 2});
  const cv::Mat d = rasterize_depth(m, camera(0), 1e-4);
  ASSERT_EQ(d.size(), cv::Size(kW, kH));
  // The quad spans x in [-35, 35] px around the centre at depth 2.
  EXPECT_NEAR(d.at<double>(30, 40), 2.0, 1e-12);
  EXPECT_NEAR(d.at<double>(0, 10), 2.0, 1e-12);
  EXPECT_EQ(d.at<double>(30, 2), 0.0);  // x = 2.5 px is outside (edge at 5 px)
}

TEST(Rasterize, TiltedPlaneIsPerspectiveCorrect) {
  const Eigen::Vector3d n = Eigen::Vector3d(-0.3, 0.2, 1).normalized();
  const double k = 4.0;  // n.X = k
  auto on_plane = [&](double x, double y) { return Eigen::Vector3d(x, y, (k - n.x() * x - n.y() * y) / n.z()); };
  data::TriMesh m;
  add_quad(m, on_plane(-4, -4), on_plane(4, -4), on_plane(4, 4), on_plane(-4, 4));
  const data::Camera cam = camera(0);
  const cv::Mat d = rasterize_depth(m, cam, 1e-4);
  int checked = 0;
  for (int r = 0; r < kH; r += 7)
    for (int c = 0; c < kW; c += 5) {
      ASSERT_GT(d.at<double>(r, c), 0) << r << "," << c;
      EXPECT_NEAR(d.at<double>(r, c), ray_depth(cam, c, r, n, k), 1e-9);
      ++checked;
    }
  EXPECT_GT(checked, 50);
}

TEST(Rasterize, GroundPlaneBehindTheCameraIsClipped) {
  // y = 1 (below the camera, +Y is down), from 10 units behind to 30 ahead.
  data::TriMesh m;
  add_quad(m, {-20, 1, -10}, {20, 1, -10}, {20, 1, 30}, {-20, 1, 30});
  const data::Camera cam = camera(0);
  const cv::Mat d = rasterize_depth(m, cam, 1e-3);
  for (int r = 0; r < kH; ++r) {
    const double dy = (r + 0.5 - cam.cy) / cam.fy;
    const double z = dy > 0 ? 1.0 / dy : 0;  // where the ray meets y = 1
    if (z > 0 && z < 29) {
      EXPECT_NEAR(d.at<double>(r, 40), z, 1e-9) << r;
    } else if (dy < 0) {
      EXPECT_EQ(d.at<double>(r, 40), 0.0) << r;
    }
  }
}

TEST(DepthSamples, MeshSamplesOnlyOnTheFrontSurface) {
  data::Scene s = plane_scene();
  s.points.clear();
  data::TriMesh m;
  // Front, small; its edges (at 40 +- 17.85 px) avoid pixel centres, which are on ties.
  add_quad(m, {-0.51, -0.51, 2}, {0.51, -0.51, 2}, {0.51, 0.51, 2}, {-0.51, 0.51, 2});
  add_quad(m, {-20, -20, 6}, {20, -20, 6}, {20, 20, 6}, {-20, 20, 6});  // back, everywhere
  const data::Camera& cam = s.cameras[0];
  const cv::Mat depth = rasterize_depth(m, cam, 1e-4);
  DepthSampleParams p;
  p.mesh_step = 2;
  p.mesh_weight = 0.5;
  const auto out = run_view(s, 0, p, depth);
  ASSERT_EQ(out.samples.size(), static_cast<std::size_t>((kW / 2) * (kH / 2)));
  int front = 0;
  for (const auto& smp : out.samples) {
    EXPECT_EQ(smp.flags, data::kSampleFromMesh);
    EXPECT_EQ(smp.weight, 0.5);
    EXPECT_EQ(smp.superpixel, block_of(smp.xy));
    const double half = 0.51 * cam.fx / 2;  // the front quad's half width in px
    const bool inside = std::abs(smp.xy.x() - cam.cx) < half && std::abs(smp.xy.y() - cam.cy) < half;
    EXPECT_NEAR(smp.depth, inside ? 2.0 : 6.0, 1e-9) << smp.xy.transpose();
    front += inside;
  }
  EXPECT_GT(front, 100);
  // Fully occluded: a back mesh behind a front one that covers the view.
  data::TriMesh hidden;
  add_quad(hidden, {-20, -20, 2}, {20, -20, 2}, {20, 20, 2}, {-20, 20, 2});
  add_quad(hidden, {-1, -1, 6}, {1, -1, 6}, {1, 1, 6}, {-1, 1, 6});
  for (const auto& smp : run_view(s, 0, p, rasterize_depth(hidden, cam, 1e-4)).samples)
    EXPECT_NEAR(smp.depth, 2.0, 1e-9);
}

TEST(DepthSamples, StatsCountSuperpixelsWithThreeSamples) {
  data::DepthSampleView v{"v", {}, 4};
  for (int k : {0, 0, 0, 1, 1, 3, 3, 3, 3})
    v.samples.push_back({k, {0.5, 0.5}, 1.0, 1.0, k == 3 ? data::kSampleFromMesh : 0});
  const SampleStats s = sample_stats(v);
  EXPECT_EQ(s.with_three, 2);
  EXPECT_EQ(s.from_mesh, 4u);
  EXPECT_EQ(s.from_points, 5u);
  EXPECT_DOUBLE_EQ(s.fraction_with_three(), 0.5);
  EXPECT_DOUBLE_EQ(s.mean_per_superpixel(), 9.0 / 4.0);
}
