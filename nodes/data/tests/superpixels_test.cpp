// Superpixels, depth samples and planes: round trips and the errors a
// broken artifact gives (each must name the artifact folder and the file).
#include "ibrflow/data/superpixels.h"
#include "ibrflow/data/view_merge.h"

#include "ibrflow/data/image_set.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/hash.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

using namespace ibrflow;
using namespace ibrflow::data;
using ibrflow::test::TempDir;

namespace {

auto error_of(auto&& fn) { return ibrflow::test::error_of<DataError>(fn); }

// 4x3 image, three superpixels: columns 0-1 (id 0), column 2 (id 1), column 3 (id 2).
SuperpixelView small_view(const std::string& name) {
  SuperpixelView v;
  v.name = name;
  v.labels = cv::Mat(3, 4, CV_32S);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) v.labels.at<int>(y, x) = x < 2 ? 0 : x - 1;
  for (int k = 0; k < 3; ++k) {
    Superpixel s;
    s.id = k;
    s.pixels = k == 0 ? 6 : 3;
    s.centroid = {k == 0 ? 1.0 : k + 1.5, 1.5};
    s.bbox = k == 0 ? cv::Rect(0, 0, 2, 3) : cv::Rect(k + 1, 0, 1, 3);
    s.mean_lab = {50.25 + k, -3.5, 7.0 / 3.0};
    s.hist = {1.0f / 3.0f, 2.0f / 3.0f, 0.1f, 0.9f, 1.0f, 0.0f};
    if (k > 0) s.neighbours.push_back(k - 1);
    if (k < 2) s.neighbours.push_back(k + 1);
    v.superpixels.push_back(s);
  }
  return v;
}

Artifact write_superpixels(const fs::path& dir, const std::vector<SuperpixelView>& views, const cv::Mat& overlay = {}) {
  ArtifactWriter w(dir, DataType::Superpixels);
  SuperpixelWriter out(w);
  for (const auto& v : views) out.add(v, overlay);
  out.finish();
  return w.finish();
}

// Edits a file and its manifest line, as a writer with a bug would write
// it, so the readers' checks see it (an index's parse is kept per content
// hash: an edit the manifest does not know would be read as the original).
Artifact rewrite_json(const Artifact& a, const std::string& rel, const std::function<void(json&)>& edit) {
  json j = json::parse(read_file(a.dir() / rel));
  edit(j);
  std::ofstream(a.dir() / rel) << j.dump();
  json m = json::parse(read_file(a.dir() / "manifest.json"));
  m["files"][rel] = {{"bytes", fs::file_size(a.dir() / rel)}, {"sha256", sha256_file(a.dir() / rel)}};
  write_file_atomic(a.dir() / "manifest.json", m.dump(2) + "\n");
  return Artifact::open(a.dir());
}

void truncate_file(const fs::path& p, std::size_t keep) {
  const std::string s = read_file(p);
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s.substr(0, keep);
}

}  // namespace

TEST(Superpixels, RoundTripIsExact) {
  TempDir tmp;
  const cv::Mat overlay(3, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  const Artifact a = write_superpixels(tmp / "sp", {small_view("a"), small_view("b")}, overlay);
  EXPECT_FALSE(a.verify());
  ASSERT_EQ(superpixel_view_count(a), 2);
  EXPECT_EQ(a.meta().at("superpixels"), 6);
  EXPECT_TRUE(a.has_file("0001.boundaries.png"));
  const SuperpixelViewInfo info = superpixel_view_info(a, 1);
  EXPECT_EQ(info.name, "b");
  EXPECT_EQ(info.width, 4);
  EXPECT_EQ(info.height, 3);
  EXPECT_EQ(info.count, 3);
  EXPECT_EQ(superpixel_view_index(a), (std::map<std::string, int>{{"a", 0}, {"b", 1}}));
  const SuperpixelView want = small_view("b");
  const SuperpixelView got = read_superpixel_view(a, 1);
  EXPECT_EQ(got.name, "b");
  EXPECT_EQ(cv::norm(got.labels, want.labels, cv::NORM_INF), 0.0);
  ASSERT_EQ(got.superpixels.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const Superpixel &g = got.superpixels[k], &e = want.superpixels[k];
    EXPECT_EQ(g.id, e.id);
    EXPECT_EQ(g.pixels, e.pixels);
    EXPECT_EQ(g.centroid, e.centroid);
    EXPECT_EQ(g.bbox, e.bbox);
    EXPECT_EQ(g.mean_lab, e.mean_lab);
    EXPECT_EQ(g.hist, e.hist);  // floats round-trip bit for bit
    EXPECT_EQ(g.neighbours, e.neighbours);
  }
  EXPECT_EQ(cv::norm(read_superpixel_labels(a, 0), want.labels, cv::NORM_INF), 0.0);
}

TEST(Superpixels, WriterRefusesInconsistentViews) {
  TempDir tmp;
  ArtifactWriter w(tmp / "sp", DataType::Superpixels);
  SuperpixelWriter out(w);
  SuperpixelView v = small_view("a");
  v.labels.at<int>(2, 3) = 5;
  EXPECT_NE(error_of([&] { out.add(v); }).find("pixel (3, 2) has superpixel id 5"), std::string::npos);
  v = small_view("a");
  v.superpixels[1].neighbours = {1};
  EXPECT_NE(error_of([&] { out.add(v); }).find("neighbour 1"), std::string::npos);
  v = small_view("a");
  v.superpixels[2].id = 7;
  EXPECT_NE(error_of([&] { out.add(v); }).find("has id 7"), std::string::npos);
  v = small_view("a");
  v.labels.convertTo(v.labels, CV_16S);
  EXPECT_NE(error_of([&] { out.add(v); }).find("CV_32S"), std::string::npos);
  EXPECT_NE(error_of([&] { out.add(small_view("a"), cv::Mat(2, 2, CV_8UC3)); }).find("boundary"), std::string::npos);
  out.finish();
  EXPECT_NE(error_of([&] { out.add(small_view("a")); }).find("after finish"), std::string::npos);
}

TEST(Superpixels, TruncatedLabelsNameTheFile) {
  TempDir tmp;
  const Artifact a = write_superpixels(tmp / "sp", {small_view("a")});
  truncate_file(a.dir() / "0000.labels.npy", 100);
  const std::string e = error_of([&] { read_superpixel_view(a, 0); });
  EXPECT_NE(e.find("0000.labels.npy"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST(Superpixels, LabelsNotMatchingWidthAndHeight) {
  TempDir tmp;
  Artifact a = write_superpixels(tmp / "sp", {small_view("a")});
  a = rewrite_json(a, "superpixels.json", [](json& j) { j["views"][0]["width"] = 5; });
  const std::string e = error_of([&] { read_superpixel_labels(a, 0); });
  EXPECT_NE(e.find("0000.labels.npy"), std::string::npos) << e;
  EXPECT_NE(e.find("does not match"), std::string::npos) << e;
  EXPECT_NE(e.find(a.dir().string()), std::string::npos) << e;
}

TEST(Superpixels, CountMismatchBetweenIndexAndFeatures) {
  TempDir tmp;
  Artifact a = write_superpixels(tmp / "sp", {small_view("a")});
  a = rewrite_json(a, "0000.json", [](json& j) { j["superpixels"].erase(2); });
  const std::string e = error_of([&] { read_superpixel_view(a, 0); });
  EXPECT_NE(e.find("0000.json"), std::string::npos) << e;
  EXPECT_NE(e.find("count mismatch"), std::string::npos) << e;
}

TEST(Superpixels, OutOfRangeAndMissingIds) {
  TempDir tmp;
  const Artifact a = write_superpixels(tmp / "sp", {small_view("a")});
  cv::Mat L = small_view("a").labels.clone();
  L.at<int>(1, 1) = 3;
  write_npy<std::int32_t>(a.dir() / "0000.labels.npy", {3, 4}, L.ptr<std::int32_t>());
  std::string e = error_of([&] { read_superpixel_labels(a, 0); });
  EXPECT_NE(e.find("pixel (1, 1) has superpixel id 3, outside 0..2"), std::string::npos) << e;
  L = cv::Mat(3, 4, CV_32S, cv::Scalar(0));  // ids 1 and 2 have no pixel
  write_npy<std::int32_t>(a.dir() / "0000.labels.npy", {3, 4}, L.ptr<std::int32_t>());
  e = error_of([&] { read_superpixel_labels(a, 0); });
  EXPECT_NE(e.find("superpixel 1 has no pixel"), std::string::npos) << e;
  Artifact b = write_superpixels(tmp / "sp2", {small_view("a")});
  b = rewrite_json(b, "0000.json", [](json& j) { j["superpixels"][0]["neighbours"] = {9}; });
  e = error_of([&] { read_superpixel_view(b, 0); });
  EXPECT_NE(e.find("neighbour 9"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { read_superpixel_view(b, 1); }).find("view 1 requested"), std::string::npos);
}

TEST(Superpixels, WrongArtifactType) {
  TempDir tmp;
  ArtifactWriter w(tmp / "v", DataType::Value);
  w.write_json("value.json", 1);
  const Artifact a = w.finish();
  EXPECT_NE(error_of([&] { superpixel_view_count(a); }).find("not superpixels"), std::string::npos);
  EXPECT_NE(error_of([&] { read_depth_samples(a); }).find("not depth_samples"), std::string::npos);
}

namespace {

std::vector<DepthSampleView> sample_views() {
  DepthSampleView a{"a", {}, 3};
  a.samples.push_back({0, {0.5, 1.25}, 2.0, 1.0, kSampleReal});
  a.samples.push_back({2, {3.75, 0.1}, 1e-3, 0.25, kSampleSynthetic});
  a.samples.push_back({1, {2.5, 2.5}, 12345.678, 1.0, kSampleFromMesh});
  DepthSampleView b{"b", {}, 0};  // no samples, unknown count
  return {a, b};
}

Artifact write_samples(const fs::path& dir) {
  ArtifactWriter w(dir, DataType::DepthSamples);
  write_depth_samples(w, sample_views());
  return w.finish();
}

}  // namespace

TEST(DepthSamples, RoundTripIsExact) {
  TempDir tmp;
  const Artifact a = write_samples(tmp / "ds");
  EXPECT_FALSE(a.verify());
  const auto got = read_depth_samples(a);
  const auto want = sample_views();
  ASSERT_EQ(got.size(), 2u);
  for (std::size_t v = 0; v < 2; ++v) {
    EXPECT_EQ(got[v].name, want[v].name);
    EXPECT_EQ(got[v].superpixels, want[v].superpixels);
    ASSERT_EQ(got[v].samples.size(), want[v].samples.size());
    for (std::size_t k = 0; k < want[v].samples.size(); ++k) {
      const DepthSample &g = got[v].samples[k], &e = want[v].samples[k];
      EXPECT_EQ(g.superpixel, e.superpixel);
      EXPECT_EQ(g.xy, e.xy);
      EXPECT_EQ(g.depth, e.depth);
      EXPECT_EQ(g.weight, e.weight);
      EXPECT_EQ(g.flags, e.flags);
    }
  }
  const NpyArray raw = read_npy(a.dir() / "0000.samples.npy");  // the documented numpy form
  EXPECT_EQ(raw.dtype, "<f8");
  EXPECT_EQ(raw.shape, (std::vector<std::size_t>{3, 6}));
}

TEST(DepthSamples, WriterRefusesBadSamples) {
  TempDir tmp;
  ArtifactWriter w(tmp / "ds", DataType::DepthSamples);
  auto views = sample_views();
  views[0].samples[1].superpixel = 3;  // the view has 3 superpixels
  EXPECT_NE(error_of([&] { write_depth_samples(w, views); }).find("superpixel id 3 is outside 0..2"),
            std::string::npos);
  views = sample_views();
  views[0].samples[0].depth = -1;
  EXPECT_NE(error_of([&] { write_depth_samples(w, views); }).find("depth"), std::string::npos);
  views = sample_views();
  views[0].samples[0].weight = NAN;
  EXPECT_NE(error_of([&] { write_depth_samples(w, views); }).find("weight"), std::string::npos);
}

// A chunk reads its own views: the same views as a full read, and the count of all.
TEST(DepthSamples, AViewRangeReadsThoseViewsOnly) {
  TempDir tmp;
  const Artifact a = write_samples(tmp / "ds");
  int views = 0;
  const auto second = read_depth_samples(a, 1, 2, &views);
  EXPECT_EQ(views, 2);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].name, "b");
  EXPECT_TRUE(read_depth_samples(a, 2, 2).empty());
  const auto first = read_depth_samples(a, 0, 1);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].samples.size(), 3u);
  // The second view's file is not read: truncating it does not matter to the first.
  truncate_file(a.dir() / "0001.samples.npy", 10);
  EXPECT_EQ(read_depth_samples(a, 0, 1).size(), 1u);
  for (auto [f, l] : {std::pair{1, 3}, std::pair{-1, 1}, std::pair{2, 1}})
    EXPECT_NE(error_of([&] { read_depth_samples(a, f, l); }).find("asked of 2"), std::string::npos) << f << " " << l;
}

TEST(DepthSamples, TruncatedFile) {
  TempDir tmp;
  const Artifact a = write_samples(tmp / "ds");
  truncate_file(a.dir() / "0000.samples.npy", 64 + 6 * 8);
  const std::string e = error_of([&] { read_depth_samples(a); });
  EXPECT_NE(e.find("0000.samples.npy"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
}

TEST(DepthSamples, CountMismatchAndOutOfRangeId) {
  TempDir tmp;
  Artifact a = write_samples(tmp / "ds");
  a = rewrite_json(a, "depth_samples.json", [](json& j) { j["views"][0]["count"] = 4; });
  std::string e = error_of([&] { read_depth_samples(a); });
  EXPECT_NE(e.find("count mismatch"), std::string::npos) << e;
  EXPECT_NE(e.find("0000.samples.npy"), std::string::npos) << e;
  Artifact b = write_samples(tmp / "ds2");
  const std::vector<double> rows{5, 0.5, 0.5, 1.0, 1.0, 0};
  write_npy<double>(b.dir() / "0000.samples.npy", {1, 6}, rows.data());
  b = rewrite_json(b, "depth_samples.json", [](json& j) { j["views"][0]["count"] = 1; });
  e = error_of([&] { read_depth_samples(b); });
  EXPECT_NE(e.find("superpixel id 5 is outside 0..2"), std::string::npos) << e;
  EXPECT_NE(e.find("row 0"), std::string::npos) << e;
  const std::vector<double> bad_cols{0, 1, 2, 3, 4};
  write_npy<double>(b.dir() / "0000.samples.npy", {1, 5}, bad_cols.data());
  e = error_of([&] { read_depth_samples(b); });
  EXPECT_NE(e.find("expected shape [N, 6]"), std::string::npos) << e;
}

namespace {

std::vector<PlaneView> plane_views() {
  SuperpixelPlane p;
  p.n = Eigen::Vector3d(1, 2, 2) / 3.0;
  p.d = -4.5;
  p.median_depth = 4.25;
  p.inliers = 17;
  p.stability = 0.125;
  p.flags = kPlaneValid | kFrontoValid;
  SuperpixelPlane q;  // no depth at all
  return {PlaneView{"a", {p, q}}, PlaneView{"b", {}}};
}

}  // namespace

TEST(Planes, RoundTripIsExact) {
  TempDir tmp;
  ArtifactWriter w(tmp / "pl", DataType::Planes);
  write_planes(w, plane_views());
  const Artifact a = w.finish();
  const auto got = read_planes(a);
  const auto want = plane_views();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1].name, "b");
  EXPECT_TRUE(got[1].planes.empty());
  ASSERT_EQ(got[0].planes.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const SuperpixelPlane &g = got[0].planes[k], &e = want[0].planes[k];
    EXPECT_EQ(g.n, e.n);
    EXPECT_EQ(g.d, e.d);
    EXPECT_EQ(g.median_depth, e.median_depth);
    EXPECT_EQ(g.inliers, e.inliers);
    EXPECT_EQ(g.stability, e.stability);
    EXPECT_EQ(g.flags, e.flags);
  }
}

TEST(Planes, Errors) {
  TempDir tmp;
  ArtifactWriter w(tmp / "pl", DataType::Planes);
  auto views = plane_views();
  views[0].planes[0].n = {0, 0, 2};
  EXPECT_NE(error_of([&] { write_planes(w, views); }).find("unit normal"), std::string::npos);
  write_planes(w, plane_views());
  const Artifact a = w.finish();
  truncate_file(a.dir() / "0000.planes.npy", 70);
  std::string e = error_of([&] { read_planes(a); });
  EXPECT_NE(e.find("0000.planes.npy"), std::string::npos) << e;
  EXPECT_NE(e.find("truncated"), std::string::npos) << e;
  ArtifactWriter w2(tmp / "pl2", DataType::Planes);
  write_planes(w2, plane_views());
  Artifact b = w2.finish();
  b = rewrite_json(b, "planes.json", [](json& j) { j["views"][1]["count"] = 2; });
  e = error_of([&] { read_planes(b); });
  EXPECT_NE(e.find("0001.planes.npy"), std::string::npos) << e;
  EXPECT_NE(e.find("count mismatch"), std::string::npos) << e;
}
