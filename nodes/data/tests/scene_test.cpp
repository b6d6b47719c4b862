#include "ibrflow/data/image_set.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/fsutil.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>

using namespace ibrflow;
using namespace ibrflow::data;

namespace {

// Cameras on a line looking down +Z at points on a plane z = 5, offset far
// from the origin to exercise normalisation.
Scene make_scene(const Eigen::Vector3d& offset, int views = 3) {
  Scene s;
  s.format = "test";
  for (int i = 0; i < views; ++i) {
    Camera c;
    c.name = "v" + std::to_string(i);
    c.width = 64, c.height = 48, c.fx = c.fy = 50, c.cx = 32, c.cy = 24;
    c.R = Eigen::AngleAxisd(0.05 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const Eigen::Vector3d centre = offset + Eigen::Vector3d(0.5 * i, 0, 0);
    c.t = -c.R * centre;
    s.cameras.push_back(c);
  }
  for (int y = -2; y <= 2; ++y)
    for (int x = -3; x <= 3; ++x) {
      ScenePoint p;
      p.X = offset + Eigen::Vector3d(0.4 * x, 0.3 * y, 5.0);
      p.rgb = {std::uint8_t(10 * (x + 3)), 100, 200};
      for (int v = 0; v < views; ++v) {
        Eigen::Vector2d px;
        if (s.cameras[std::size_t(v)].project(p.X, px)) p.track.push_back({v, px});
      }
      s.points.push_back(p);
    }
  return s;
}

std::vector<cv::Mat> images_for(const Scene& s) {
  std::vector<cv::Mat> im;
  for (const auto& c : s.cameras) im.emplace_back(c.height, c.width, CV_8UC3, cv::Scalar(1, 2, 3));
  return im;
}

double max_reprojection_error(const Scene& s) {
  double e = 0;
  for (const auto& p : s.points)
    for (const auto& o : p.track) {
      Eigen::Vector2d px;
      EXPECT_TRUE(s.cameras[std::size_t(o.view)].project(p.X, px));
      e = std::max(e, (px - o.xy).norm());
    }
  return e;
}

}  // namespace

TEST(Scene, NormalisationKeepsProjectionsAndMapsBack) {
  const Eigen::Vector3d offset(1e6, -2e6, 3e6);
  Scene s = make_scene(offset);
  const Scene user = s;
  const Similarity sim = normalise_scene(s);
  EXPECT_LT(max_reprojection_error(s), 1e-6);
  EXPECT_LT(s.cameras[1].centre().norm(), 1.0) << "median camera not at the origin";
  for (std::size_t i = 0; i < s.points.size(); ++i)
    EXPECT_LT((s.to_internal.invert(s.points[i].X) - user.points[i].X).norm(), 1e-6);
  EXPECT_NEAR(sim.scale, s.to_internal.scale, 1e-15);
  const SceneSummary sum = summarize(s);
  EXPECT_EQ(sum.views, 3);
  EXPECT_EQ(sum.points, 35u);
  EXPECT_LT(sum.mean_reprojection_error_px, 1e-6);
  EXPECT_NEAR(sum.mean_track_length, 3.0, 1e-12);
}

TEST(Scene, DegenerateScenesAreRefused) {
  Scene empty;
  EXPECT_THROW(normalise_scene(empty), DataError);
  Scene one = make_scene(Eigen::Vector3d::Zero(), 1);
  one.points.clear();  // a single camera and nothing to measure distance to
  EXPECT_THROW(normalise_scene(one), DataError);
  Scene single = make_scene(Eigen::Vector3d::Zero(), 1);  // one view with points is fine
  EXPECT_NO_THROW(normalise_scene(single));
}

TEST(Scene, CheckNamesTheBadValue) {
  Scene s = make_scene(Eigen::Vector3d::Zero());
  s.cameras[1].t.x() = std::nan("");
  try {
    check_scene(s, "here");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("camera 1 ('v1') has a non-finite value"), std::string::npos) << e.what();
  }
  s = make_scene(Eigen::Vector3d::Zero());
  s.points[4].track.push_back({9, {0, 0}});
  EXPECT_THROW(check_scene(s, "here"), DataError);
  s = make_scene(Eigen::Vector3d::Zero());
  s.cameras[0].R(0, 0) = 2;
  EXPECT_THROW(check_scene(s, "here"), DataError);
}

TEST(Scene, FolderFormRoundTrips) {
  test::TempDir t;
  Scene s = make_scene(Eigen::Vector3d(3, 2, 1));
  normalise_scene(s);
  s.mesh = TriMesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}};
  s.extra["note"] = "x";
  ArtifactWriter w(t / "scene", DataType::Scene);
  write_scene(w, s, images_for(s));
  const Artifact a = w.finish();
  EXPECT_FALSE(a.verify());
  const Scene r = read_scene(a);
  ASSERT_EQ(r.cameras.size(), s.cameras.size());
  for (std::size_t i = 0; i < r.cameras.size(); ++i) {
    EXPECT_EQ(r.cameras[i].name, s.cameras[i].name);
    EXPECT_TRUE(r.cameras[i].R.isApprox(s.cameras[i].R, 1e-15));
    EXPECT_TRUE(r.cameras[i].t.isApprox(s.cameras[i].t, 1e-15));
    const cv::Mat im = read_scene_image(a, r.cameras[i]);
    EXPECT_EQ(im.at<cv::Vec3b>(0, 0), cv::Vec3b(1, 2, 3));
  }
  ASSERT_EQ(r.points.size(), s.points.size());
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    EXPECT_EQ(r.points[i].X, s.points[i].X);  // doubles stored exactly
    EXPECT_EQ(r.points[i].rgb, s.points[i].rgb);
    EXPECT_EQ(r.points[i].track.size(), s.points[i].track.size());
  }
  EXPECT_LT(max_reprojection_error(r), 1e-9);
  ASSERT_TRUE(r.mesh);
  EXPECT_EQ(r.mesh->faces.size(), 1u);
  EXPECT_EQ(r.extra.at("note"), "x");
  EXPECT_DOUBLE_EQ(r.to_internal.scale, s.to_internal.scale);
  EXPECT_EQ(a.meta().at("summary").at("views"), 3);
}

TEST(Scene, WriteRefusesImagesThatDoNotFit) {
  test::TempDir t;
  Scene s = make_scene(Eigen::Vector3d::Zero());
  auto im = images_for(s);
  im[2] = cv::Mat(10, 10, CV_8UC3);
  ArtifactWriter w(t / "scene", DataType::Scene);
  try {
    write_scene(w, s, im);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("image 2 ('v2') is 10x10"), std::string::npos) << e.what();
  }
  im.pop_back();
  EXPECT_THROW(write_scene(w, s, im), DataError);
}

TEST(Scene, TruncatedFilesAreClearErrors) {
  test::TempDir t;
  Scene s = make_scene(Eigen::Vector3d::Zero());
  ArtifactWriter w(t / "scene", DataType::Scene);
  write_scene(w, s, images_for(s));
  Artifact a = w.finish();
  const std::string ply = read_file(a.file("points.ply"));
  write_file_atomic(a.file("points.ply"), ply.substr(0, ply.size() - 40));
  try {
    read_scene(a);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("points.ply"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

// A chunk reads its cameras alone, or its own views' observations of every
// point; a bad view in a row it drops is still named.
TEST(Scene, PartsReadCamerasOnlyOrTheObservationsOfAViewRange) {
  test::TempDir t;
  Scene s = make_scene(Eigen::Vector3d::Zero(), 4);
  s.mesh = TriMesh{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}};
  ArtifactWriter w(t / "scene", DataType::Scene);
  write_scene(w, s, images_for(s));
  const Artifact a = w.finish();
  const Scene all = read_scene(a);

  const Scene cams = read_scene(a, {.points = false});
  ASSERT_EQ(cams.cameras.size(), 4u);
  EXPECT_TRUE(cams.cameras[3].R.isApprox(all.cameras[3].R, 1e-15));
  EXPECT_TRUE(cams.points.empty());
  EXPECT_FALSE(cams.mesh);

  const Scene mid = read_scene(a, {.mesh = false, .first_view = 1, .end_view = 3});
  ASSERT_EQ(mid.points.size(), all.points.size()) << "point indices must stay the scene's";
  EXPECT_FALSE(mid.mesh);
  std::size_t kept = 0, in_range = 0;
  for (std::size_t i = 0; i < all.points.size(); ++i) {
    EXPECT_EQ(mid.points[i].X, all.points[i].X);
    std::vector<int> want;
    for (const auto& o : all.points[i].track)
      if (o.view >= 1 && o.view < 3) want.push_back(o.view);
    std::vector<int> got;
    for (const auto& o : mid.points[i].track) got.push_back(o.view);
    EXPECT_EQ(got, want) << "point " << i;
    kept += got.size(), in_range += want.size();
  }
  EXPECT_GT(kept, 0u);
  EXPECT_EQ(kept, in_range);

  // View 7 of 4 cameras, in a row of view 0's point: outside the range read.
  const NpyArray tr = read_npy(a.file("tracks.npy"));
  std::vector<double> rows(tr.as<double>(), tr.as<double>() + tr.count());
  rows[1] = 7;
  write_npy<double>(a.dir() / "tracks.npy", {tr.count() / 4, 4}, rows.data());
  try {
    read_scene(a, {.first_view = 1, .end_view = 3});
    FAIL() << "a row naming view 7 of 4 was dropped unchecked";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("tracks.npy row 0 names view 7 of 4"), std::string::npos) << e.what();
  }
}

TEST(Npy, RoundTripAndErrors) {
  test::TempDir t;
  const std::vector<float> v{1.5f, -2.f, 3.f, 4.f, 5.f, 6.f};
  write_npy<float>(t / "a.npy", {2, 3}, v.data());
  const NpyArray a = read_npy(t / "a.npy");
  EXPECT_EQ(a.dtype, "<f4");
  EXPECT_EQ(a.shape, (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(a.as<float>()[0], 1.5f);
  EXPECT_EQ(a.as<float>()[5], 6.f);
  const std::string raw = read_file(t / "a.npy");
  EXPECT_EQ((raw.find('\n') + 1) % 64, 0u) << "data must start 64-byte aligned";
  write_file_atomic(t / "b.npy", raw.substr(0, raw.size() - 3));
  EXPECT_THROW(read_npy(t / "b.npy"), DataError);
  write_file_atomic(t / "c.npy", "hello");
  EXPECT_THROW(read_npy(t / "c.npy"), DataError);
  const std::vector<std::int32_t> one{7};
  write_npy<std::int32_t>(t / "d.npy", {1}, one.data());
  EXPECT_EQ(read_npy(t / "d.npy").shape, (std::vector<std::size_t>{1}));
  write_npy<std::int32_t>(t / "e.npy", {0, 4}, one.data());
  EXPECT_EQ(read_npy(t / "e.npy").count(), 0u);
}

TEST(Npy, ARowRangeReadsThoseRowsAndARangeOutsideIsNamed) {
  test::TempDir t;
  std::vector<double> v(30);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = 0.5 * static_cast<double>(i);
  write_npy<double>(t / "a.npy", {10, 3}, v.data());
  NpyReader r(t / "a.npy");
  EXPECT_EQ(r.rows(), 10u);
  EXPECT_EQ(r.row_bytes(), 24u);
  std::vector<double> got(6);
  r.read_rows(3, 2, got.data());
  EXPECT_EQ(got, std::vector<double>(v.begin() + 9, v.begin() + 15));
  try {
    r.read_rows(9, 2, got.data());
    FAIL() << "rows past the end were read";
  } catch (const DataError& e) {
    EXPECT_NE(std::string(e.what()).find("rows [9, 11) asked of 10"), std::string::npos) << e.what();
  }
}

// More observations than one block of the scene reader's scan (32,768
// rows): every track comes back whole, and a view range keeps its own.
TEST(Scene, TracksLongerThanOneReadBlockRoundTrip) {
  test::TempDir t;
  Scene s = make_scene(Eigen::Vector3d::Zero(), 2);
  s.points.clear();
  for (int i = 0; i < 20000; ++i) {
    ScenePoint p;
    p.X = Eigen::Vector3d(1e-4 * i, 0, 5);
    for (int view = 0; view < 2; ++view) p.track.push_back({view, {10.0 + view, 1e-3 * i}});
    s.points.push_back(p);
  }
  ArtifactWriter w(t / "scene", DataType::Scene);
  write_scene(w, s, images_for(s));
  const Artifact a = w.finish();
  const Scene all = read_scene(a);
  const Scene second = read_scene(a, {.first_view = 1, .end_view = 2});
  ASSERT_EQ(all.points.size(), s.points.size());
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    ASSERT_EQ(all.points[i].track.size(), 2u) << i;
    EXPECT_EQ(all.points[i].track[1].xy, s.points[i].track[1].xy) << i;
    ASSERT_EQ(second.points[i].track.size(), 1u) << i;
    EXPECT_EQ(second.points[i].track[0].view, 1);
  }
}
