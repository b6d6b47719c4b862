#include "ibrflow/render_mixed/sources.h"

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/mesh_morph/nodes.h"
#include "ibrflow/read_input.h"

#include <map>
#include <memory>
#include <optional>

namespace ibrflow::render_mixed {

std::vector<PosedCar> read_cars(const Artifact& pa, const Artifact* database, CarMesh which) {
  const data::ObjectPoses poses = read_input("poses", [&] { return data::read_object_poses(pa); });
  // Only the morphed proxy reads the morph's files.
  const std::map<int, data::TriMesh> morphs =
      which == CarMesh::Morphed ? mesh_morph::read_morphed(pa, poses, "poses") : std::map<int, data::TriMesh>{};
  std::optional<cad_database::Database> db;
  std::optional<cad_database::MeshCache> models;
  const auto database_mesh = [&](int model) -> const data::TriMesh* {
    if (!database)
      throw NodeError("input 'database' is required for car_mesh '" +
                      std::string(which == CarMesh::Morphed ? "morphed' (objects without a morphed mesh)"
                                                            : "aligned' or 'initial'") +
                      ": link the CAD database");
    if (!db) {
      db = read_input("database", [&] { return cad_database::read_database(*database, false); });
      models.emplace(*db);
    }
    return read_input("database", [&] { return models->get(model); });
  };
  const auto morphed = [&](int object) -> const data::TriMesh* {
    const auto it = morphs.find(object);
    return it == morphs.end() ? nullptr : &it->second;
  };
  try {
    return posed_cars(poses, which, database_mesh, morphed);
  } catch (const std::invalid_argument& e) {
    throw NodeError(std::string("input 'poses': ") + e.what());
  }
}

json drop_cars(std::vector<render_ibr::SourceInput>& sources, const std::vector<PosedCar>& cars, const MixedParams& p,
               const std::function<void()>& on_view) {
  json dropped = json::object();
  if (cars.empty()) return dropped;
  for (auto& s : sources) {
    if (on_view) on_view();
    dropped[s.view.camera.name] =
        drop_covered(s.labels, s.superpixels, car_mask(cars, s.view.camera, p.car_margin_px), p.car_cover);
  }
  return dropped;
}

render_ibr::RenderOptions car_options(const MixedParams& p) {
  render_ibr::RenderOptions o = p.background.options;
  o.views = p.car_views;
  o.proxy = render_ibr::Proxy::Mesh;
  o.hole_fill = false;
  return o;
}

}  // namespace ibrflow::render_mixed
