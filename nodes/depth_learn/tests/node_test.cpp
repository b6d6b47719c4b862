// ibr.depth.learn and ibr.depth.refine through the registry and executor on
// the synthetic street: a model trained a few steps writes its file and
// record, the refinement is the checked depth times exp(its log ratio),
// and links that do not pair up are refused by name (a damaged model file:
// refiner_test).
#include "ibrflow/data/features.h"
#include "ibrflow/depth_learn/nodes.h"
#include "errors_street.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

namespace {

struct LearnStreet : test::ErrorsStreet {
  LearnStreet() { depth_learn::register_depth_learn_nodes(rt.registry()); }
  Graph learn_graph(int steps) {
    Graph g = graph();
    g.nodes.push_back(node("learn", "ibr.depth.learn", {{"steps", steps}, {"crop", 32}, {"batch", 4}}));
    g.nodes.push_back(node("refine", "ibr.depth.refine"));
    for (const char* l :
         {"errors.errors -> learn.errors", "street.scene -> learn.scene", "street.truth -> learn.truth",
          "street.scene -> refine.scene", "errors.errors -> refine.errors", "learn.model -> refine.model"})
      g.links.push_back(link(l));
    return g;
  }
};

// One runtime for both tests: the second reuses the first's cached street.
LearnStreet& street() {
  static LearnStreet s;
  return s;
}

}  // namespace

TEST(DepthLearnNodes, ATrainedModelRefinesEveryViewByItsLogRatioAndUnpairedLinksAreRefused) {
  LearnStreet& s = street();
  const RunResult r = s.rt.run(s.learn_graph(30));
  ASSERT_TRUE(r.ok()) << (r.find("learn") ? r.find("learn")->error : "") << " "
                      << (r.find("refine") ? r.find("refine")->error : "");
  const Artifact model = s.rt.output(r, "learn", "model");
  EXPECT_TRUE(model.has_file("model.json"));
  EXPECT_TRUE(model.has_file("refiner.pt"));
  const json training = model.meta().at("training");
  EXPECT_LT(training.at("loss_after").get<double>(), training.at("loss_before").get<double>());
  EXPECT_GT(training.at("validation_examples").get<int>(), 0) << "every 5th view is kept out";
  const data::FeatureSet errors = data::read_features(s.rt.output(r, "errors", "errors"));
  const data::FeatureSet f = data::read_features(s.rt.output(r, "refine", "refined"));
  EXPECT_EQ(f.kind, "refined_depth");
  ASSERT_EQ(f.channels, 3);
  ASSERT_EQ(f.views.size(), errors.views.size());
  long moved = 0;
  for (std::size_t i = 0; i < f.views.size(); ++i) {
    const cv::Mat& m = f.views[i].map;
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) {
        const cv::Vec3f px = m.at<cv::Vec3f>(y, x);
        const float checked = errors.views[i].map.ptr<float>(y)[x * 9 + 4];
        ASSERT_EQ(px[1], checked) << "depth_before is the checked depth";
        if (checked > 0) {
          ASSERT_NEAR(px[0], checked * std::exp(px[2]), 1e-4 * checked);
          moved += std::abs(px[2]) > 1e-4f;
        } else {
          ASSERT_EQ(px[0], 0) << "no depth stays none";
        }
      }
  }
  EXPECT_GT(moved, 0) << "30 steps move some pixel";
  // Links that do not pair up (two scenes, one errors), in the same runtime:
  // the street is cached.

  Graph g = s.learn_graph(2);
  g.links.push_back(link("street.scene -> learn.scene"));  // two scenes, one errors
  const RunResult m = s.rt.run(g);
  ASSERT_FALSE(m.ok());
  ASSERT_TRUE(m.find("learn"));
  EXPECT_NE(m.find("learn")->error.find("'errors', 'scene' and 'truth' have 1, 2 and 1"), std::string::npos)
      << m.find("learn")->error;
}
