// Dense feature maps per view: they round-trip bit for bit, and a damaged
// artifact is refused with the file and field named, not read as garbage.
#include "ibrflow/data/features.h"

#include "ibrflow/data/npy.h"
#include "ibrflow/fsutil.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <fstream>

using namespace ibrflow;
using namespace ibrflow::data;
using ibrflow::test::TempDir;

namespace {

auto error_of(auto&& fn) { return ibrflow::test::error_of<DataError>(fn); }

FeatureSet two_views() {
  FeatureSet f;
  f.kind = "test";
  f.channels = 3;
  f.options = {{"k", 2}};
  for (int i = 0; i < 2; ++i) {
    FeatureView v;
    v.name = "v" + std::to_string(i);
    v.camera.width = 5 + i, v.camera.height = 4, v.camera.fx = v.camera.fy = 10, v.camera.cx = 2, v.camera.cy = 2;
    v.map = cv::Mat(4, 5 + i, CV_32FC3);
    cv::randu(v.map, -1, 1);
    f.views.push_back(v);
  }
  return f;
}

Artifact write(const fs::path& dir, const FeatureSet& f) {
  ArtifactWriter w(dir, DataType::Features);
  write_features(w, f);
  return w.finish();
}

}  // namespace

TEST(Features, RoundTripBitForBitWithCamerasAndOptions) {
  TempDir tmp;
  const FeatureSet f = two_views();
  const FeatureSet back = read_features(write(tmp / "f", f));
  EXPECT_EQ(back.kind, "test");
  EXPECT_EQ(back.channels, 3);
  EXPECT_EQ(back.options, f.options);
  ASSERT_EQ(back.views.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.views[i].name, f.views[i].name);
    EXPECT_EQ(back.views[i].camera.width, f.views[i].camera.width);
    EXPECT_EQ(cv::norm(back.views[i].map, f.views[i].map, cv::NORM_INF), 0.0);
  }
}

TEST(Features, CameraAtSizeScalesPerAxis) {
  Camera c;
  c.width = 1024, c.height = 770, c.fx = 800, c.fy = 810, c.cx = 512, c.cy = 385;
  const Camera s = camera_at_size(c, 512, 385);
  EXPECT_EQ(s.width, 512);
  EXPECT_DOUBLE_EQ(s.fx, 400);
  EXPECT_DOUBLE_EQ(s.cy, 192.5);
  EXPECT_DOUBLE_EQ(s.fy, 405);
}

TEST(Features, DamagedArtifactsAreRefusedByFileAndField) {
  TempDir tmp;
  // A map whose shape disagrees with its camera.
  {
    const Artifact a = write(tmp / "a", two_views());
    write_npy<float>(a.dir() / "0000.test.npy", {4, 4, 3}, std::vector<float>(48, 0.0f).data());
    ArtifactWriter again(tmp / "a2", DataType::Features);
    fs::copy(a.dir(), again.dir(), fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    fs::remove(again.dir() / "manifest.json");
    const std::string e = error_of([&] { read_features(again.finish()); });
    EXPECT_NE(e.find("0000.test.npy"), std::string::npos) << e;
    EXPECT_NE(e.find("float32 [4, 5, 3]"), std::string::npos) << e;
  }
  // An index without its version, or with a kind that could name a path.
  {
    ArtifactWriter w(tmp / "b", DataType::Features);
    w.write_json("features.json", {{"kind", "test"}, {"channels", 3}, {"views", json::array()}});
    const std::string e = error_of([&] { read_features(w.finish()); });
    EXPECT_NE(e.find("ibrflow_features"), std::string::npos) << e;
  }
  {
    ArtifactWriter w(tmp / "c", DataType::Features);
    w.write_json("features.json",
                 {{"ibrflow_features", 1}, {"kind", "../x"}, {"channels", 3}, {"views", json::array()}});
    EXPECT_NE(error_of([&] { read_features(w.finish()); }).find("plain word"), std::string::npos);
  }
  {
    ArtifactWriter w(tmp / "d", DataType::Features);
    w.write_json("features.json",
                 {{"ibrflow_features", 1}, {"kind", "test"}, {"channels", 0}, {"views", json::array()}});
    EXPECT_NE(error_of([&] { read_features(w.finish()); }).find("channels"), std::string::npos);
  }
  // Another type altogether.
  {
    ArtifactWriter w(tmp / "e", DataType::Metrics);
    w.write_json("metrics.json", {{"values", json::object()}});
    EXPECT_FALSE(error_of([&] { read_features(w.finish()); }).empty());
  }
}
