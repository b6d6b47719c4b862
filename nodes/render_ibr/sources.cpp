#include "ibrflow/render_ibr/sources.h"

#include "ibrflow/data/labels.h"
#include "ibrflow/data/superpixels.h"

#include <tbb/parallel_for.h>

#include <map>
#include <stdexcept>
#include <string>

namespace ibrflow::render_ibr {

namespace {

template <class T>
std::map<std::string, std::size_t> index_by_name(const std::vector<T>& v) {
  std::map<std::string, std::size_t> m;
  for (std::size_t i = 0; i < v.size(); ++i) m.emplace(v[i].name, i);
  return m;
}

std::size_t find(const std::map<std::string, std::size_t>& map, const std::string& name, const char* port) {
  const auto it = map.find(name);
  if (it == map.end())
    throw std::invalid_argument("view '" + name + "' of input 'superpixels' is missing from input '" + port + "'");
  return it->second;
}

}  // namespace

std::vector<SourceInput> read_sources(const SourceArtifacts& in, const std::function<void()>& on_view) {
  if (!in.scene || !in.superpixels || !in.depth_samples || !in.planes)
    throw std::invalid_argument("read_sources needs scene, superpixels, depth_samples and planes");
  const data::Scene scene = data::read_scene(*in.scene);
  const auto samples = data::read_depth_samples(*in.depth_samples);
  const auto planes = data::read_planes(*in.planes);
  std::vector<data::LabelView> labels;
  if (in.labels) labels = data::read_labels(*in.labels);
  const auto cams = index_by_name(scene.cameras), by_samples = index_by_name(samples),
             by_planes = index_by_name(planes), by_labels = index_by_name(labels);
  const int n = data::superpixel_view_count(*in.superpixels);
  std::vector<SourceInput> out(static_cast<std::size_t>(n));
  tbb::parallel_for(0, n, [&](int i) {
    if (on_view) on_view();
    data::SuperpixelView v = data::read_superpixel_view(*in.superpixels, i);
    const data::Camera& cam = scene.cameras[find(cams, v.name, "scene")];
    auto& s = out[static_cast<std::size_t>(i)];
    try {
      s.view = warp::make_source_view(cam, v, samples[find(by_samples, v.name, "depth_samples")],
                                      planes[find(by_planes, v.name, "planes")]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("view '" + v.name + "': " + e.what());
    }
    s.image = data::read_scene_image(*in.scene, cam);
    s.superpixels = v.labels;
    if (in.labels) s.labels = labels[find(by_labels, v.name, "labels")].labels;
  });
  return out;
}

}  // namespace ibrflow::render_ibr
