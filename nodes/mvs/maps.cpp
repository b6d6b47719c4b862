#include "maps.h"

#include "ibrflow/data/npy.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <cstring>
#include <fstream>

namespace ibrflow::mvs {

std::vector<MapView> read_maps(const Artifact& a, const std::vector<data::Camera>& cameras) {
  const data::Truth t = read_input("depth_maps", [&] { return data::read_truth(a, {true, true, false, false}); });
  json index;
  try {
    index = json::parse(std::ifstream(a.dir() / "depth.json"));
  } catch (const json::exception& e) {
    throw NodeError("input 'depth_maps': depth.json: " + std::string(e.what()));
  }
  std::vector<MapView> out;
  for (std::size_t i = 0; i < t.views.size(); ++i) {
    const data::TruthView& v = t.views[i];
    MapView m;
    m.view = -1;
    for (std::size_t c = 0; c < cameras.size(); ++c)
      if (cameras[c].name == v.name) m.view = static_cast<int>(c);
    if (m.view < 0) throw NodeError("input 'depth_maps' has view '" + v.name + "', which the scene lacks");
    m.camera = v.camera;
    m.depth = v.depth;
    m.normal = v.normal;
    const json& files = index.at("views").at(i).at("files");
    if (files.contains("cost")) {
      const std::string rel = files["cost"].get<std::string>();
      const data::NpyArray c = read_input("depth_maps", [&] { return data::read_npy(a.dir() / rel); });
      if (c.dtype != "<f4" || c.shape != std::vector<std::size_t>{static_cast<std::size_t>(v.camera.height),
                                                                  static_cast<std::size_t>(v.camera.width)})
        throw NodeError("input 'depth_maps': " + rel + " is not float32 of the view's size");
      m.cost = cv::Mat(v.camera.height, v.camera.width, CV_32F);
      std::memcpy(m.cost.data, c.bytes.data(), m.cost.total() * sizeof(float));
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace ibrflow::mvs
