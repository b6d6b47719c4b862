// Drawing strokes in the preview (no window): what a drag records, that every
// change is on disk at once, undo and clear, and where the mouse falls on an
// image drawn at another size.
#include "ibrflow/editor/stroke_editor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

namespace ibrflow::editor {
namespace {

TEST(StrokeEditor, EachFinishedStrokeIsOnDiskAndUndoRemovesIt) {
  test::TempDir t;
  const auto file = t / "s.json";
  StrokeEditor e(file, {"floor", "other"});
  ASSERT_TRUE(std::filesystem::exists(file)) << "an empty file at once, so the node can read its param";
  EXPECT_EQ(read_strokes(file).count(), 0u);
  e.set_label(1);
  e.begin("v0");
  e.extend(10, 10);
  e.extend(10.4, 10.3);  // under a pixel from the last: skipped
  e.extend(20, 12);
  EXPECT_EQ(read_strokes(file).count(), 0u) << "nothing is saved while the button is down";
  ASSERT_TRUE(e.end());
  StrokeFile f = read_strokes(file, {"floor", "other"});
  ASSERT_EQ(f.of("v0").size(), 1u);
  EXPECT_EQ(f.of("v0")[0].label, "other");
  EXPECT_EQ(f.of("v0")[0].points.size(), 2u);
  e.set_label(0);
  e.begin("v0");
  EXPECT_FALSE(e.end()) << "a click without a point draws nothing";
  e.begin("v1");
  e.extend(1, 2);
  ASSERT_TRUE(e.end());
  EXPECT_EQ(read_strokes(file).count(), 2u);
  EXPECT_TRUE(e.undo("v0"));
  EXPECT_FALSE(e.undo("v0"));
  EXPECT_TRUE(read_strokes(file).of("v0").empty());
  EXPECT_EQ(read_strokes(file).of("v1")[0].label, "floor");
  EXPECT_TRUE(e.clear("v1"));
  EXPECT_EQ(read_strokes(file).count(), 0u);
  EXPECT_THROW(e.set_label(2), std::invalid_argument);
}

TEST(StrokeEditor, ReopenedFileKeepsItsStrokesAndABadOneIsRefusedByName) {
  test::TempDir t;
  {
    StrokeEditor e(t / "s.json", {"floor", "other"});
    e.begin("v");
    e.extend(3, 4);
    e.end();
  }
  StrokeEditor again(t / "s.json", {"floor", "other"});
  EXPECT_EQ(again.strokes().of("v").size(), 1u);
  write_file_atomic(t / "bad.json", R"({"views": {"v": [{"label": "sky", "points": [[1, 2]]}]}})");
  try {
    StrokeEditor bad(t / "bad.json", {"floor", "other"});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: views.v[0].label"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(t / "bad.json").find("sky") != std::string::npos, true) << "the bad file is left as it was";
}

TEST(StrokeEditor, ScreenPointsMapToImagePixelsAndBack) {
  const std::array<float, 4> rect = {100, 50, 300, 200};  // a 400 x 300 image at half size
  const auto p = image_pixel(rect, 400, 300, 150, 125);
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ((*p)[0], 100);
  EXPECT_DOUBLE_EQ((*p)[1], 150);
  const auto q = screen_point(rect, 400, 300, 100, 150);
  EXPECT_FLOAT_EQ(q[0], 150);
  EXPECT_FLOAT_EQ(q[1], 125);
  EXPECT_FALSE(image_pixel(rect, 400, 300, 99, 125)) << "left of the image";
  EXPECT_FALSE(image_pixel(rect, 400, 300, 300, 125)) << "the right edge is outside";
  EXPECT_FALSE(image_pixel({0, 0, 0, 0}, 400, 300, 0, 0)) << "an empty rectangle";
  EXPECT_FALSE(image_pixel(rect, 0, 300, 150, 125)) << "an empty image";
}

}  // namespace
}  // namespace ibrflow::editor
