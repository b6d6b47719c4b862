#include "ibrflow/scene_synthetic/model.h"

namespace ibrflow::scene_synthetic {

const char* material_name(int id) {
  static const char* const names[kMaterialCount] = {"none",      "facade",     "ground", "vegetation",
                                                    "car_paint", "car_window", "pillar", "car_tyre"};
  return id >= 0 && id < kMaterialCount ? names[id] : "unknown";
}

std::size_t SceneModel::triangle_count() const {
  std::size_t n = 0;
  for (const auto& p : parts) n += p.indices.size() / 3;
  return n;
}

data::TriMesh SceneModel::to_trimesh(std::vector<std::uint8_t>* face_materials) const {
  data::TriMesh m;
  if (face_materials) face_materials->clear();
  for (const auto& p : parts) {
    const auto base = static_cast<int>(m.vertices.size());
    for (const auto& v : p.vertices) m.vertices.emplace_back(v.position[0], v.position[1], v.position[2]);
    for (std::size_t i = 0; i + 2 < p.indices.size(); i += 3) {
      m.faces.emplace_back(base + static_cast<int>(p.indices[i]), base + static_cast<int>(p.indices[i + 1]),
                           base + static_cast<int>(p.indices[i + 2]));
      if (face_materials) face_materials->push_back(p.material);
    }
  }
  return m;
}

}  // namespace ibrflow::scene_synthetic
