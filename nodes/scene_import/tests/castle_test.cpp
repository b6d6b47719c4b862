// The Sceaux castle model (../shared/data/sceaux-castle): COLMAP 3.8, one
// SIMPLE_RADIAL camera, 11 views, 9011 points, mean reprojection error 0.51 px.
#include "ibrflow/scene_import/import.h"
#include "synth.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <algorithm>

using namespace ibrflow;
using namespace ibrflow::scene_import;

namespace {

const fs::path kCastle = fs::path(IBRFLOW_SHARED_DIR) / "data" / "sceaux-castle";

#define SKIP_WITHOUT_CASTLE()                                \
  if (!fs::exists(kCastle / "sparse" / "0" / "cameras.bin")) \
  GTEST_SKIP() << "castle data not found at " << kCastle << " (../shared is absent here)"

Imported castle(const std::string& model, bool images = false) {
  ImportOptions o;
  o.load_images = images;
  return import_scene(kCastle / model, o);
}

}  // namespace

TEST(Castle, TextAndBinaryImportIdentically) {
  SKIP_WITHOUT_CASTLE();
  const Imported b = castle("sparse/0"), t = castle("sparse-txt");
  EXPECT_EQ(b.format, Format::ColmapBinary);
  EXPECT_EQ(t.format, Format::ColmapText);
  ASSERT_EQ(b.scene.cameras.size(), 11u);
  EXPECT_EQ(b.scene.points.size(), 9011u);
  test::expect_same_scene(b.scene, t.scene);
  EXPECT_EQ(b.scene.cameras.front().name, "100_7100.jpg");  // name order
  EXPECT_EQ(b.scene.extra["camera_models"], json::array({"SIMPLE_RADIAL"}));
}

TEST(Castle, ReprojectionErrorIsTheModelsOwn) {
  SKIP_WITHOUT_CASTLE();
  const Imported b = castle("sparse/0"), t = castle("sparse-txt");
  const data::SceneSummary sb = data::summarize(b.scene), st = data::summarize(t.scene);
  EXPECT_EQ(sb.mean_reprojection_error_px, st.mean_reprojection_error_px);
  EXPECT_LT(sb.mean_reprojection_error_px, 1.0);
  // COLMAP's figure is 0.51 px in the distorted image; undistortion
  // stretches the periphery a little, so ours is close but not equal.
  EXPECT_NEAR(sb.mean_reprojection_error_px, 0.51, 0.1);
  EXPECT_NEAR(sb.mean_track_length, 4.83, 0.01);
  EXPECT_TRUE(b.warnings.empty()) << b.warnings.front();
  RecordProperty("mean_reprojection_error_px", std::to_string(sb.mean_reprojection_error_px));
}

TEST(Castle, ImagesAreUndistortedAtTheirSize) {
  SKIP_WITHOUT_CASTLE();
  const Imported r = castle("", true);  // the project folder: sparse/0 is found
  EXPECT_EQ(r.detected_from, "sparse/0/cameras.bin");
  ASSERT_EQ(r.images.size(), 11u);
  for (const auto& im : r.images) {
    EXPECT_EQ(im.cols, 1024);
    EXPECT_EQ(im.rows, 769);
    EXPECT_EQ(im.type(), CV_8UC3);
  }
  // Barrel distortion (k < 0) undistorted keeping K: every output pixel
  // samples the photo nearer its centre, so nothing comes out black, the
  // centre stays put and the periphery moves.
  const cv::Mat photo = cv::imread((kCastle / "images" / r.scene.cameras[0].name).string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(photo.empty());
  const cv::Mat& und = r.images[0];
  EXPECT_NE(und.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  const cv::Rect centre(502, 374, 20, 20), edge(0, 0, 60, 60);
  EXPECT_LT(cv::norm(und(centre), photo(centre), cv::NORM_L1) / (20 * 20 * 3), 3.0);
  EXPECT_GT(cv::norm(und(edge), photo(edge), cv::NORM_L1) / (60 * 60 * 3), 5.0);
}
