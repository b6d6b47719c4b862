// Decoding artifacts for the preview panel, from their documented on-disk forms.
#include "ibrflow/editor/preview_data.h"

#include "ibrflow/artifact.h"
#include "ibrflow/data/npy.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <limits>

namespace ibrflow::editor {
namespace {

std::array<int, 4> pixel(const PreviewImage& im, int x, int y) {
  const std::size_t i =
      (static_cast<std::size_t>(y) * static_cast<std::size_t>(im.width) + static_cast<std::size_t>(x)) * 4;
  return {im.rgba[i], im.rgba[i + 1], im.rgba[i + 2], im.rgba[i + 3]};
}

TEST(EditorPreview, ImageSetGivesEveryImageInRgbaWithItsName) {
  test::TempDir t;
  ArtifactWriter w(t / "imgs", DataType::ImageSet);
  cv::Mat red(6, 8, CV_8UC3, cv::Scalar(0, 0, 255));  // BGR
  cv::imwrite(w.path("0000.png").string(), red);
  cv::Mat grey16(6, 8, CV_16UC1, cv::Scalar(65535));
  cv::imwrite(w.path("0001.png").string(), grey16);
  w.write_json("images.json", json{{"count", 2},
                                   {"width", 8},
                                   {"height", 6},
                                   {"channels", 3},
                                   {"encoding", "srgb8"},
                                   {"names", {"left", "right"}},
                                   {"files", {"0000.png", "0001.png"}}});
  w.finish();
  const PreviewData p = load_preview(t / "imgs");
  EXPECT_EQ(p.type, "images");
  ASSERT_EQ(p.images.size(), 2u);
  EXPECT_EQ(p.images[0].label, "left");
  EXPECT_EQ(p.images[0].width, 8);
  EXPECT_EQ(p.images[0].height, 6);
  EXPECT_EQ(pixel(p.images[0], 3, 2), (std::array<int, 4>{255, 0, 0, 255}));
  EXPECT_EQ(pixel(p.images[1], 0, 0), (std::array<int, 4>{255, 255, 255, 255})) << "16-bit scaled to 8";
}

TEST(EditorPreview, DepthIsColourMappedWithMissingDepthBlack) {
  test::TempDir t;
  ArtifactWriter w(t / "depth", DataType::DepthMaps);
  std::vector<float> z(10 * 4);
  for (int i = 0; i < 40; ++i) z[static_cast<std::size_t>(i)] = 1.0f + static_cast<float>(i % 10);
  z[0] = 0;
  z[1] = std::numeric_limits<float>::quiet_NaN();
  data::write_npy(w.path("0000.depth.npy"), {4, 10}, z.data());
  w.write_json("depth.json", json{{"views", json::array()}});
  w.finish();
  const PreviewData p = load_preview(t / "depth");
  ASSERT_EQ(p.images.size(), 1u);
  EXPECT_EQ(pixel(p.images[0], 0, 0), (std::array<int, 4>{0, 0, 0, 255}));
  EXPECT_EQ(pixel(p.images[0], 1, 0), (std::array<int, 4>{0, 0, 0, 255})) << "NaN shows as missing";
  EXPECT_NE(pixel(p.images[0], 2, 1), pixel(p.images[0], 9, 1)) << "near and far differ";
}

TEST(EditorPreview, FlatOrEmptyDepthMapsDoNotDivideByZero) {
  std::vector<float> flat(16, 2.5f), none(16, 0.0f);
  const PreviewImage a = colour_depth(flat.data(), 4, 4, "flat");
  const PreviewImage b = colour_depth(none.data(), 4, 4, "none");
  EXPECT_EQ(pixel(a, 0, 0), pixel(a, 3, 3));
  EXPECT_NE(pixel(a, 0, 0), (std::array<int, 4>{0, 0, 0, 255}));
  EXPECT_EQ(pixel(b, 2, 2), (std::array<int, 4>{0, 0, 0, 255}));
}

TEST(EditorPreview, SuperpixelLabelsWithoutAnOverlayShowBoundaries) {
  test::TempDir t;
  ArtifactWriter w(t / "sp", DataType::Superpixels);
  std::vector<std::int32_t> ids(6 * 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 6; ++x) ids[static_cast<std::size_t>(y * 6 + x)] = x < 3 ? 0 : 1;
  data::write_npy(w.path("0000.labels.npy"), {4, 6}, ids.data());
  w.write_json(
      "superpixels.json",
      json{{"views", {{{"name", "v0"}, {"width", 6}, {"height", 4}, {"count", 2}, {"labels", "0000.labels.npy"}}}}});
  w.finish();
  const PreviewData p = load_preview(t / "sp");
  ASSERT_EQ(p.images.size(), 1u);
  EXPECT_EQ(pixel(p.images[0], 2, 1), (std::array<int, 4>{255, 255, 255, 255})) << "the border column";
  EXPECT_NE(pixel(p.images[0], 0, 1), pixel(p.images[0], 4, 1)) << "two superpixels, two colours";
}

TEST(EditorPreview, OtherTypesShowTheirJson) {
  test::TempDir t;
  ArtifactWriter w(t / "v", DataType::Value);
  w.write_json("value.json", json{{"value", 42.5}});
  w.finish();
  const PreviewData p = load_preview(t / "v");
  EXPECT_TRUE(p.images.empty());
  EXPECT_NE(p.text.find("42.5"), std::string::npos) << p.text;
}

TEST(EditorPreview, AMissingFolderIsNamedInTheError) {
  test::TempDir t;
  try {
    load_preview(t / "nope");
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ibrflow::editor
