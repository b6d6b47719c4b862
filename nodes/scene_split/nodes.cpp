#include "ibrflow/scene_split/nodes.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/scene_split/split.h"

#include <spdlog/spdlog.h>

namespace ibrflow {

const ParamTable<scene_split::SplitOptions>& scene_split::param_table() {
  using P = SplitOptions;
  static const auto t =
      ParamTable<P>()
          .number("every", &P::every, 2, 100000, "views", "hold out every k-th view")
          .number("offset", &P::offset, 0, 99999, "views", "index of the first held-out view (< every)")
          .number("min_track", &P::min_track, 1, 1000, "views", "training observations a point needs to stay");
  return t;
}

namespace {

std::vector<cv::Mat> images_of(const Artifact& a, const data::Scene& s, NodeContext& ctx) {
  std::vector<cv::Mat> out;
  for (const auto& c : s.cameras) {
    ctx.check_cancel();
    out.push_back(data::read_scene_image(a, c));
  }
  return out;
}

NodeType split_node() {
  return NodeTypeBuilder("ibr.scene.split", 1)
      .label("Hold out views")
      .category("scene")
      .doc(
          "Splits a calibrated scene for leave-views-out evaluation: view i is held out when "
          "i % every == offset (every 8th, as NeRF-style benchmarks do; a capture too short for "
          "that still holds one view out). Points keep only their training observations and "
          "need min_track of them, so nothing only the held-out views saw is left.")
      .input("scene", DataType::Scene, "the whole capture")
      .output("training", DataType::Scene, "the views to build from, with their points and mesh")
      .output("heldout", DataType::Scene, "the held-out views: cameras and photos, no points")
      .params(scene_split::param_table())
      .run([](NodeContext& ctx) {
        const scene_split::SplitOptions o = scene_split::param_table().read(ctx.params());
        const Artifact& in = ctx.input("scene");
        const data::Scene scene = data::read_scene(in);
        scene_split::Split s;
        try {
          s = scene_split::split_scene(scene, o);
        } catch (const std::invalid_argument& e) {
          throw NodeError(std::string("input 'scene': ") + e.what());
        }
        ctx.log().info("{} training views, {} held out, {} of {} points kept", s.training.cameras.size(),
                       s.heldout.cameras.size(), s.training.points.size(), scene.points.size());
        const auto train_images = images_of(in, s.training, ctx);
        const auto held_images = images_of(in, s.heldout, ctx);
        ctx.progress(0.5, "writing the training views");
        data::write_scene(ctx.output("training"), std::move(s.training), train_images);
        data::write_scene(ctx.output("heldout"), std::move(s.heldout), held_images);
        ctx.progress(1.0, "done");
      })
      .build();
}

}  // namespace

void register_scene_split_nodes(Registry& registry) { registry.add(split_node()); }

}  // namespace ibrflow
