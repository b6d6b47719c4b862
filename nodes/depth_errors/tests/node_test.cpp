// ibr.feature.daisy and ibr.depth.errors through the registry and executor,
// after the selective preprocessing of a synthetic street: every training
// view gets a label map with d, d* and the views that see each point, a
// preview, class shares and an energy that smoothing lowered; wrong inputs
// are refused by name.
#include "ibrflow/data/features.h"
#include "ibrflow/data/metrics.h"
#include "errors_street.h"
#include "ibrflow_test/param_defaults.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

using namespace ibrflow;
using test::link;
using test::node;

using Street = test::ErrorsStreet;

TEST(DepthErrorsNode, EveryTrainingViewGetsLabelsAPreviewAndShares) {
  Street s;
  const RunResult r = s.rt.run(s.graph());
  ASSERT_TRUE(r.ok()) << (r.find("errors") ? r.find("errors")->error : "");
  const data::FeatureSet daisy = data::read_features(s.rt.output(r, "daisy", "features"));
  EXPECT_EQ(daisy.kind, "daisy");
  EXPECT_EQ(daisy.channels, 24);
  ASSERT_EQ(daisy.views.size(), 8U) << "the training views";
  EXPECT_EQ(daisy.views[0].camera.width, 320);
  const Artifact a = s.rt.output(r, "errors", "errors");
  const data::FeatureSet f = data::read_features(a);
  EXPECT_EQ(f.kind, "depth_errors");
  ASSERT_EQ(f.channels, 9);
  ASSERT_EQ(f.views.size(), 8U);
  long labelled[4] = {0, 0, 0, 0};
  for (const auto& v : f.views) {
    EXPECT_EQ(v.map.cols, 160) << "half the DAISY maps";
    for (int y = 0; y < v.map.rows; ++y)
      for (int x = 0; x < v.map.cols; ++x) {
        const cv::Vec<float, 9> px = v.map.at<cv::Vec<float, 9>>(y, x);
        const int l = static_cast<int>(px[0]);
        ASSERT_TRUE(l >= 0 && l < 4 && px[0] == l);
        ++labelled[l];
        EXPECT_EQ(l == depth_errors::kNoGeometry, !(px[4] > 0)) << "no geometry exactly where no depth";
        if (l == depth_errors::kMissingOccluder) {
          EXPECT_TRUE(px[3] > 0 || px[6] > 0) << "missing needs other views of the point or a depth in front";
        }
      }
  }
  const json& m = a.meta();
  double sum = 0;
  for (const auto& [k, v] : m.at("shares").items()) sum += v.get<double>();
  EXPECT_NEAR(sum, 1.0, 1e-9);
  std::printf("shares %s; energy %.1f -> %.1f; %.2f s per view\n", m.at("shares").dump().c_str(),
              m.at("energy_initial").get<double>(), m.at("energy_final").get<double>(),
              m.at("seconds_per_view").get<double>());
  EXPECT_GT(labelled[depth_errors::kReconstructed], labelled[depth_errors::kExtraOccluder])
      << "most of a synthetic street's depth is right";
  EXPECT_GT(labelled[depth_errors::kNoGeometry], 0) << "the sky has no depth";
  EXPECT_LE(m.at("energy_final").get<double>(), m.at("energy_initial").get<double>());
  EXPECT_TRUE(a.has_file("0000.errors.png"));
  // Against the street's truth: "no geometry" is exactly where there is no
  // depth, so it is scored perfectly; every label pixel is counted once.
  const Artifact score_artifact = s.rt.output(r, "score", "metrics");
  const data::Metrics score = data::read_metrics(score_artifact);
  // The report's maps: labels beside the true classes, the first views.
  const json maps = score_artifact.meta().at("class_maps");
  ASSERT_EQ(maps.size(), 4U);
  const cv::Mat first = cv::imread(score_artifact.file(maps[0].at("file").get<std::string>()).string());
  EXPECT_EQ(first.cols, 2 * (2 * 160 + 4)) << "two maps side by side, enlarged twice";
  EXPECT_EQ(*score.get("precision_no_geometry"), 1.0);
  EXPECT_EQ(*score.get("recall_no_geometry"), 1.0);
  const data::MetricsTable* c = score.find_table("confusion");
  ASSERT_NE(c, nullptr);
  long counted = 0;
  for (const auto& row : c->rows)
    for (std::size_t k = 1; k < row.size(); ++k) counted += row[k].get<long>();
  EXPECT_EQ(counted, labelled[0] + labelled[1] + labelled[2] + labelled[3]);
  std::printf(
      "precision / recall: reconstructed %.2f / %.2f, missing %.2f / %.2f, extra %.2f / %.2f; "
      "median depth error %.3f all, %.3f flagged\n",
      *score.get("precision_reconstructed"), *score.get("recall_reconstructed"),
      *score.get("precision_missing_occluder"), *score.get("recall_missing_occluder"),
      *score.get("precision_extra_occluder"), *score.get("recall_extra_occluder"),
      *score.get("abs_error_all_median_rel_error"), *score.get("abs_error_flagged_median_rel_error"));
}

TEST(DepthErrorsNode, FeaturesThatAreNotDaisyAreRefusedByName) {
  Street s;
  // A second labelling fed the first one's output as its features.
  Graph g = s.graph();
  g.nodes.push_back(node("again", "ibr.depth.errors"));
  g.links.push_back(link("street.scene -> again.scene"));
  g.links.push_back(link("errors.errors -> again.features"));
  g.links.push_back(link("slic.superpixels -> again.superpixels"));
  g.links.push_back(link("planes.planes -> again.planes"));
  const RunResult r = s.rt.run(g);
  ASSERT_FALSE(r.ok());
  const std::string e = r.find("again")->error;
  EXPECT_NE(e.find("features"), std::string::npos) << e;
  EXPECT_NE(e.find("daisy"), std::string::npos) << e;
}

TEST(DepthErrorsNode, DefaultsAreTheOptionsStructs) {
  Street s;
  test::expect_struct_defaults(s.rt.registry(), "ibr.feature.daisy", feature_daisy::param_table());
  test::expect_struct_defaults(s.rt.registry(), "ibr.depth.errors", depth_errors::param_table());
}
