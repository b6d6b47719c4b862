// Far-off coordinates, tiny baselines, points behind cameras, one view.
#include "ibrflow/scene_import/colmap.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::scene_import;
using ::testing::HasSubstr;

namespace {

Imported roundtrip(const data::Scene& s, const test::TempDir& tmp, bool normalise = true) {
  test::write_images(s, tmp / "images");
  export_colmap_binary(s, tmp / "sparse");
  ImportOptions o;
  o.normalise = normalise;
  o.load_images = false;
  return import_scene(tmp / "sparse", o);
}

}  // namespace

TEST(Extremes, CoordinatesOffsetByAMillion) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene({.offset = Eigen::Vector3d(1e6, -2e6, 1e6)});
  const Imported r = roundtrip(s, tmp);
  // Observations were computed from the far-off scene in double: they stay
  // consistent to well under 1e-6 px after normalisation brings it home.
  EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6);
  EXPECT_LT(r.scene.cameras[0].centre().norm(), 10.0);
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Eigen::Vector3d back = r.scene.to_internal.invert(r.scene.points[i].X);
    ASSERT_LT((back - s.points[i].X).norm(), 1e-9 * 1e6);
  }
}

TEST(Extremes, CamerasAFractionOfAMillimetreApart) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene({.pair_baseline = 1e-4});
  ASSERT_NEAR((s.cameras[0].centre() - s.cameras[1].centre()).norm(), 1e-4, 1e-12);
  const Imported r = roundtrip(s, tmp);
  EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6);
  EXPECT_EQ(r.scene.cameras.size(), s.cameras.size());
}

TEST(Extremes, PointsBehindACameraAreReported) {
  test::TempDir tmp;
  data::Scene s = test::make_scene({.views = 3, .points = 30});
  // A point far behind view 0, "seen" by it and in front of the others.
  data::ScenePoint p;
  p.X = s.cameras[0].centre() - 3 * s.cameras[0].R.row(2).transpose();
  p.track = {{0, {10, 10}}, {1, {20, 20}}};
  s.points.push_back(p);
  const Imported r = roundtrip(s, tmp);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_THAT(r.warnings.back(), HasSubstr("have their point behind the camera (first: point"));
  EXPECT_THAT(r.warnings.back(), HasSubstr("view 'view_0.png'"));
  EXPECT_EQ(r.scene.extra["warnings"].size(), r.warnings.size());
  const data::SceneSummary sum = data::summarize(r.scene);  // skips what cannot project
  EXPECT_EQ(sum.points, s.points.size());
  EXPECT_TRUE(std::isfinite(sum.mean_reprojection_error_px));
}

TEST(Extremes, SingleView) {
  test::TempDir tmp;
  const data::Scene s = test::make_scene({.views = 1, .points = 40});
  ASSERT_EQ(s.cameras.size(), 1u);
  ASSERT_GT(s.points.size(), 10u);
  const Imported r = roundtrip(s, tmp);
  EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6);
  const data::SceneSummary sum = data::summarize(r.scene);
  EXPECT_EQ(sum.views, 1);
  EXPECT_EQ(sum.points_per_view, std::vector<std::size_t>{s.points.size()});
  EXPECT_DOUBLE_EQ(sum.mean_track_length, 1.0);
}

TEST(Extremes, SingleViewWithoutPointsCannotBeNormalised) {
  test::TempDir tmp;
  data::Scene s = test::make_scene({.views = 1, .points = 0});
  s.points.clear();
  test::write_images(s, tmp / "images");
  export_colmap_text(s, tmp / "sparse");
  ImportOptions o;
  o.load_images = false;
  EXPECT_THAT(test::data_error([&] { import_scene(tmp / "sparse", o); }), HasSubstr("degenerate"));
  o.normalise = false;  // what `scene info` does: it still imports
  EXPECT_EQ(import_scene(tmp / "sparse", o).scene.cameras.size(), 1u);
}

TEST(Extremes, ModelWithoutImagesIsRefused) {
  test::TempDir tmp;
  ColmapModel m;
  m.cameras.push_back({1, "PINHOLE", 10, 10, {10, 10, 5, 5}, 0});
  write_colmap_text(m, tmp / "sparse");
  EXPECT_THAT(test::data_error([&] { import_scene(tmp / "sparse"); }), HasSubstr("no registered images"));
}
