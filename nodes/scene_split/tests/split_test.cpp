// The leave-views-out split: which views are held out, what points keep,
// the errors, and the node through the executor.
#include "ibrflow/scene_split/nodes.h"
#include "ibrflow/scene_split/split.h"

#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

using namespace ibrflow;
using scene_split::SplitOptions;

namespace {

data::Scene scene_of(int views) {
  data::Scene s;
  for (int i = 0; i < views; ++i) {
    data::Camera c;
    c.name = "v" + std::to_string(i);
    c.width = 8;
    c.height = 6;
    c.fx = c.fy = 10;
    c.cx = 4;
    c.cy = 3;
    c.t = Eigen::Vector3d(-0.1 * i, 0, 0);
    s.cameras.push_back(c);
  }
  // Point p is seen by views p and p + 1.
  for (int p = 0; p + 1 < views; ++p) {
    data::ScenePoint q;
    q.X = Eigen::Vector3d(0.1 * p, 0, 2);
    q.track = {{p, {4, 3}}, {p + 1, {3, 3}}};
    s.points.push_back(q);
  }
  return s;
}

}  // namespace

TEST(Split, EveryKthViewIsHeldOutAndTracksAreRemapped) {
  SplitOptions o;
  o.every = 4;
  const auto s = scene_split::split_scene(scene_of(10), o);
  EXPECT_EQ(s.heldout_index, (std::vector<int>{0, 4, 8}));
  EXPECT_EQ(s.training_index, (std::vector<int>{1, 2, 3, 5, 6, 7, 9}));
  EXPECT_EQ(s.heldout.cameras[1].name, "v4");
  EXPECT_TRUE(s.heldout.points.empty());
  // Points 1-2 (views 1, 2) and 2-3 stay; 0-1, 3-4, 4-5 ... lose a view.
  for (const auto& p : s.training.points) {
    ASSERT_EQ(p.track.size(), 2u);
    for (const auto& ob : p.track) EXPECT_LT(ob.view, 7);
  }
  EXPECT_EQ(s.training.points.size(), 4u);           // (1,2) (2,3) (5,6) (6,7)
  EXPECT_EQ(s.training.points[0].track[0].view, 0);  // old view 1 is training view 0
  o.min_track = 1;
  EXPECT_EQ(scene_split::split_scene(scene_of(10), o).training.points.size(), 9u);
}

TEST(Split, ShortCapturesStillHoldOneViewOut) {
  SplitOptions o;
  o.every = 8;
  o.offset = 5;
  const auto s = scene_split::split_scene(scene_of(3), o);
  EXPECT_EQ(s.heldout_index, std::vector<int>{2});
  EXPECT_EQ(s.training.cameras.size(), 2u);
}

TEST(Split, BadOptionsAndTinyScenesAreNamed) {
  SplitOptions o;
  o.every = 1;
  EXPECT_THROW(scene_split::split_scene(scene_of(4), o), std::invalid_argument);
  o.every = 4;
  o.offset = 4;
  try {
    scene_split::split_scene(scene_of(4), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'offset' is 4"), std::string::npos);
  }
  o.offset = 0;
  try {
    scene_split::split_scene(scene_of(1), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at least 2"), std::string::npos);
  }
}

TEST(Split, NodeWritesBothScenesWithTheirPhotos) {
  test::Runtime rt;
  register_scene_split_nodes(rt.registry());
  // A source node writing the scene with one flat image per view.
  rt.registry().add(NodeTypeBuilder("test.scene_source", 1)
                        .output("scene", DataType::Scene, "a scene")
                        .run([](NodeContext& ctx) {
                          data::Scene s = scene_of(6);
                          std::vector<cv::Mat> imgs;
                          for (int i = 0; i < 6; ++i) imgs.emplace_back(6, 8, CV_8UC3, cv::Scalar(10 * i, 0, 0));
                          data::write_scene(ctx.output("scene"), s, imgs);
                        })
                        .build());
  Graph g;
  g.id = "split";
  g.nodes = {test::node("src", "test.scene_source"), test::node("split", "ibr.scene.split", {{"every", 3}})};
  g.links = {test::link("src.scene -> split.scene")};
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.to_json(g).dump(2);
  const data::Scene held = data::read_scene(rt.output(r, "split", "heldout"));
  ASSERT_EQ(held.cameras.size(), 2u);  // views 0 and 3
  EXPECT_EQ(held.cameras[1].name, "v3");
  const cv::Mat img = data::read_scene_image(rt.output(r, "split", "heldout"), held.cameras[1]);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0)[0], 30);
  EXPECT_EQ(data::read_scene(rt.output(r, "split", "training")).cameras.size(), 4u);

  g.nodes[1].params["every"] = 7;
  g.nodes[1].params["offset"] = 6;
  const RunResult ok = rt.run(g);  // 6 views: the last one is held out
  EXPECT_TRUE(ok.ok());
}

// Params named once: the descriptor's defaults are SplitOptions{}'s.
TEST(Split, DescriptorDefaultsAreTheOptionsStruct) {
  test::Runtime rt;
  register_scene_split_nodes(rt.registry());
  const NodeType* t = rt.registry().find("ibr.scene.split");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(scene_split::param_table().write(SplitOptions{}), t->default_params());
}
