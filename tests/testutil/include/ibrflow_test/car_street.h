// One procedural car ("suv" by default) parked in the test street
// (street_obj.h), seen by 10 views of ibr.scene.assets with simulated MVS
// points, and a database of every procedural shape: a scene with a known
// car, pose and instance masks for the alignment and morph tests. Callers
// link ibrflow_cad_database, ibrflow_scene_assets, OpenCV imgcodecs and
// imgproc.
#pragma once

#include "ibrflow/cad_database/database.h"
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_database/procedural.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/scene_assets/nodes.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/street_obj.h"

#include <memory>
#include <stdexcept>
#include <string>

namespace ibrflow::test {

struct CarStreet {
  data::Scene scene;
  std::vector<cv::Mat> images;
  data::TruthObjects truth;
  data::Truth views;  // cameras and instance masks
  cad_database::Database db;
  std::shared_ptr<Runtime> runtime;  // owns the artifacts' folder
};

// The street's graph: node "db" (every procedural shape, 64 px renders)
// and node "street" (the car parked 7 m from a 10-view path, view 4 held
// out), for tests that add nodes to it. Registers both node families in rt.
inline Graph car_street_graph(Runtime& rt, const std::string& car = "suv") {
  register_cad_database_nodes(rt.registry());
  register_scene_assets_nodes(rt.registry());
  for (const auto& shape : cad_database::procedural_car_shapes())
    cad_database::write_procedural_car(rt.dir() / "all", shape);
  Graph g;
  g.id = "car_street";
  g.base_dir = rt.dir();
  g.nodes = {node("db", "ibr.cad.database", {{"models", (rt.dir() / "all").string()}, {"size", 64}}),
             node("street", "ibr.scene.assets",
                  {{"scene_mesh", write_street_obj(rt.dir()).string()},
                   {"cars", (rt.dir() / "all" / car / "model.obj").string()},
                   {"views", 10},
                   {"heldout_every", 10},
                   {"width", 480},
                   {"height", 360},
                   {"path_start", {-6, -4, 0}},
                   {"path_end", {6, -4, 0}},
                   {"look_dir", {0, 1, -0.05}},
                   {"camera_height", 1.6},
                   {"mvs_samples", 0.05},
                   {"car_offset", 7.0}})};
  return g;
}

inline CarStreet make_car_street(const std::string& car = "suv") {
  CarStreet s;
  s.runtime = std::make_shared<Runtime>();
  Runtime& rt = *s.runtime;
  const Graph g = car_street_graph(rt, car);
  const RunResult r = rt.run(g);
  for (const auto& n : r.nodes)
    if (!n.error.empty()) throw std::runtime_error(n.node + ": " + n.error);
  const Artifact sa = rt.output(r, "street", "scene");
  s.scene = data::read_scene(sa);
  for (const auto& cam : s.scene.cameras) s.images.push_back(data::read_scene_image(sa, cam));
  const Artifact truth = rt.output(r, "street", "truth");
  s.truth = data::read_truth_objects(truth);
  s.views = data::read_truth(truth, {false, false, false, true});
  s.db = cad_database::read_database(rt.output(r, "db", "database"));
  return s;
}

inline int model_index(const CarStreet& s, const std::string& name) {
  for (std::size_t m = 0; m < s.db.models.size(); ++m)
    if (s.db.models[m].name == name) return static_cast<int>(m);
  throw std::runtime_error("no model " + name);
}

inline data::TriMesh model_mesh(const CarStreet& s, const std::string& name) {
  return data::read_mesh_ply(s.db.artifact.file(cad_database::mesh_file(model_index(s, name))));
}

}  // namespace ibrflow::test
