#include "synth.h"

#include "ibrflow/data/image_set.h"

#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>

#include <fstream>
#include <random>
#include <sstream>

namespace ibrflow::test {

data::Scene make_scene(const SynthOptions& o) {
  data::Scene s;
  s.format = "synthetic";
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < o.views; ++i) {
    const double a = o.views > 1 ? -0.6 + 1.2 * i / (o.views - 1) : 0.0;
    Eigen::Vector3d C(o.radius * std::sin(a), -0.5 + 0.1 * i, -o.radius * std::cos(a));
    if (i == 1 && o.pair_baseline > 0) {
      const double a0 = o.views > 1 ? -0.6 : 0.0;
      C = Eigen::Vector3d(o.radius * std::sin(a0), -0.5, -o.radius * std::cos(a0)) +
          Eigen::Vector3d(o.pair_baseline, 0, 0);
    }
    const Eigen::Vector3d z = (-C).normalized();
    const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
    const Eigen::Vector3d y = z.cross(x);
    data::Camera c;
    c.name = "view_" + std::to_string(i) + ".png";
    c.width = o.width, c.height = o.height;
    c.fx = c.fy = o.focal;
    c.cx = 0.5 * o.width, c.cy = 0.5 * o.height;
    c.R.row(0) = x.transpose(), c.R.row(1) = y.transpose(), c.R.row(2) = z.transpose();
    c.t = -c.R * (C + o.offset);
    s.cameras.push_back(c);
  }
  for (int k = 0; s.points.size() < static_cast<std::size_t>(o.points) && k < 100 * o.points; ++k) {
    data::ScenePoint p;
    p.X = Eigen::Vector3d(u(rng), u(rng), u(rng)) + o.offset;
    p.rgb = {static_cast<std::uint8_t>(rng() % 256), static_cast<std::uint8_t>(rng() % 256),
             static_cast<std::uint8_t>(rng() % 256)};
    p.error = 0.25;  // exactly representable as the float points.ply keeps
    for (int v = 0; v < o.views; ++v) {
      Eigen::Vector2d px;
      const auto& c = s.cameras[static_cast<std::size_t>(v)];
      if (c.project(p.X, px) && px.x() > 1 && px.y() > 1 && px.x() < c.width - 1 && px.y() < c.height - 1)
        p.track.push_back({v, px});
    }
    if (p.track.size() >= 2 || (o.views == 1 && !p.track.empty())) s.points.push_back(std::move(p));
  }
  return s;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

void write_images(const data::Scene& s, const fs::path& dir) {
  fs::create_directories(dir);
  cv::RNG rng(3);
  for (const auto& c : s.cameras) {
    cv::Mat m(c.height, c.width, CV_8UC3);
    rng.fill(m, cv::RNG::UNIFORM, 0, 256);
    ASSERT_TRUE(cv::imwrite((dir / c.name).string(), m));
  }
}

double max_reprojection_error(const data::Scene& s) {
  double worst = 0;
  for (const auto& p : s.points)
    for (const auto& o : p.track) {
      Eigen::Vector2d px;
      if (!s.cameras.at(static_cast<std::size_t>(o.view)).project(p.X, px)) return INFINITY;
      worst = std::max(worst, (px - o.xy).norm());
    }
  return worst;
}

void expect_same_scene(const data::Scene& a, const data::Scene& b) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (std::size_t i = 0; i < a.cameras.size(); ++i) {
    const auto &x = a.cameras[i], &y = b.cameras[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.width, y.width);
    EXPECT_EQ(x.height, y.height);
    EXPECT_EQ(x.fx, y.fx);
    EXPECT_EQ(x.fy, y.fy);
    EXPECT_EQ(x.cx, y.cx);
    EXPECT_EQ(x.cy, y.cy);
    EXPECT_EQ(x.R, y.R) << "camera " << i;
    EXPECT_EQ(x.t, y.t) << "camera " << i;
  }
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    const auto &p = a.points[i], &q = b.points[i];
    EXPECT_EQ(p.X, q.X) << "point " << i;
    EXPECT_EQ(p.rgb, q.rgb) << "point " << i;
    ASSERT_EQ(p.track.size(), q.track.size()) << "point " << i;
    for (std::size_t k = 0; k < p.track.size(); ++k) {
      EXPECT_EQ(p.track[k].view, q.track[k].view);
      EXPECT_EQ(p.track[k].xy, q.track[k].xy);
    }
  }
  EXPECT_EQ(a.mesh.has_value(), b.mesh.has_value());
  EXPECT_EQ(a.to_internal.scale, b.to_internal.scale);
  EXPECT_EQ(a.to_internal.R, b.to_internal.R);
  EXPECT_EQ(a.to_internal.t, b.to_internal.t);
}

std::string data_error(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const data::DataError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected data::DataError, got: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected data::DataError, nothing was thrown";
  return {};
}

}  // namespace ibrflow::test
