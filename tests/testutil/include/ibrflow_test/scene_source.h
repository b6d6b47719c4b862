// A test-only node type that writes a Scene built in code, so the selective
// nodes can be run through the real executor on a known scene.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/registry.h"

#include <functional>
#include <utility>
#include <vector>

namespace ibrflow::test {

using SceneMaker = std::function<std::pair<data::Scene, std::vector<cv::Mat>>()>;

// Registers `id` (output "scene"); its int param "variant" only changes the
// cache key, so one test can feed several scenes.
inline void register_scene_source(Registry& r, const std::string& id, SceneMaker make) {
  r.add(NodeTypeBuilder(id, 1)
            .doc("test scene built in code")
            .output("scene", DataType::Scene, "the scene")
            .param_int("variant", 0, 0, 1000, "", "cache key only")
            .run([make](NodeContext& ctx) {
              auto [scene, images] = make();
              data::write_scene(ctx.output("scene"), std::move(scene), images);
            })
            .build());
}

inline std::vector<cv::Mat> grey_images(const data::Scene& s) {
  std::vector<cv::Mat> out;
  for (const auto& c : s.cameras) out.emplace_back(c.height, c.width, CV_8UC3, cv::Scalar(90, 120, 150));
  return out;
}

}  // namespace ibrflow::test
