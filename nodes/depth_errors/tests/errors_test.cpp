// The depth-error labels on scenes with known answers, rendered here by ray
// casting: a textured wall seen by five cameras along a street, with a
// textured pole in front of it. When the depth misses the pole, the pole's
// pixels must come out "missing occluder"; when the depth holds a floating
// square that is not in the photos, its pixels must come out "extra
// occluder"; where the depth is right, "reconstructed"; where there is
// none, "no geometry".
#include "ibrflow/depth_errors/errors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>

using namespace ibrflow;
using namespace ibrflow::depth_errors;
using Eigen::Vector3d;

namespace {

constexpr int kW = 240, kH = 180;
constexpr double kWallZ = 6, kPoleZ = 3.5, kPoleHalf = 0.08;

// Smooth value noise in the plane (u, v), period-free, deterministic.
double noise(double u, double v, std::uint32_t seed) {
  const auto hash = [&](int i, int j) {
    std::uint32_t h = static_cast<std::uint32_t>(i) * 73856093u ^ static_cast<std::uint32_t>(j) * 19349663u ^ seed;
    h ^= h >> 13, h *= 0x5bd1e995u, h ^= h >> 15;
    return (h & 0xffff) / 65535.0;
  };
  double total = 0, amp = 1, norm = 0;
  for (int octave = 0; octave < 3; ++octave, u *= 2.1, v *= 2.1, amp *= 0.5) {
    const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
    const double fu = u - i, fv = v - j;
    const double a = hash(i, j), b = hash(i + 1, j), c = hash(i, j + 1), d = hash(i + 1, j + 1);
    total += amp * ((1 - fv) * ((1 - fu) * a + fu * b) + fv * ((1 - fu) * c + fu * d));
    norm += amp;
  }
  return total / norm;
}

data::Camera camera(double x, int width = kW, int height = kH) {
  data::Camera c;
  c.name = "c" + std::to_string(static_cast<int>(std::lround(x * 10)));
  c.width = width, c.height = height;
  c.fx = c.fy = 220.0 * width / kW;
  c.cx = width / 2.0, c.cy = height / 2.0;
  c.t = -Vector3d(x, 0, 0);
  return c;
}

struct Surface {
  double z;  // a plane facing the cameras
  double x0, x1, y0, y1;
  std::uint32_t seed;
};

// The nearest surface hit by the ray through (u, v): depth and grey.
std::optional<std::pair<double, double>> cast(const data::Camera& c, double u, double v,
                                              const std::vector<Surface>& surfaces) {
  const Vector3d dir((u - c.cx) / c.fx, (v - c.cy) / c.fy, 1), C = c.centre();
  std::optional<std::pair<double, double>> best;
  for (const auto& s : surfaces) {
    const double t = (s.z - C.z()) / dir.z();
    const Vector3d X = C + t * dir;
    if (X.x() < s.x0 || X.x() > s.x1 || X.y() < s.y0 || X.y() > s.y1) continue;
    if (!best || t < best->first) best = {{t, noise(X.x() * 12 + 50, X.y() * 12 + 50, s.seed)}};
  }
  return best;
}

const Surface kWall{kWallZ, -50, 50, -50, 50, 1};
const Surface kPole{kPoleZ, -kPoleHalf, kPoleHalf, -50, 50, 2};
const Surface kBlob{3.0, 0.1, 0.5, -0.2, 0.2, 3};

// Radius 7 at 240 px: the default 15 at the 512 px ibr.feature.daisy
// describes a 1024 px photo at, about the same share of the view.
feature_daisy::DaisyOptions daisy_options() {
  feature_daisy::DaisyOptions o;
  o.radius = 7;
  return o;
}

struct Scene {
  std::vector<data::Camera> cameras;
  std::vector<cv::Mat> grey;
  std::vector<feature_daisy::DaisyLayers> daisy;
  std::vector<cv::Mat> depth, truth_mask;  // depth: what is labelled; mask: pixels of the tested surface
};

// Photos of `seen`, depth of `geometry`; the mask marks pixels whose
// nearest surface (in the photos or the depth) is `marked`.
Scene scene(const std::vector<Surface>& seen, const std::vector<Surface>& geometry, const Surface& marked) {
  Scene s;
  for (double x : {-0.6, -0.3, 0.0, 0.3, 0.6}) {
    const data::Camera c = camera(x);
    cv::Mat g(kH, kW, CV_32F), d(kH, kW, CV_32F), m(kH, kW, CV_8U, cv::Scalar(0));
    std::vector<Surface> all = seen;
    all.insert(all.end(), geometry.begin(), geometry.end());
    for (int y = 0; y < kH; ++y)
      for (int xx = 0; xx < kW; ++xx) {
        double sum = 0;
        for (int k = 0; k < 4; ++k) sum += cast(c, xx + 0.25 + 0.5 * (k % 2), y + 0.25 + 0.5 * (k / 2), seen)->second;
        g.at<float>(y, xx) = static_cast<float>(sum / 4);
        const auto hit = cast(c, xx + 0.5, y + 0.5, geometry);
        d.at<float>(y, xx) = hit ? static_cast<float>(hit->first) : 0.0f;
        const Vector3d dir((xx + 0.5 - c.cx) / c.fx, (y + 0.5 - c.cy) / c.fy, 1);
        const auto near = cast(c, xx + 0.5, y + 0.5, all);
        const double t = (marked.z - c.centre().z()) / dir.z();
        const Vector3d X = c.centre() + t * dir;
        if (near && std::abs(near->first - t) < 1e-9 && X.x() >= marked.x0 && X.x() <= marked.x1 &&
            X.y() >= marked.y0 && X.y() <= marked.y1)
          m.at<std::uint8_t>(y, xx) = 255;
      }
    s.cameras.push_back(c);
    s.grey.push_back(g);
    s.daisy.push_back(feature_daisy::compute_layers(g, daisy_options()));
    s.depth.push_back(d);
    s.truth_mask.push_back(m);
  }
  return s;
}

std::vector<ErrorView> views(const Scene& s) {
  std::vector<ErrorView> v;
  for (std::size_t i = 0; i < s.cameras.size(); ++i) {
    ErrorView e;
    e.camera = s.cameras[i];
    e.depth = s.depth[i];
    cv::merge(std::vector<cv::Mat>{s.grey[i], s.grey[i], s.grey[i]}, e.guide);
    e.daisy = &s.daisy[i];
    e.daisy_camera = s.cameras[i];
    v.push_back(e);
  }
  return v;
}

// Share of the pixels under `mask` (or outside it) that got `label`, in
// the middle view, away from the image border the DAISY support crosses.
double share(const ErrorResult& r, const Scene& s, int label, bool inside) {
  const cv::Mat& L = r.views[2].labels;
  const cv::Mat& M = s.truth_mask[2];
  long n = 0, hit = 0;
  for (int y = 20; y < kH - 20; ++y)
    for (int x = 20; x < kW - 20; ++x)
      if ((M.at<std::uint8_t>(y, x) != 0) == inside) {
        ++n;
        hit += L.at<std::uint8_t>(y, x) == label;
      }
  return n ? static_cast<double>(hit) / n : 0;
}

}  // namespace

TEST(DepthErrors, APoleMissingFromTheDepthIsAMissingOccluderAndTheSearchFindsItsDepth) {
  const Scene s = scene({kWall, kPole}, {kWall}, kPole);
  const ErrorResult r = label_depth_errors(views(s), ErrorOptions{});
  const double pole = share(r, s, kMissingOccluder, true), wall = share(r, s, kReconstructed, false);
  std::printf("pole: %.3f missing occluder; wall: %.3f reconstructed; energy %.1f -> %.1f\n", pole, wall,
              r.energy_initial, r.energy_final);
  EXPECT_GT(pole, 0.6);
  EXPECT_GT(wall, 0.8);
  EXPECT_LE(r.energy_final, r.energy_initial);
  // Linking each pixel to its point in other views (the thesis' multi-view
  // smoothness) pulls the pole towards the wall those views rightly see
  // there, which is why it is off by default.
  ErrorOptions linked;
  linked.lambda_multi = 0.25;
  const ErrorResult q = label_depth_errors(views(s), linked);
  EXPECT_GT(q.edges, r.edges);
  EXPECT_LT(share(q, s, kMissingOccluder, true), pole);
  // The search along the ray finds the pole's depth in front of the wall
  // the depth holds (what a correction can use); search_steps 0 turns it off.
  std::vector<double> found;
  for (std::size_t v = 0; v < r.views.size(); ++v)
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        if (s.truth_mask[v].at<std::uint8_t>(y, x) && r.views[v].labels.at<std::uint8_t>(y, x) == kMissingOccluder) {
          ASSERT_GT(r.views[v].front.at<float>(y, x), -1) << "a missing occluder label without a search";
          found.push_back(r.views[v].front_z.at<float>(y, x));
        }
  ASSERT_GT(found.size(), 100U);
  std::nth_element(found.begin(), found.begin() + static_cast<long>(found.size() / 2), found.end());
  const double median = found[found.size() / 2];
  std::printf("pole pixels' depth found in front: median %.3f (true %.2f, the depth's %.2f)\n", median, kPoleZ, kWallZ);
  EXPECT_NEAR(median, kPoleZ, 0.15 * kPoleZ);
  ErrorOptions off;
  off.search_steps = 0;
  const ErrorResult o = label_depth_errors(views(s), off);
  EXPECT_EQ(cv::countNonZero(o.views[2].front >= 0), 0) << "search_steps 0 searches nothing";
}

TEST(DepthErrors, AFloatingSquareNotInThePhotosIsAnExtraOccluder) {
  const Scene s = scene({kWall}, {kWall, kBlob}, kBlob);
  const ErrorResult r = label_depth_errors(views(s), ErrorOptions{});
  const double blob = share(r, s, kExtraOccluder, true), wall = share(r, s, kReconstructed, false);
  std::printf("blob: %.3f extra occluder; wall: %.3f reconstructed median %g\n", blob, wall, r.median_d);
  EXPECT_GT(blob, 0.6);
  EXPECT_GT(wall, 0.8);
}

TEST(DepthErrors, RightDepthIsReconstructedAndNoDepthIsNoGeometry) {
  Scene s = scene({kWall, kPole}, {kWall, kPole}, kPole);
  // A hole in the middle view's depth: forced "no geometry".
  s.depth[2](cv::Rect(30, 30, 40, 30)).setTo(0);
  const ErrorResult r = label_depth_errors(views(s), ErrorOptions{});
  const cv::Mat& L = r.views[2].labels;
  long hole = 0, bad = 0;
  for (int y = 30; y < 60; ++y)
    for (int x = 30; x < 70; ++x) hole += L.at<std::uint8_t>(y, x) == kNoGeometry;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) bad += L.at<std::uint8_t>(y, x) == kNoGeometry && s.depth[2].at<float>(y, x) > 0;
  EXPECT_EQ(hole, 40 * 30);
  EXPECT_EQ(bad, 0) << "a pixel with depth never gets no geometry";
  EXPECT_GT(share(r, s, kReconstructed, true), 0.8) << "the pole, now in the depth";
  EXPECT_GT(share(r, s, kReconstructed, false), 0.8);
}

TEST(DepthErrors, BadInputIsRefused) {
  const Scene s = scene({kWall}, {kWall}, kWall);
  std::vector<ErrorView> v = views(s);
  EXPECT_THROW(label_depth_errors({v[0]}, ErrorOptions{}), std::invalid_argument) << "one view";
  std::vector<ErrorView> bad = v;
  bad[1].depth = cv::Mat(10, 10, CV_32F, cv::Scalar(1));
  EXPECT_THROW(label_depth_errors(bad, ErrorOptions{}), std::invalid_argument) << "depth of another size";
  bad = v;
  bad[0].daisy = nullptr;
  EXPECT_THROW(label_depth_errors(bad, ErrorOptions{}), std::invalid_argument) << "no DAISY";
  ErrorOptions o;
  o.sigma = 1.0;
  EXPECT_THROW(label_depth_errors(v, o), std::invalid_argument) << "sigma outside (0, 1)";
  o = ErrorOptions{};
  o.search_back = 1.0;
  EXPECT_THROW(label_depth_errors(v, o), std::invalid_argument) << "a search behind to infinity";
  // No depth at all: every pixel is no geometry, nothing else to say.
  for (auto& e : v) e.depth = cv::Mat(kH, kW, CV_32F, cv::Scalar(0));
  const ErrorResult r = label_depth_errors(v, ErrorOptions{});
  EXPECT_EQ(cv::countNonZero(r.views[0].labels != kNoGeometry), 0);
}
