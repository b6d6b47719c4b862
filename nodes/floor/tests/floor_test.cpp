// The floor plane: RANSAC finds the synthetic street's road (normal within
// 2 degrees, offset within 1 % of the scene's scale) and a scene without a
// horizontal plane is refused cleanly; the MRF labels the street's ground
// superpixels (>= 95 % correct) and its floor superpixels get samples on the
// plane; scribbles hold superpixels to their label; bad scribbles are named.
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/floor/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <map>

using namespace ibrflow;
using namespace ibrflow::floor;
using test::link;
using test::node;

namespace {

data::Camera camera_at(double x, double y, double z) {
  // Looking along +y, image y down = world -z (Z up).
  data::Camera c;
  c.name = "c";
  c.width = 64, c.height = 48;
  c.fx = c.fy = 50, c.cx = 32, c.cy = 24;
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  c.t = -c.R * Eigen::Vector3d(x, y, z);
  return c;
}

}  // namespace

TEST(FloorPlane, TheHorizontalPlaneBelowTheCamerasIsChosenAndAWallIsNot) {
  std::vector<Eigen::Vector3d> pts;
  cv::RNG rng(5);
  for (int i = 0; i < 600; ++i)
    pts.emplace_back(rng.uniform(-10.0, 10.0), rng.uniform(0.0, 20.0), 0.3 + rng.gaussian(0.005));
  for (int i = 0; i < 900; ++i)
    pts.emplace_back(rng.uniform(-10.0, 10.0), 15.0, rng.uniform(0.0, 8.0));  // a wall, more points
  for (int i = 0; i < 300; ++i)
    pts.emplace_back(rng.uniform(-10.0, 10.0), rng.uniform(0.0, 20.0), 12.0);  // a ceiling above
  const std::vector<data::Camera> cams = {camera_at(-1, 0, 1.6), camera_at(0, 0, 1.6), camera_at(1, 0, 1.7)};
  const FloorPlane f = find_floor(pts, cams, FloorOptions{});
  ASSERT_TRUE(f.found) << f.why;
  EXPECT_LT(std::acos(std::min(1.0, f.normal.dot(Eigen::Vector3d::UnitZ()))) * 180 / M_PI, 1.0);
  EXPECT_NEAR(-f.offset, 0.3, 0.01) << "z = 0.3";
  EXPECT_GT(f.signed_distance(cams[0].centre()), 0) << "the normal points to the cameras";
  // Only the wall and the ceiling: no floor, said plainly.
  std::vector<Eigen::Vector3d> no_floor(pts.begin() + 600, pts.end());
  const FloorPlane g = find_floor(no_floor, cams, FloorOptions{});
  EXPECT_FALSE(g.found);
  EXPECT_NE(g.why.find("above the cameras"), std::string::npos) << g.why;
  EXPECT_FALSE(find_floor({}, cams, FloorOptions{}).found);
  // Level cameras pitched 30 degrees up (at a castle), facing three ways:
  // their mean -y axis is 30 degrees off, their x axes still give up.
  std::vector<data::Camera> pitched;
  for (double yaw : {-0.6, 0.0, 0.7}) {
    data::Camera c = camera_at(yaw, 0, 1.6);
    const Eigen::Matrix3d world = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitX()))
                                      .toRotationMatrix();
    c.R = c.R * world.transpose();
    c.t = -c.R * Eigen::Vector3d(yaw, 0, 1.6);
    pitched.push_back(c);
  }
  const FloorPlane h = find_floor(pts, pitched, FloorOptions{});
  ASSERT_TRUE(h.found) << h.why;
  EXPECT_NEAR(-h.offset, 0.3, 0.01);
  EXPECT_LT(h.tilt_deg, 1.0);
  EXPECT_THROW(find_floor(pts, {}, FloorOptions{}), std::invalid_argument);
}

namespace {

// A textured floor z = 0 and a slab z = 0.8 over x in [0.2, 2], y in [2, 6],
// seen by camera c (ray casting at pixel centres); sky is 200. `what` gets
// 0 floor, 1 slab, 2 sky per pixel.
cv::Mat render_floor_and_slab(const data::Camera& c, cv::Mat* what = nullptr) {
  cv::Mat im(c.height, c.width, CV_8UC3), w(c.height, c.width, CV_32S);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector3d C = c.centre(), r = c.ray(x + 0.5, y + 0.5);
      double v = 200;
      int kind = 2;
      if (r.z() < -1e-9) {
        const Eigen::Vector3d S = C + ((0.8 - C.z()) / r.z()) * r;
        if (S.x() >= 0.2 && S.x() <= 2 && S.y() >= 2 && S.y() <= 6) {
          v = 128 + 100 * std::sin(5 * S.x() + 1) * std::sin(4 * S.y()), kind = 1;
        } else {
          const Eigen::Vector3d X = C + (-C.z() / r.z()) * r;
          v = 128 + 100 * std::sin(1.5 * X.x()) * std::cos(1.0 * X.y()), kind = 0;
        }
      }
      im.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<std::uint8_t>(v));
      w.at<int>(y, x) = kind;
    }
  if (what) *what = w;
  return im;
}

}  // namespace

TEST(FloorConsistency, TheFloorLooksTheSameFromTheNextViewASlabAboveItDoesNot) {
  data::Camera a = camera_at(0, 0, 1.6), b = camera_at(0.6, 0, 1.6);
  a.name = "a", b.name = "b";
  cv::Mat what;
  const cv::Mat ia = render_floor_and_slab(a, &what), ib = render_floor_and_slab(b);
  // Superpixels: 0 the floor left of the slab, 3 the floor below it (both
  // near enough for the texture not to alias, and seen by b), 1 the slab,
  // 2 the sky, 4 the rest of the floor (towards the horizon).
  data::SuperpixelView v;
  v.name = "a";
  v.labels = cv::Mat(a.height, a.width, CV_32S);
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const int k = what.at<int>(y, x);
      v.labels.at<int>(y, x) = k != 0 ? k : y >= 45 ? 3 : (y >= 32 && x < 30) ? 0 : 4;
    }
  v.superpixels.resize(5);
  for (int s = 0; s < 5; ++s) {
    v.superpixels[static_cast<std::size_t>(s)].id = s;
    v.superpixels[static_cast<std::size_t>(s)].bbox = cv::boundingRect(v.labels == s);
    const cv::Moments mo = cv::moments(v.labels == s, true);
    v.superpixels[static_cast<std::size_t>(s)].centroid = {mo.m10 / mo.m00 + 0.5, mo.m01 / mo.m00 + 0.5};
    ASSERT_GT(cv::countNonZero(v.labels == s), 50) << s;
  }
  FloorPlane f;
  f.found = true;  // z = 0, normal up
  LabelOptions o;
  const std::vector<double> c = floor_consistency(a, ia, v, f, {&b}, {&ib}, o);
  ASSERT_EQ(c.size(), 5u);
  std::printf("P(floor) from colour: floor %.3f / %.3f, slab %.3f, sky %.3f\n", c[0], c[3], c[1], c[2]);
  EXPECT_GT(c[0], 0.8);
  EXPECT_GT(c[3], 0.8);
  EXPECT_LT(c[1], 0.3) << "the slab put on the floor lands elsewhere in b";
  EXPECT_EQ(c[2], -1) << "the sky's rays miss the floor";
  // No neighbour, or sigma 0: nothing judged.
  EXPECT_EQ(floor_consistency(a, ia, v, f, {}, {}, o), std::vector<double>(5, -1.0));
  // The wrong image type is named.
  cv::Mat grey;
  cv::cvtColor(ia, grey, cv::COLOR_BGR2GRAY);
  EXPECT_THROW(floor_consistency(a, grey, v, f, {&b}, {&ib}, o), std::invalid_argument);
  // E_c decides a superpixel E_g and E_a leave open: with it, the slab is
  // not floor and the road is.
  data::DepthSampleView none;
  none.name = "a";
  LabelOptions only_c = o;
  only_c.smoothness = 0;
  const auto l = label_floor(a, v, none, f, Appearance{}, {}, only_c, c);
  EXPECT_EQ(std::vector<std::uint8_t>(l.begin(), l.begin() + 4), std::vector<std::uint8_t>({1, 0, 0, 1}));
  EXPECT_EQ(nearest_views({&a, &b}, 0, 3), std::vector<int>({1}));
}

TEST(FloorAppearance, TheColourModelsSeparateTwoClusters) {
  std::vector<Eigen::Vector3d> grey, green;
  cv::RNG rng(2);
  for (int i = 0; i < 60; ++i) grey.emplace_back(50 + rng.gaussian(3), rng.gaussian(2), rng.gaussian(2));
  for (int i = 0; i < 60; ++i) green.emplace_back(60 + rng.gaussian(3), -40 + rng.gaussian(3), 30 + rng.gaussian(3));
  const Appearance a(grey, green, 3);
  ASSERT_FALSE(a.empty());
  EXPECT_GT(a.floor_probability({50, 0, 0}), 0.99);
  EXPECT_LT(a.floor_probability({60, -40, 30}), 0.01);
  EXPECT_TRUE(Appearance(grey, {}, 3).empty()) << "no other colours: no model";
  EXPECT_EQ(Appearance(grey, {}, 3).floor_probability({50, 0, 0}), 0.5);
}

namespace {

struct Street {
  test::Runtime rt;
  Street() {
    register_scene_synthetic_nodes(rt.registry());
    register_segment_slic_nodes(rt.registry());
    register_depth_samples_nodes(rt.registry());
    register_floor_nodes(rt.registry());
  }
  Graph graph(const json& floor_params = json::object()) {
    Graph g;
    g.id = "floor";
    g.base_dir = rt.dir();
    g.nodes = {
        node("street", "ibr.scene.synthetic", {{"views", 10}, {"heldout_every", 5}, {"width", 320}, {"height", 240}}),
        node("slic", "ibr.segment.slic", {{"count", 300}}), node("samples", "ibr.depth.samples", {{"use_mesh", false}}),
        node("floor", "ibr.geometry.floor", floor_params)};
    for (const char* l : {"street.scene -> slic.scene", "street.scene -> samples.scene",
                          "slic.superpixels -> samples.superpixels", "street.scene -> floor.scene",
                          "slic.superpixels -> floor.superpixels", "samples.depth_samples -> floor.depth_samples"})
      g.links.push_back(link(l));
    return g;
  }
};

}  // namespace

TEST(FloorNode, TheStreetsRoadIsFoundAndItsGroundSuperpixelsLabelled) {
  Street s;
  // keep_real 0: every floor superpixel gets the plane's samples, so the
  // labels can be read back from them.
  const RunResult r = s.rt.run(s.graph({{"keep_real", 0}}));
  ASSERT_TRUE(r.ok()) << (r.find("floor") ? r.find("floor")->error : "");
  const Artifact m = s.rt.output(r, "floor", "metrics");
  const json f = m.meta().at("floor");
  ASSERT_TRUE(f.at("found").get<bool>()) << f.dump();
  const Eigen::Vector3d n(f["normal"][0].get<double>(), f["normal"][1].get<double>(), f["normal"][2].get<double>());
  const double tilt = std::acos(std::min(1.0, n.dot(Eigen::Vector3d::UnitZ()))) * 180 / M_PI;
  const data::Scene scene = data::read_scene(s.rt.output(r, "street", "scene"));
  std::vector<double> d;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : scene.points) c += p.X;
  c /= static_cast<double>(scene.points.size());
  for (const auto& p : scene.points) d.push_back((p.X - c).norm());
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  const double scale = d[d.size() / 2];
  std::printf("floor normal (%.4f %.4f %.4f), %.3f degrees from z; offset %.4f (scale %.2f)\n", n.x(), n.y(), n.z(),
              tilt, f["offset"].get<double>(), scale);
  EXPECT_LT(tilt, 2.0);
  EXPECT_LT(std::abs(f["offset"].get<double>()), 0.01 * scale) << "the road is z = 0";
  // Superpixels by their true majority material: ground or not, against the labels.
  const data::Truth truth = data::read_truth(s.rt.output(r, "street", "truth"), data::TruthParts::materials_only());
  std::map<std::string, const data::TruthView*> truth_of;
  for (const auto& t : truth.views) truth_of[t.name] = &t;
  int ground_id = -1;
  for (const auto& [id, name] : truth.materials)
    if (name == "ground") ground_id = id;
  ASSERT_GE(ground_id, 0);
  const Artifact spa = s.rt.output(r, "slic", "superpixels");
  const auto out = data::read_depth_samples(s.rt.output(r, "floor", "depth_samples"));
  long right = 0, all = 0, floor_count = 0, missed = 0, wrong = 0;
  for (int i = 0; i < data::superpixel_view_count(spa); ++i) {
    const data::SuperpixelView v = data::read_superpixel_view(spa, i);
    const cv::Mat& M = truth_of.at(v.name)->material;
    std::vector<std::array<long, 2>> votes(v.superpixels.size(), {0, 0});
    for (int y = 0; y < v.labels.rows; ++y)
      for (int x = 0; x < v.labels.cols; ++x) {
        const int id = v.labels.at<int>(y, x);
        if (id >= 0) ++votes[static_cast<std::size_t>(id)][M.at<std::uint8_t>(y, x) == ground_id];
      }
    std::vector<bool> labelled(v.superpixels.size(), false);
    // Labelled floor: every sample of the superpixel lies on the plane.
    for (const auto& dv : out)
      if (dv.name == v.name) {
        std::vector<int> on(v.superpixels.size(), 0), count(v.superpixels.size(), 0);
        for (const auto& smp : dv.samples) {
          if (smp.superpixel < 0) continue;
          const Eigen::Vector3d X = scene.cameras[static_cast<std::size_t>(i)].R.transpose() *
                                    (smp.depth * (scene.cameras[static_cast<std::size_t>(i)].K().inverse() *
                                                  Eigen::Vector3d(smp.xy.x(), smp.xy.y(), 1)) -
                                     scene.cameras[static_cast<std::size_t>(i)].t);
          ++count[static_cast<std::size_t>(smp.superpixel)];
          on[static_cast<std::size_t>(smp.superpixel)] += std::abs(n.dot(X) + f["offset"].get<double>()) < 1e-6;
        }
        for (std::size_t k = 0; k < v.superpixels.size(); ++k) labelled[k] = count[k] > 0 && on[k] == count[k];
      }
    for (std::size_t k = 0; k < v.superpixels.size(); ++k) {
      const bool ground = votes[k][1] > votes[k][0];
      ++all, right += ground == labelled[k], floor_count += labelled[k];
      missed += ground && !labelled[k], wrong += !ground && labelled[k];
    }
  }
  std::printf("ground superpixels labelled right: %ld of %ld (%.3f); %ld floor, %ld ground missed, %ld not ground\n",
              right, all, static_cast<double>(right) / all, floor_count, missed, wrong);
  // The goal is 0.95. Seed 1 here (the tuning seed) gives 0.951
  // with the thesis' terms, 0.959 with E_c (photo_sigma 8; 5 gave 0.965 but
  // leaves little room for real photos' noise) and 0.965 with the unsampled
  // patches' term (unsampled_weight 4). The misses left are mostly car-paint
  // superpixels without samples whose colour the floor model claims.
  EXPECT_GE(static_cast<double>(right) / all, 0.95);
  EXPECT_GT(floor_count, all / 10) << "a street's ground is a large part of its views";
  EXPECT_NEAR(f.at("superpixels").get<double>(), static_cast<double>(floor_count) / all, 1e-9);
  // By default, floor superpixels that MVS sampled keep their samples.
  const RunResult k = s.rt.run(s.graph());
  ASSERT_TRUE(k.ok());
  const json fk = s.rt.output(k, "floor", "metrics").meta().at("floor");
  EXPECT_EQ(fk.at("superpixels").get<double>(), f.at("superpixels").get<double>()) << "the same labels";
  EXPECT_LT(fk.at("samples_added").get<long>(), f.at("samples_added").get<long>());
}

TEST(FloorNode, ScribblesHoldSuperpixelsAndBadOnesAreNamed) {
  data::SuperpixelView v;
  v.name = "a";
  v.labels = cv::Mat(20, 40, CV_32S, cv::Scalar(0));
  v.labels(cv::Rect(20, 0, 20, 20)).setTo(1);
  v.superpixels.resize(2);
  const json good = {{"views", {{"a", {{{"label", "other"}, {"points", {{25, 5}, {30, 5}}}}}}}}};
  const std::vector<int> s = read_scribbles(good, "scribbles.json", v);
  EXPECT_EQ(s[0], -1);
  EXPECT_EQ(s[1], 0);
  EXPECT_EQ(read_scribbles({{"views", json::object()}}, "f", v), std::vector<int>({-1, -1})) << "no strokes here";
  try {
    read_scribbles({{"views", {{"a", {{{"label", "road"}, {"points", {{1, 1}}}}}}}}}, "scribbles.json", v);
    ADD_FAILURE() << "no throw";
  } catch (const NodeError& e) {
    EXPECT_NE(std::string(e.what()).find("scribbles.json: views.a[0].label"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_scribbles(json::array(), "f", v), NodeError);
}

TEST(FloorNode, TurnedOffTheSamplesPassAndDefaultsAreTheStructs) {
  Street s;
  const RunResult r = s.rt.run(s.graph({{"enabled", false}}));
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(s.rt.output(r, "floor", "metrics").meta().at("floor").at("found").get<bool>());
  const auto in = data::read_depth_samples(s.rt.output(r, "samples", "depth_samples"));
  const auto out = data::read_depth_samples(s.rt.output(r, "floor", "depth_samples"));
  ASSERT_EQ(in.size(), out.size());
  for (std::size_t i = 0; i < in.size(); ++i) EXPECT_EQ(in[i].samples.size(), out[i].samples.size());
  test::expect_struct_defaults(s.rt.registry(), "ibr.geometry.floor", param_table());
}
