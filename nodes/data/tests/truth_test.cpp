// The synthetic ground truth reader: every part of every view, a
// materials-only read that neither loads nor needs the float arrays, and the
// errors broken files give (each must name the file and the view).
#include "ibrflow/data/truth.h"
#include "ibrflow/data/npy.h"

#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <functional>
#include <set>

using namespace ibrflow;
using namespace ibrflow::data;
using ibrflow::test::TempDir;

namespace {

constexpr int kW = 6, kH = 4;

auto error_of(auto&& fn) { return ibrflow::test::error_of<DataError>(fn); }

Camera camera(const std::string& name, double tx) {
  Camera c;
  c.name = name;
  c.width = kW, c.height = kH;
  c.fx = c.fy = 5, c.cx = 3, c.cy = 2;
  c.t = Eigen::Vector3d(tx, 0, 0);
  return c;
}

// Per-pixel values distinct per view, so a mixed-up file shows.
float depth_at(int view, int x, int y) { return 1.0f + float(view) + 0.1f * float(x) + 0.01f * float(y); }
std::uint8_t material_at(int view, int x, int y) { return static_cast<std::uint8_t>((x + y + view) % 3); }

struct Spec {
  std::set<std::string> skip;                      // files not written
  std::function<void(json&)> edit = [](json&) {};  // applied to depth.json before writing
  int material_width = kW;
  std::string flat_normal;  // this normal file written as [H, W]
};

// Two views: "a" (train, path index 0) and "b" (held out, path index 3).
Artifact write_truth(const TempDir& t, const Spec& s = {}) {
  ArtifactWriter w(t / "truth", DataType::DepthMaps);
  json views = json::array();
  const std::vector<std::pair<Camera, int>> cams{{camera("a", 0.0), 0}, {camera("b", 1.5), 3}};
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const auto& [cam, index] = cams[i];
    const int v = static_cast<int>(i);
    const std::string stem = "000" + std::to_string(index);
    const std::string depth = stem + ".depth.npy", normal = stem + ".normal.npy", material = stem + ".material.png";
    std::vector<float> d, n;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        d.push_back(depth_at(v, x, y));
        n.insert(n.end(), {0.0f, float(v), 1.0f});
      }
    if (!s.skip.count(depth)) write_npy<float>(w.path(depth), {kH, kW}, d.data());
    if (normal == s.flat_normal)
      write_npy<float>(w.path(normal), {kH, kW}, d.data());
    else if (!s.skip.count(normal))
      write_npy<float>(w.path(normal), {kH, kW, 3}, n.data());
    cv::Mat m(kH, s.material_width, CV_8U);
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < s.material_width; ++x) m.at<std::uint8_t>(y, x) = material_at(v, x, y);
    if (!s.skip.count(material)) {
      EXPECT_TRUE(cv::imwrite(w.path(material).string(), m));
    }
    views.push_back({{"name", cam.name},
                     {"split", v == 0 ? "train" : "heldout"},
                     {"index", index},
                     {"split_index", v},
                     {"files", {{"depth", depth}, {"normal", normal}, {"material", material}}},
                     {"camera", camera_to_json(cam)}});
  }
  json j = {{"ibrflow_depth", 1},
            {"count", 2},
            {"width", kW},
            {"height", kH},
            {"units", "m"},
            {"normal_frame", "world"},
            {"materials", json::array({{{"id", 0}, {"name", "none"}}, {{"id", 2}, {"name", "facade"}}})},
            {"views", views}};
  s.edit(j);
  w.write_json("depth.json", j);
  return w.finish();
}

Spec spec(const std::function<void(Spec&)>& set) {
  Spec s;
  set(s);
  return s;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(Truth, ReadsEveryPartOfEveryViewInOrder) {
  TempDir t;
  const Truth truth = read_truth(write_truth(t));
  EXPECT_EQ(truth.materials, (MaterialTable{{0, "none"}, {2, "facade"}}));
  ASSERT_EQ(truth.views.size(), 2u);
  for (int v = 0; v < 2; ++v) {
    const TruthView& tv = truth.views[std::size_t(v)];
    EXPECT_EQ(tv.name, v == 0 ? "a" : "b");
    EXPECT_EQ(tv.split, v == 0 ? "train" : "heldout");
    EXPECT_EQ(tv.index, v == 0 ? 0 : 3);
    EXPECT_EQ(tv.split_index, v);
    EXPECT_DOUBLE_EQ(tv.camera.t.x(), v == 0 ? 0.0 : 1.5);
    EXPECT_EQ(tv.camera.width, kW);
    ASSERT_EQ(tv.depth.type(), CV_32F);
    ASSERT_EQ(tv.normal.type(), CV_32FC3);
    ASSERT_EQ(tv.material.type(), CV_8U);
    ASSERT_EQ(tv.depth.size(), cv::Size(kW, kH));
    ASSERT_EQ(tv.normal.size(), cv::Size(kW, kH));
    ASSERT_EQ(tv.material.size(), cv::Size(kW, kH));
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        EXPECT_FLOAT_EQ(tv.depth.at<float>(y, x), depth_at(v, x, y));
        EXPECT_EQ(tv.normal.at<cv::Vec3f>(y, x), cv::Vec3f(0.0f, float(v), 1.0f));
        EXPECT_EQ(tv.material.at<std::uint8_t>(y, x), material_at(v, x, y));
      }
  }
}

TEST(Truth, MaterialsOnlyLeavesDepthAndNormalEmptyAndDoesNotNeedTheirFiles) {
  TempDir t;
  const Artifact a = write_truth(t, spec([](Spec& s) { s.skip = {"0000.depth.npy", "0003.normal.npy"}; }));
  const Truth truth = read_truth(a, TruthParts::materials_only());
  EXPECT_EQ(truth.materials.size(), 2u);
  ASSERT_EQ(truth.views.size(), 2u);
  for (const auto& tv : truth.views) {
    EXPECT_TRUE(tv.depth.empty()) << tv.name;
    EXPECT_TRUE(tv.normal.empty()) << tv.name;
    ASSERT_EQ(tv.material.size(), cv::Size(kW, kH)) << tv.name;
  }
  EXPECT_EQ(truth.views[1].material.at<std::uint8_t>(1, 2), material_at(1, 2, 1));
  // The full read of the same artifact needs the skipped files.
  const std::string e = error_of([&] { read_truth(a); });
  EXPECT_TRUE(contains(e, "view 'a'") && contains(e, "0000.depth.npy")) << e;
}

TEST(Truth, MissingMaterialFileNamesTheFileAndTheView) {
  TempDir t;
  const Artifact a = write_truth(t, spec([](Spec& s) { s.skip = {"0003.material.png"}; }));
  for (const TruthParts parts : {TruthParts::all(), TruthParts::materials_only()}) {
    const std::string e = error_of([&] { read_truth(a, parts); });
    EXPECT_TRUE(contains(e, "0003.material.png") && contains(e, "view 'b'") && contains(e, a.dir().string())) << e;
  }
}

TEST(Truth, MaterialMapOfAnotherSizeThanTheCameraIsRefused) {
  TempDir t;
  const Artifact a = write_truth(t, spec([](Spec& s) { s.material_width = kW + 1; }));
  const std::string e = error_of([&] { read_truth(a, TruthParts::materials_only()); });
  EXPECT_TRUE(contains(e, "0000.material.png") && contains(e, "7x4") && contains(e, "6x4")) << e;
}

TEST(Truth, FloatMapOfTheWrongShapeNamesTheFile) {
  TempDir t;
  const Artifact a = write_truth(t, spec([](Spec& s) { s.flat_normal = "0003.normal.npy"; }));
  const std::string e = error_of([&] { read_truth(a); });
  EXPECT_TRUE(contains(e, "0003.normal.npy") && contains(e, "view 'b'") && contains(e, "[4, 6, 3]")) << e;
  EXPECT_EQ(read_truth(a, TruthParts::materials_only()).views.size(), 2u);
}

TEST(Truth, MalformedDepthJsonNamesItAndTheView) {
  TempDir t;
  const auto no_camera = [](json& j) { j["views"][1].erase("camera"); };
  std::string e = error_of([&] { read_truth(write_truth(t, spec([&](Spec& s) { s.edit = no_camera; }))); });
  EXPECT_TRUE(contains(e, "depth.json") && contains(e, "view 1") && contains(e, "camera")) << e;

  TempDir t2;
  const auto no_materials = [](json& j) { j.erase("materials"); };
  const Artifact a2 = write_truth(t2, spec([&](Spec& s) { s.edit = no_materials; }));
  e = error_of([&] { read_truth(a2, TruthParts::materials_only()); });
  EXPECT_TRUE(contains(e, "depth.json") && contains(e, "materials")) << e;

  TempDir t3;
  const auto twice = [](json& j) { j["materials"].push_back({{"id", 2}, {"name", "glass"}}); };
  e = error_of([&] { read_truth(write_truth(t3, spec([&](Spec& s) { s.edit = twice; }))); });
  EXPECT_TRUE(contains(e, "material id 2 twice")) << e;

  TempDir t4;
  const auto other_format = [](json& j) { j["ibrflow_depth"] = 2; };
  e = error_of([&] { read_truth(write_truth(t4, spec([&](Spec& s) { s.edit = other_format; }))); });
  EXPECT_TRUE(contains(e, "depth.json") && contains(e, "'ibrflow_depth': 1")) << e;

  TempDir t5;
  ArtifactWriter w(t5 / "truth", DataType::DepthMaps);
  w.write_text("depth.json", "{\"views\": [");
  e = error_of([&] { read_truth(w.finish()); });
  EXPECT_TRUE(contains(e, "depth.json") && contains(e, "not valid JSON")) << e;
}
