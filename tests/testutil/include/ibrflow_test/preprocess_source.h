// A test node writing the inputs of the preprocessing nodes from constructed
// data: two 64 x 48 views, each a 4 x 3 grid of 16 x 16 superpixels; the top
// two rows carry 12 exact samples of the plane `kPlaneN`.X + `kPlaneD` = 0,
// the bottom row none.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/node.h"
#include "ibrflow_test/grid_view.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace ibrflow::test {

inline const Eigen::Vector3d kPlaneN = Eigen::Vector3d(0.2, -0.3, 1).normalized();
inline constexpr double kPlaneD = -3.0;
inline constexpr int kViews = 2, kGrid = 4, kRows = 3, kCell = 16;

inline data::Camera source_camera(int i) {
  data::Camera c;
  c.name = "cam" + std::to_string(i);
  c.width = kGrid * kCell, c.height = kRows * kCell;
  c.fx = c.fy = 60;
  c.cx = c.width / 2.0, c.cy = c.height / 2.0;
  c.t = Eigen::Vector3d(0.1 * i, 0, 0);
  return c;
}

inline data::SuperpixelView source_superpixels(int i) {
  auto v = grid_view(kGrid, kRows, kCell, kCell, source_camera(i).name);
  for (auto& s : v.superpixels) s.hist = mix_hist(0.1 + 0.02 * (s.id % kGrid));
  return v;
}

inline data::DepthSampleView source_samples(int i) {
  const data::Camera cam = source_camera(i);
  const auto v = source_superpixels(i);
  data::DepthSampleView out{cam.name, {}};
  out.superpixels = static_cast<int>(v.superpixels.size());
  for (const auto& sp : v.superpixels) {
    if (sp.id >= kGrid * (kRows - 1)) continue;
    for (int k = 0; k < 12; ++k) {
      data::DepthSample s;
      s.superpixel = sp.id;
      s.xy = {sp.bbox.x + 1.5 + (k % 4) * 4.0, sp.bbox.y + 2.5 + (k / 4) * 5.0 + 0.3 * (k % 4)};
      const Eigen::Vector3d r((s.xy.x() - cam.cx) / cam.fx, (s.xy.y() - cam.cy) / cam.fy, 1);
      s.depth = -kPlaneD / kPlaneN.dot(r);
      out.samples.push_back(s);
    }
  }
  return out;
}

// "rename": the depth samples' second view gets a name the scene lacks.
inline NodeType preprocess_source_node() {
  return NodeTypeBuilder("test.preprocess_source", 1)
      .doc("constructed scene, superpixels and depth samples")
      .output("scene", DataType::Scene, "two cameras")
      .output("superpixels", DataType::Superpixels, "grids")
      .output("depth_samples", DataType::DepthSamples, "plane samples, bottom row empty")
      .param_bool("rename", false, "misname a depth-sample view")
      .run([](NodeContext& ctx) {
        data::Scene scene;
        scene.format = "synthetic";
        std::vector<cv::Mat> images;
        data::SuperpixelWriter sw(ctx.output("superpixels"));
        std::vector<data::DepthSampleView> samples;
        for (int i = 0; i < kViews; ++i) {
          scene.cameras.push_back(source_camera(i));
          images.emplace_back(kRows * kCell, kGrid * kCell, CV_8UC3, cv::Scalar(90, 120, 150));
          sw.add(source_superpixels(i));
          samples.push_back(source_samples(i));
        }
        if (ctx.param<bool>("rename")) samples[1].name = "elsewhere";
        data::write_scene(ctx.output("scene"), scene, images);
        sw.finish();
        data::write_depth_samples(ctx.output("depth_samples"), samples);
      })
      .build();
}

// Every param has a doc, numbers a range and a unit, every port a doc.
inline void expect_documented(const NodeType& t) {
  EXPECT_FALSE(t.doc.empty()) << t.id;
  for (const auto& p : t.params) {
    EXPECT_FALSE(p.doc.empty()) << t.id << "." << p.name;
    if (p.kind == ParamKind::Int || p.kind == ParamKind::Float) {
      EXPECT_TRUE(p.min && p.max) << t.id << "." << p.name << " needs a range";
      EXPECT_TRUE(p.name == "seed" || !p.unit.empty()) << t.id << "." << p.name << " needs a unit";
    }
  }
  for (const auto& p : t.inputs) EXPECT_FALSE(p.doc.empty()) << t.id << " input " << p.name;
  for (const auto& p : t.outputs) EXPECT_FALSE(p.doc.empty()) << t.id << " output " << p.name;
}

}  // namespace ibrflow::test
