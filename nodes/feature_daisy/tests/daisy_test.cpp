// DAISY on its properties (Tola et al. 2010): equal patches give equal
// descriptors, a shifted image is found at the shift, a rotated image
// gives the same descriptor with the grid and histograms rotated, and the
// layers travel through a features artifact unchanged.
#include "ibrflow/feature_daisy/daisy.h"
#include "ibrflow/feature_daisy/nodes.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <limits>
#include <stdexcept>
#include <vector>

using namespace ibrflow;
using namespace ibrflow::feature_daisy;

namespace {

cv::Mat texture(int w, int h, int seed) {
  cv::Mat t(h, w, CV_32F);
  cv::RNG rng(static_cast<std::uint64_t>(seed));
  rng.fill(t, cv::RNG::UNIFORM, 0.0, 1.0);
  cv::GaussianBlur(t, t, {0, 0}, 1.5);
  cv::normalize(t, t, 0.0, 1.0, cv::NORM_MINMAX);
  return t;
}

std::vector<float> at(const DaisyLayers& d, double x, double y, int rotation = 0) {
  std::vector<float> v(static_cast<std::size_t>(descriptor_size(d.options)));
  descriptor(d, x, y, rotation, v.data());
  return v;
}

}  // namespace

TEST(Daisy, DefaultsAreTolaEtAlsTwoHundredValues) {
  const DaisyOptions o;
  EXPECT_EQ(histogram_count(o), 25);
  EXPECT_EQ(descriptor_size(o), 200);
  const DaisyLayers d = compute_layers(texture(80, 60, 1), o);
  ASSERT_EQ(d.layers.size(), 3u);
  EXPECT_EQ(d.layers[0].type(), CV_32FC(8));
  const std::vector<float> v = at(d, 40, 30);
  for (int h = 0; h < 25; ++h) {
    double sum = 0;
    for (int k = 0; k < 8; ++k) sum += v[static_cast<std::size_t>(h * 8 + k)];
    EXPECT_NEAR(sum, 1.0, 1e-5) << "histogram " << h << " is normalised";
  }
}

TEST(Daisy, EqualPatchesGiveEqualDescriptorsAndOthersDoNot) {
  // One 64-px tile repeated: a descriptor (support 15 px + 3 sigma of
  // blur) sees the same neighbourhood one period apart.
  const cv::Mat tile = texture(64, 64, 2);
  cv::Mat img;
  cv::repeat(tile, 3, 3, img);
  const DaisyLayers d = compute_layers(img, DaisyOptions{});
  const auto a = at(d, 80, 90), b = at(d, 144, 90), c = at(d, 80, 154);
  EXPECT_LT(chi2_distance(a.data(), b.data(), d.options), 1e-6);
  EXPECT_LT(chi2_distance(a.data(), c.data(), d.options), 1e-6);
  EXPECT_EQ(chi2_distance(a.data(), a.data(), d.options), 0.0);
  const auto other = at(d, 100, 90);
  EXPECT_GT(chi2_distance(a.data(), other.data(), d.options), 0.02) << "a different place differs";
  const auto self_other = chi2_distance(a.data(), other.data(), d.options);
  EXPECT_NEAR(self_other, chi2_distance(other.data(), a.data(), d.options), 1e-12) << "symmetric";
  EXPECT_LE(self_other, 1.0);
}

TEST(Daisy, AShiftedImageIsFoundAtTheShift) {
  const cv::Mat a = texture(160, 120, 3);
  cv::Mat b(a.size(), a.type(), cv::Scalar(0.5));
  a(cv::Rect(0, 0, 160 - 7, 120 - 3)).copyTo(b(cv::Rect(7, 3, 160 - 7, 120 - 3)));
  const DaisyLayers da = compute_layers(a, DaisyOptions{}), db = compute_layers(b, DaisyOptions{});
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{50, 40}, {80, 60}, {110, 75}}) {
    const auto ref = at(da, x, y);
    double best = std::numeric_limits<double>::max();
    int bx = 0, by = 0;
    for (int v = y - 8; v <= y + 12; ++v)
      for (int u = x - 8; u <= x + 16; ++u) {
        const auto cand = at(db, u, v);
        const double c = chi2_distance(ref.data(), cand.data(), da.options);
        if (c < best) best = c, bx = u, by = v;
      }
    EXPECT_EQ(bx, x + 7) << "at " << x << ", " << y;
    EXPECT_EQ(by, y + 3) << "at " << x << ", " << y;
    EXPECT_LT(best, 1e-6);
  }
}

TEST(Daisy, ARotatedImageGivesTheSameDescriptorRotated) {
  const cv::Mat a = texture(120, 100, 4);
  cv::Mat b;
  cv::rotate(a, b, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (rows - 1 - y, x)
  const DaisyLayers da = compute_layers(a, DaisyOptions{}), db = compute_layers(b, DaisyOptions{});
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{60, 50}, {45, 40}}) {
    const auto ref = at(da, x, y);
    const double bx = a.rows - 1 - y, by = x;
    const auto turned = at(db, bx, by, 2);  // 90 degrees = 2 bins of 45
    EXPECT_LT(chi2_distance(ref.data(), turned.data(), da.options), 1e-6) << "at " << x << ", " << y;
    const auto unturned = at(db, bx, by, 0);
    EXPECT_GT(chi2_distance(ref.data(), unturned.data(), da.options), 0.02) << "without the rotation it differs";
  }
}

TEST(Daisy, AFlatImageHasEmptyHistogramsAndBadInputIsRefused) {
  const DaisyLayers flat = compute_layers(cv::Mat(40, 40, CV_32F, cv::Scalar(0.3)), DaisyOptions{});
  for (float v : at(flat, 20, 20)) EXPECT_EQ(v, 0.0f);
  const DaisyLayers textured = compute_layers(texture(40, 40, 5), DaisyOptions{});
  const auto f = at(flat, 20, 20), t = at(textured, 20, 20);
  EXPECT_NEAR(chi2_distance(f.data(), t.data(), flat.options), 0.5, 1e-6) << "empty against full histograms";
  EXPECT_THROW(compute_layers(cv::Mat(), DaisyOptions{}), std::invalid_argument);
  DaisyOptions bad;
  bad.radius = 0;
  EXPECT_THROW(compute_layers(texture(20, 20, 6), bad), std::invalid_argument);
  bad = DaisyOptions{};
  bad.orientations = 1;
  EXPECT_THROW(compute_layers(texture(20, 20, 6), bad), std::invalid_argument);
  EXPECT_THROW(compute_layers(cv::Mat(10, 10, CV_64F, cv::Scalar(0)), DaisyOptions{}), std::invalid_argument);
  cv::Mat bgr;
  cv::Mat grey8;
  texture(30, 20, 7).convertTo(grey8, CV_8U, 255);
  cv::cvtColor(grey8, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_EQ(compute_layers(bgr, DaisyOptions{}).width(), 30) << "8-bit colour is accepted";
}

TEST(Daisy, LayersTravelThroughAFeaturesArtifact) {
  test::TempDir tmp;
  DaisyOptions o;
  o.rings = 2;
  o.orientations = 4;
  const DaisyLayers d = compute_layers(texture(50, 40, 8), o);
  data::FeatureSet f;
  f.kind = "daisy";
  f.options = {
      {"radius", o.radius}, {"rings", o.rings}, {"ring_points", o.ring_points}, {"orientations", o.orientations}};
  f.channels = 8;
  data::FeatureView v;
  v.name = "v0";
  v.camera.width = 50, v.camera.height = 40, v.camera.fx = v.camera.fy = 40, v.camera.cx = 25, v.camera.cy = 20;
  cv::merge(d.layers, v.map);
  f.views.push_back(v);
  {
    ArtifactWriter w(tmp / "f", DataType::Features);
    data::write_features(w, f);
    w.finish();
  }
  const std::vector<DaisyLayers> back = layers_of(data::read_features(Artifact::open(tmp / "f")));
  ASSERT_EQ(back.size(), 1u);
  const auto a = at(d, 20, 15), b = at(back[0], 20, 15);
  EXPECT_EQ(a, b);
  data::FeatureSet wrong = f;
  wrong.channels = 6;
  ArtifactWriter w2(tmp / "g", DataType::Features);
  EXPECT_THROW(data::write_features(w2, wrong), data::DataError) << "a map of another channel count";
  wrong = f;
  wrong.kind = "../x";
  EXPECT_THROW(data::write_features(w2, wrong), data::DataError) << "a kind that is not a file-name word";
  data::FeatureSet other = f;
  other.kind = "sift";
  EXPECT_THROW(layers_of(other), data::DataError);
  other = f;
  other.options["rings"] = 3;
  EXPECT_THROW(layers_of(other), data::DataError) << "options that disagree with the channels";
}
