// The correction removes exactly the real samples on flagged pixels, and on
// the synthetic street the samples it keeps are closer to the truth than
// those it drops; a second synthesis then runs on them.
#include "ibrflow/data/truth.h"
#include "ibrflow/depth_correct/nodes.h"
#include "errors_street.h"
#include "ibrflow_test/param_defaults.h"

#include <gtest/gtest.h>

#include <map>
#include <stdexcept>

using namespace ibrflow;
using test::link;
using test::node;

TEST(DepthCorrect, RealSamplesOnFlaggedPixelsAreDroppedAndTheRestKept) {
  data::DepthSampleView v;
  v.name = "a";
  v.superpixels = 2;
  // A 40 x 20 view; labels at 4 x 2: columns 0 reconstructed, 1 missing, 2 extra, 3 no geometry.
  for (double x : {5.0, 15.0, 25.0, 35.0})
    for (int flags : {data::kSampleReal, data::kSampleSynthetic}) {
      data::DepthSample s;
      s.xy = {x, 12.5};
      s.depth = 3;
      s.flags = flags;
      v.samples.push_back(s);
    }
  data::FeatureView e;
  e.name = "a";
  e.map = cv::Mat::zeros(2, 4, CV_32FC(5));
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) e.map.ptr<float>(y)[x * 5] = static_cast<float>(x);
  data::Camera c;
  c.width = 40, c.height = 20;
  depth_correct::CorrectStats s;
  const data::DepthSampleView out = depth_correct::correct_samples(v, e, c, {}, &s);
  EXPECT_EQ(s.dropped_missing, 1);
  EXPECT_EQ(s.dropped_extra, 1);
  EXPECT_EQ(s.kept, 2) << "reconstructed and no-geometry pixels keep theirs";
  EXPECT_EQ(s.passed, 4) << "synthesized samples are not checked";
  EXPECT_EQ(out.samples.size(), 6U);
  EXPECT_EQ(out.superpixels, 2);
  depth_correct::CorrectOptions keep_missing;
  keep_missing.drop_missing = false;
  EXPECT_EQ(depth_correct::correct_samples(v, e, c, keep_missing, &s).samples.size(), 7U);
  EXPECT_THROW(depth_correct::correct_samples(v, data::FeatureView{}, c, {}, &s), std::invalid_argument);
}

TEST(DepthCorrect, FillSamplesGoToTheFlaggedPixelsInTheSuperpixelUnderThem) {
  // Labels at 4 x 2 of a 40 x 20 view: column 1 missing occluder, column 2 extra.
  cv::Mat labels(2, 4, CV_32F, cv::Scalar(0)), depth(2, 4, CV_32F, cv::Scalar(2));
  labels.col(1).setTo(depth_errors::kMissingOccluder);
  labels.col(2).setTo(depth_errors::kExtraOccluder);
  depth.at<float>(1, 1) = 0;  // nothing found there
  cv::Mat ids(20, 40, CV_32S, cv::Scalar(0));
  ids(cv::Rect(10, 0, 10, 10)).setTo(5);
  const auto missing = [](int l) { return l == depth_errors::kMissingOccluder; };
  const std::vector<data::DepthSample> f = depth_correct::fill_samples(labels, depth, ids, missing);
  ASSERT_EQ(f.size(), 1U) << "one flagged pixel with a depth";
  EXPECT_DOUBLE_EQ(f[0].xy.x(), 15.0);
  EXPECT_DOUBLE_EQ(f[0].xy.y(), 5.0);
  EXPECT_EQ(f[0].superpixel, 5);
  EXPECT_EQ(f[0].depth, 2);
  EXPECT_EQ(f[0].flags, data::kSampleReal);
  const auto both = [](int l) { return l == depth_errors::kMissingOccluder || l == depth_errors::kExtraOccluder; };
  EXPECT_EQ(depth_correct::fill_samples(labels, depth, ids, both).size(), 3U);
  EXPECT_THROW(depth_correct::fill_samples(labels, cv::Mat(3, 3, CV_32F), ids, both), std::invalid_argument);
}

namespace {

// The labelling street plus the correction and a second synthesis and planes.
struct Street : test::ErrorsStreet {
  Street() { depth_correct::register_depth_correct_nodes(rt.registry()); }
  Graph graph(const json& correct_params = json::object()) {
    Graph g = ErrorsStreet::graph();
    g.id = "correct";
    g.nodes.push_back(node("correct", "ibr.depth.correct", correct_params));
    g.nodes.push_back(node("synthesis2", "ibr.depth.synthesis"));
    g.nodes.push_back(node("planes2", "ibr.geometry.planes"));
    for (const char* l : {"street.scene -> correct.scene", "samples.depth_samples -> correct.depth_samples",
                          "errors.errors -> correct.errors", "slic.superpixels -> correct.superpixels",
                          "street.scene -> synthesis2.scene", "slic.superpixels -> synthesis2.superpixels",
                          "correct.depth_samples -> synthesis2.depth_samples", "street.scene -> planes2.scene",
                          "slic.superpixels -> planes2.superpixels",
                          "synthesis2.depth_samples -> planes2.depth_samples", "street.scene -> score.scene",
                          "slic.superpixels -> score.superpixels", "planes2.planes -> score.planes_after"})
      g.links.push_back(link(l));
    return g;
  }
};

// Share of the real samples within 5 % of the true depth at their pixel.
double share_right(const std::vector<data::DepthSampleView>& views, const data::Truth& truth, long* count) {
  std::map<std::string, const data::TruthView*> by_name;
  for (const auto& t : truth.views) by_name[t.name] = &t;
  long n = 0, right = 0;
  for (const auto& v : views)
    for (const auto& s : v.samples) {
      if (s.flags & data::kSampleSynthetic) continue;
      const cv::Mat& T = by_name.at(v.name)->depth;
      const float t = T.at<float>(std::min(static_cast<int>(s.xy.y()), T.rows - 1),
                                  std::min(static_cast<int>(s.xy.x()), T.cols - 1));
      if (!(t > 0)) continue;
      ++n;
      right += std::abs(s.depth - t) <= 0.05 * t;
    }
  *count = n;
  return n ? static_cast<double>(right) / n : 0;
}

// One runtime for the street tests: later ones reuse the cached chain.
Street& street() {
  static Street s;
  return s;
}

}  // namespace

TEST(DepthCorrect, OnTheStreetTheKeptSamplesAreRighterAndAFillFromTheSearchHelps) {
  Street& s = street();
  const RunResult r = s.rt.run(s.graph());
  ASSERT_TRUE(r.ok()) << (r.find("correct") ? r.find("correct")->error : "");
  const data::Truth truth = data::read_truth(s.rt.output(r, "street", "truth"), {true, false, false, false});
  long before_n = 0, after_n = 0;
  const double before =
      share_right(data::read_depth_samples(s.rt.output(r, "samples", "depth_samples")), truth, &before_n);
  const double after =
      share_right(data::read_depth_samples(s.rt.output(r, "correct", "depth_samples")), truth, &after_n);
  std::printf("real samples within 5 %%: %.4f of %ld before, %.4f of %ld after\n", before, before_n, after, after_n);
  EXPECT_LT(after_n, before_n) << "some samples were flagged";
  EXPECT_GT(after_n, before_n / 2) << "most were kept";
  EXPECT_GT(after, before) << "those dropped were wrong more often than those kept";
  EXPECT_TRUE(s.rt.output(r, "planes2", "planes").has_file("planes.json"));
  // The scoring of the depth before and after, for report.json depth.*.
  const Artifact score = s.rt.output(r, "score", "metrics");
  const json& depth = score.meta().at("depth");
  for (const char* k : {"abs_error_before", "abs_error_after", "flagged_abs_error_before", "flagged_abs_error_after",
                        "recall_missing_occluder", "recall_no_geometry"})
    EXPECT_TRUE(depth.contains(k) && depth[k].is_number()) << k;
  EXPECT_FALSE(depth.contains("psnr_with_correction")) << "no renders linked";
  std::printf("median relative depth error: all %.4f -> %.4f, flagged %.4f -> %.4f\n",
              depth["abs_error_before"].get<double>(), depth["abs_error_after"].get<double>(),
              depth["flagged_abs_error_before"].get<double>(), depth["flagged_abs_error_after"].get<double>());
  // Filling the missing occluders at the depth the search found makes the
  // flagged pixels' depth better than dropping their samples alone.
  const RunResult fill = s.rt.run(s.graph({{"fill", "search"}}));
  ASSERT_TRUE(fill.ok()) << (fill.find("correct") ? fill.find("correct")->error : "");
  const json samples = s.rt.output(fill, "correct", "depth_samples").meta().at("samples");
  EXPECT_GT(samples.at("filled").get<long>(), 0);
  const double a = s.rt.output(r, "score", "metrics").meta().at("depth").at("flagged_abs_error_after").get<double>();
  const double b = s.rt.output(fill, "score", "metrics").meta().at("depth").at("flagged_abs_error_after").get<double>();
  std::printf("flagged pixels' median relative depth error after: drop %.4f, drop + fill %.4f (%ld filled)\n", a, b,
              samples.at("filled").get<long>());
  EXPECT_LT(b, a);
  // A fill needs the superpixels its samples go to.
  Graph g = s.graph({{"fill", "search"}});
  std::erase_if(g.links, [](const Link& l) { return l.to.node == "correct" && l.to.port == "superpixels"; });
  const RunResult bad = s.rt.run(g);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.find("correct")->error.find("input 'superpixels'"), std::string::npos) << bad.find("correct")->error;
}

TEST(DepthCorrect, DefaultsAreTheOptionsStruct) {
  Street& s = street();
  test::expect_struct_defaults(s.rt.registry(), "ibr.depth.correct", depth_correct::param_table());
}
