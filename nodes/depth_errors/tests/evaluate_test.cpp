// Scoring the labels against truth: each pixel's true class from its
// checked depth and the true depth, counted into a confusion table.
#include "ibrflow/depth_errors/evaluate.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::depth_errors;

TEST(EvalDepthErrors, TrueClassesFollowTheCheckedDepthAgainstTheTruth) {
  EXPECT_EQ(true_class(0.0f, 5.0f, 0.05), kNoGeometry);
  EXPECT_EQ(true_class(0.0f, 0.0f, 0.05), kNoGeometry);
  EXPECT_EQ(true_class(5.2f, 5.0f, 0.05), kReconstructed);
  EXPECT_EQ(true_class(4.8f, 5.0f, 0.05), kReconstructed);
  EXPECT_EQ(true_class(6.0f, 5.0f, 0.05), kMissingOccluder) << "the depth is behind the true surface";
  EXPECT_EQ(true_class(4.0f, 5.0f, 0.05), kExtraOccluder) << "the depth is in front of it";
  EXPECT_EQ(true_class(4.0f, 0.0f, 0.05), kExtraOccluder) << "depth on the sky";
}

TEST(EvalDepthErrors, TheConfusionTableCountsEveryLabelPixelOnce) {
  // One view of 4 x 1 label pixels over a 8 x 2 truth.
  data::FeatureSet f;
  f.kind = "depth_errors";
  f.channels = 5;
  data::FeatureView v;
  v.name = "a";
  v.camera.width = 4, v.camera.height = 1;
  v.map = cv::Mat(1, 4, CV_32FC(5), cv::Scalar::all(0));
  // label, d, d*, seen, depth
  const float rows[4][5] = {{0, 0, 0, 2, 5.0f}, {1, 0, 0, 2, 7.0f}, {2, 0, 0, 2, 5.0f}, {3, -1, -1, 0, 0.0f}};
  for (int x = 0; x < 4; ++x)
    for (int c = 0; c < 5; ++c) v.map.ptr<float>(0)[x * 5 + c] = rows[x][c];
  f.views.push_back(v);
  data::Truth t;
  data::TruthView tv;
  tv.name = "a";
  tv.depth = cv::Mat(2, 8, CV_32F, cv::Scalar(5.0f));
  t.views.push_back(tv);
  data::TruthView other = tv;
  other.name = "not labelled";
  t.views.push_back(other);
  const ErrorScore s = score_errors(f, t, 0.05);
  EXPECT_EQ(s.views, 1);
  EXPECT_EQ(s.confusion[kReconstructed][kReconstructed], 1);
  EXPECT_EQ(s.confusion[kMissingOccluder][kMissingOccluder], 1) << "7 behind the true 5";
  EXPECT_EQ(s.confusion[kReconstructed][kExtraOccluder], 1) << "right depth labelled extra";
  EXPECT_EQ(s.confusion[kNoGeometry][kNoGeometry], 1);
  EXPECT_DOUBLE_EQ(s.precision[kExtraOccluder], 0.0);
  EXPECT_DOUBLE_EQ(s.recall[kExtraOccluder], -1.0) << "no true extra occluder: undefined";
  EXPECT_DOUBLE_EQ(s.recall[kReconstructed], 0.5);
  EXPECT_EQ(s.all.pixels, 3);
  EXPECT_NEAR(s.all.median_rel, 0.0, 1e-9);
  EXPECT_EQ(s.flagged.pixels, 2);
  EXPECT_NEAR(s.flagged.within_5pct, 0.5, 1e-9);
  data::FeatureSet wrong = f;
  wrong.kind = "daisy";
  EXPECT_THROW(score_errors(wrong, t, 0.05), data::DataError);
}
