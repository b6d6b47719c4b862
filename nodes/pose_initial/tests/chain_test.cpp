// Retrieval and pose on rendered views with known answers: a street with two
// procedural cars of the database (ibr.scene.assets), their true boxes as
// detections, grouped, retrieved and posed; and a car left out of the
// database retrieves a model of similar size.
#include "ibrflow/cad_database/nodes.h"
#include "ibrflow/cad_database/procedural.h"
#include "ibrflow/cad_retrieve/retrieve.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/detect_multiview/group.h"
#include "ibrflow/pose_initial/nodes.h"
#include "ibrflow/scene_assets/nodes.h"
#include "ibrflow_test/runtime.h"
#include "ibrflow_test/street_obj.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <iostream>

using namespace ibrflow;
namespace fs = std::filesystem;

namespace {

struct Chain {
  data::Scene scene;
  std::vector<cv::Mat> images;
  data::TruthObjects truth;
  data::Detections det;
  cad_database::Database db;
};

// The run's scene, truth and database, and the cars' true visible boxes
// (of at least `min_pixels`) as detections, grouped: retrieval and pose
// measured without the detector's errors.
Chain load_chain(test::Runtime& rt, const RunResult& r, long min_pixels) {
  Chain c;
  const Artifact sa = rt.output(r, "street", "scene");
  c.scene = data::read_scene(sa);
  for (const auto& cam : c.scene.cameras) c.images.push_back(data::read_scene_image(sa, cam));
  c.truth = data::read_truth_objects(rt.output(r, "street", "truth"));
  c.db = cad_database::read_database(rt.output(r, "db", "database"));
  for (const auto& cam : c.scene.cameras) {
    data::ViewDetections v{cam.name, cam.width, cam.height, {}};
    for (const auto& t : c.truth.views.at(cam.name)) {
      if (t.pixels < min_pixels) continue;
      data::Detection d;
      d.box = t.box;
      d.score = 0.9;
      d.truncated = data::touches_border(t.box, cam.width, cam.height);
      v.boxes.push_back(d);
    }
    c.det.views.push_back(v);
  }
  c.det = detect_multiview::group_detections(c.det, c.scene, detect_multiview::GroupOptions{});
  return c;
}

// Retrieved and posed (metric scale) as the nodes do.
data::ObjectPoses retrieve_and_pose(const Chain& c) {
  const data::ObjectPoses ret = cad_retrieve::retrieve(c.det, c.scene, c.images, c.db, cad_retrieve::RetrieveOptions{});
  std::vector<std::vector<Eigen::Vector3d>> pts;
  std::vector<Eigen::Vector3d> dims;
  for (std::size_t m = 0; m < c.db.models.size(); ++m) {
    const std::string rel = cad_database::mesh_file(static_cast<int>(m));
    pts.push_back(pose_initial::subsample(data::read_mesh_ply(c.db.artifact.file(rel)).vertices, 400));
    dims.push_back(c.db.models[m].dimensions);
  }
  pose_initial::PoseOptions po;
  po.free_scale = false;  // a metric scene and metric models
  return pose_initial::pose_objects(ret, c.det, c.scene, pts, dims, po);
}

// The database of `in_db` shapes; the street shows cars `shown` (names).
Chain run_chain(test::Runtime& rt, const std::vector<int>& in_db, const std::vector<std::string>& shown) {
  register_cad_database_nodes(rt.registry());
  register_scene_assets_nodes(rt.registry());
  const auto shapes = cad_database::procedural_car_shapes();
  for (std::size_t i = 0; i < shapes.size(); ++i) cad_database::write_procedural_car(rt.dir() / "all", shapes[i]);
  std::string exclude;
  for (std::size_t i = 0; i < shapes.size(); ++i)
    if (std::find(in_db.begin(), in_db.end(), static_cast<int>(i)) == in_db.end()) exclude += shapes[i].name + ";";
  std::string cars;
  for (const auto& s : shown) cars += (rt.dir() / "all" / s / "model.obj").string() + ";";
  Graph g;
  g.id = "chain";
  g.base_dir = rt.dir();
  g.nodes = {test::node("db", "ibr.cad.database",
                        {{"models", (rt.dir() / "all").string()}, {"exclude", exclude}, {"size", 96}}),
             test::node("street", "ibr.scene.assets",
                        {{"scene_mesh", test::write_street_obj(rt.dir()).string()},
                         {"cars", cars},
                         {"views", 10},
                         {"heldout_every", 10},
                         {"width", 480},
                         {"height", 360},
                         {"path_start", {-6, -4, 0}},
                         {"path_end", {6, -4, 0}},
                         {"look_dir", {0, 1, -0.05}},
                         {"camera_height", 1.6},
                         {"mvs_samples", 0.05},
                         {"car_offset", 7.0},
                         {"car_spacing", 7.0}})};
  const RunResult r = rt.run(g);
  for (const auto& n : r.nodes)
    if (!n.error.empty()) throw std::runtime_error(n.node + ": " + n.error);
  return load_chain(rt, r, 300);
}

// The true car an object is: the one whose truth boxes it overlaps most.
int true_car(const Chain& c, int object) {
  std::map<int, int> votes;
  for (const auto& v : c.det.views)
    for (const auto& b : v.boxes)
      if (b.object == object && !b.inferred)
        for (const auto& t : c.truth.views.at(v.view))
          if (data::iou(b.box, t.box) > 0.5) ++votes[t.id];
  int best = -1, n = 0;
  for (const auto& [id, k] : votes)
    if (k > n) best = id, n = k;
  return best;
}

double rotation_error_deg(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  const Eigen::Matrix3d Ra = a.block<3, 3>(0, 0) / a.block<3, 1>(0, 0).norm();
  const Eigen::Matrix3d Rb = b.block<3, 3>(0, 0) / b.block<3, 1>(0, 0).norm();
  const double c = std::clamp(((Ra * Rb.transpose()).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / 3.14159265358979323846;
}

}  // namespace

TEST(Chain, CarsOfTheDatabaseAreRetrievedAndPosedWithinTheThresholds) {
  test::Runtime rt;
  const Chain c = run_chain(rt, {0, 1, 2, 3, 4, 5}, {"suv", "coupe"});
  ASSERT_EQ(c.det.objects.size(), 2u);
  const data::ObjectPoses posed = retrieve_and_pose(c);
  for (const auto& p : posed.objects) {
    const int id = true_car(c, p.object);
    ASSERT_GE(id, 1);
    const auto& t = c.truth.objects[static_cast<std::size_t>(id - 1)];
    ASSERT_FALSE(p.ranked.empty());
    std::vector<std::string> top5;
    for (std::size_t k = 0; k < std::min<std::size_t>(5, p.ranked.size()); ++k) top5.push_back(p.ranked[k].name);
    EXPECT_NE(std::find(top5.begin(), top5.end(), t.name), top5.end()) << t.name;
    ASSERT_TRUE(p.posed) << p.extra.dump();
    const double rot = rotation_error_deg(p.model_to_world, t.model_to_world);
    const double trans = (p.model_to_world.block<3, 1>(0, 3) - t.model_to_world.block<3, 1>(0, 3)).norm();
    std::cout << t.name << ": retrieved " << p.ranked[0].name << " (" << p.ranked[0].score << "), rotation error "
              << rot << " deg, translation error " << 100 * trans / t.dimensions.x() << " % of its length; "
              << p.extra.dump() << '\n';
    EXPECT_EQ(p.ranked[0].name, t.name);
    // A car seen from one side is the same car turned by 180 deg, but for details.
    EXPECT_LE(std::min(rot, 180 - rot), 10.0);
    EXPECT_LE(trans, 0.1 * t.dimensions.x());
  }
}

TEST(Chain, ACarLeftOutOfTheDatabaseRetrievesOneOfSimilarSize) {
  test::Runtime rt;
  // The sedan is out; hatchback, suv, coupe and van are in.
  const Chain c = run_chain(rt, {1, 2, 3, 5}, {"sedan"});
  ASSERT_EQ(c.det.objects.size(), 1u);
  const data::ObjectPoses ret = cad_retrieve::retrieve(c.det, c.scene, c.images, c.db, cad_retrieve::RetrieveOptions{});
  ASSERT_FALSE(ret.objects[0].ranked.empty());
  const std::string got = ret.objects[0].ranked[0].name;
  std::cout << "sedan left out: retrieved " << got << '\n';
  EXPECT_NE(got, "van");  // the one of a different build
}

// The shared street-1 with three TORCS cars and the 14-model TORCS
// database, from the cars' true boxes: retrieval and pose measured without
// the detector's errors, over the evaluation seeds (printed for the issue's
// figures; skipped without the shared data).
TEST(Chain, Street1TorcsCarsFromTheirTrueBoxes) {
  const fs::path shared = fs::path(IBRFLOW_SHARED_DIR) / "data";
  if (!fs::exists(shared / "street-1/street-1.obj") || !fs::exists(shared / "cad-cars"))
    GTEST_SKIP() << "no " << shared;
  test::Runtime rt;
  register_cad_database_nodes(rt.registry());
  register_scene_assets_nodes(rt.registry());
  const std::string cars = (shared / "cad-cars/car1-stock1/model.obj").string() + ";" +
                           (shared / "cad-cars/car4-trb1/model.obj").string() + ";" +
                           (shared / "cad-cars/baja-bug/model.obj").string();
  int n = 0, top1 = 0, top5 = 0;
  std::vector<double> rot, trans;
  for (const int seed : {101, 102, 103}) {
    Graph g;
    g.id = "street1";
    g.base_dir = rt.dir();
    g.nodes = {test::node("db", "ibr.cad.database", {{"models", (shared / "cad-cars").string()}}),
               test::node("street", "ibr.scene.assets",
                          {{"scene_mesh", (shared / "street-1/street-1.obj").string()},
                           {"cars", cars},
                           {"seed", seed},
                           {"views", 20},
                           {"width", 1024},
                           {"height", 768},
                           {"mvs_samples", 0.02}})};
    const RunResult r = rt.run(g);
    for (const auto& node : r.nodes) ASSERT_TRUE(node.error.empty()) << node.node << ": " << node.error;
    const Chain c = load_chain(rt, r, 400);
    const data::ObjectPoses posed = retrieve_and_pose(c);
    for (const auto& p : posed.objects) {
      const int id = true_car(c, p.object);
      if (id < 1 || p.ranked.empty()) continue;
      const auto& t = c.truth.objects[static_cast<std::size_t>(id - 1)];
      ++n;
      top1 += p.ranked[0].name == t.name;
      for (std::size_t k = 0; k < std::min<std::size_t>(5, p.ranked.size()); ++k) top5 += p.ranked[k].name == t.name;
      if (!p.posed) continue;
      rot.push_back(rotation_error_deg(p.model_to_world, t.model_to_world));
      trans.push_back(100 * (p.model_to_world.block<3, 1>(0, 3) - t.model_to_world.block<3, 1>(0, 3)).norm() /
                      t.dimensions.x());
      std::cout << "seed " << seed << " " << t.name << ": retrieved " << p.ranked[0].name << ", rotation error "
                << rot.back() << " deg, translation " << trans.back() << " %\n";
    }
  }
  const auto median = [](std::vector<double> v) {
    if (v.empty()) return -1.0;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  std::cout << "street-1, true boxes, seeds 101-103: " << n << " objects, retrieval top-1 "
            << double(top1) / std::max(n, 1) << ", top-5 " << double(top5) / std::max(n, 1)
            << ", rotation error median " << median(rot) << " deg, translation error median " << median(trans)
            << " % of the car length\n";
  EXPECT_GE(n, 6);
}
