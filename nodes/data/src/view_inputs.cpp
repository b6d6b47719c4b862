#include "ibrflow/data/view_inputs.h"

#include <tbb/parallel_for.h>

#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace ibrflow::data {

ViewInputs read_view_inputs(NodeContext& ctx, std::optional<std::pair<int, int>> range) {
  ViewInputs in;
  in.scene = data::read_scene(ctx.input("scene"), {.points = false});
  in.superpixels = &ctx.input("superpixels");
  const int views = data::superpixel_view_count(*in.superpixels);
  // A chunk reads its own views' samples only: all of them, per chunk, made
  // a chunked run quadratic in views.
  const auto [first, last] = range ? *range : ctx.item_range(views);
  if (first < 0 || first > last || last > views)
    throw NodeError("views [" + std::to_string(first) + ", " + std::to_string(last) +
                    ") asked of input 'superpixels' (" + std::to_string(views) + " views)");
  int sample_views = 0;
  data::read_depth_samples(ctx.input("depth_samples"), 0, 0, &sample_views);
  if (views != sample_views)
    throw NodeError("input 'superpixels' has " + std::to_string(views) + " views but 'depth_samples' has " +
                    std::to_string(sample_views) + "; both must come from the same scene");
  in.samples = data::read_depth_samples(ctx.input("depth_samples"), first, last);
  std::map<std::string, int> by_name;
  for (std::size_t i = 0; i < in.scene.cameras.size(); ++i)
    by_name.emplace(in.scene.cameras[i].name, static_cast<int>(i));
  in.first = first;
  for (const auto& v : in.samples) {
    const auto it = by_name.find(v.name);
    if (it == by_name.end())
      throw NodeError("view '" + v.name +
                      "' of input 'depth_samples' is not a camera of input "
                      "'scene' (" +
                      std::to_string(in.scene.cameras.size()) + " cameras)");
    in.camera.push_back(it->second);
  }
  return in;
}

void for_each_view(NodeContext& ctx, const ViewInputs& in, const std::string& verb,
                   const std::function<void(int, const data::SuperpixelView&)>& fn) {
  std::mutex mu;
  std::size_t done = 0;
  const std::size_t n = in.size();
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    ctx.check_cancel();
    const data::SuperpixelView view = data::read_superpixel_view(*in.superpixels, in.first + static_cast<int>(i));
    const auto& samples = in.samples[i];
    if (view.name != samples.name)
      throw NodeError("view " + std::to_string(in.first + static_cast<int>(i)) + " is '" + view.name +
                      "' in input 'superpixels' but '" + samples.name + "' in 'depth_samples'");
    const data::Camera& cam = in.scene.cameras[static_cast<std::size_t>(in.camera[i])];
    if (!view.labels.empty() && (view.labels.cols != cam.width || view.labels.rows != cam.height))
      throw NodeError("view '" + view.name + "': label image is " + std::to_string(view.labels.cols) + "x" +
                      std::to_string(view.labels.rows) + " but the camera is " + std::to_string(cam.width) + "x" +
                      std::to_string(cam.height) + "; segment the scene's own images");
    try {
      fn(static_cast<int>(i), view);
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    std::lock_guard lk(mu);
    ++done;
    ctx.progress(static_cast<double>(done) / static_cast<double>(n), verb + " " + view.name);
  });
}

int superpixel_views_of(const InputMap& inputs) { return superpixel_view_count(*inputs.at("superpixels").front()); }

}  // namespace ibrflow::data
