// The strokes format (ibrflow/strokes.h) one node reads and the editor
// writes, and the param declaration that asks a UI to draw them.
#include "ibrflow/fsutil.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/strokes.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

using namespace ibrflow;

namespace {

bool has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }

std::string error_of(const json& j, const std::vector<std::string>& labels = {"floor", "other"}) {
  try {
    parse_strokes(j, "s.json", labels);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Strokes, WrittenFileReadsBackAndKeepsItsOtherKeys) {
  test::TempDir t;
  StrokeFile f;
  f.other["note"] = "by hand";
  f.views["v0"] = {{"floor", {{1.5, 2}, {10, 20}}}, {"other", {{3, 4}}}};
  f.views["empty"] = {};
  write_strokes(t / "s.json", f);
  const StrokeFile g = read_strokes(t / "s.json", {"floor", "other"});
  EXPECT_EQ(g.count(), 2u);
  ASSERT_EQ(g.of("v0").size(), 2u);
  EXPECT_EQ(g.of("v0")[0].label, "floor");
  EXPECT_EQ(g.of("v0")[0].points[0][0], 1.5);
  EXPECT_EQ(g.of("v0")[1].points.size(), 1u);
  EXPECT_TRUE(g.of("v1").empty()) << "a view the file does not name has none";
  EXPECT_FALSE(g.views.count("empty")) << "views without strokes are not written";
  EXPECT_EQ(g.other.value("note", ""), "by hand");
  EXPECT_EQ(read_strokes(t / "missing.json").count(), 0u) << "no file yet: no strokes";
}

TEST(Strokes, BadContentIsNamedByFileAndField) {
  EXPECT_TRUE(has(error_of(json::array()), "s.json: no object 'views'"));
  EXPECT_TRUE(has(error_of({{"views", {{"a", 3}}}}), "views.a is not a list of strokes"));
  const json road = {{"views", {{"a", {{{"label", "road"}, {"points", {{1, 1}}}}}}}}};
  EXPECT_TRUE(has(error_of(road), "s.json: views.a[0].label is not 'floor' or 'other'")) << error_of(road);
  EXPECT_EQ(error_of(road, {}), "") << "any label when the reader names none";
  EXPECT_TRUE(has(error_of({{"views", {{"a", {{{"label", "floor"}, {"points", json::array()}}}}}}}),
                  "views.a[0].points is not a list of [x, y]"));
  EXPECT_TRUE(has(error_of({{"views", {{"a", {{{"label", "floor"}, {"points", {{1, 2, 3}}}}}}}}}),
                  "views.a[0].points has an entry that is not [x, y]"));
  test::TempDir t;
  write_file_atomic(t / "bad.json", "{not json");
  try {
    read_strokes(t / "bad.json");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(has(e.what(), "bad.json is not JSON")) << e.what();
  }
}

namespace {
struct P {
  std::string strokes;
};
}  // namespace

TEST(Strokes, AParamDrawsOverAnInputOfItsNodeOnly) {
  auto type = [](const std::string& over, std::vector<std::string> labels) {
    const ParamTable<P> table = ParamTable<P>().path("strokes", &P::strokes, "hints").strokes(over, std::move(labels));
    return NodeTypeBuilder("t.draw", 1)
        .input("images", DataType::Scene, "")
        .params(table)
        .run([](NodeContext&) {})
        .build();
  };
  Registry r;
  r.add(type("images", {"a", "b"}));
  const ParamSpec* s = r.find("t.draw")->find_param("strokes");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->strokes_over, "images");
  EXPECT_EQ(s->stroke_labels, std::vector<std::string>({"a", "b"}));
  Registry r2;
  try {
    r2.add(type("nothing", {"a"}));
    FAIL() << "strokes over a port the node lacks were accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "param 'strokes' draws strokes over 'nothing'")) << e.what();
  }
  EXPECT_THROW(Registry().add(type("images", {})), std::runtime_error) << "no labels";
}
