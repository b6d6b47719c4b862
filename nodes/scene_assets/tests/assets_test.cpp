// ibr.scene.assets through the executor on a street written by the test
// (a textured OBJ + MTL + PNG with two facade walls and a box "car"), its
// errors, and the shared street-1 model when it is there.
#include "ibrflow/scene_assets/assets.h"
#include "ibrflow/scene_assets/nodes.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/scene_synthetic/model.h"
#include "ibrflow_test/param_defaults.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <set>

using namespace ibrflow;
namespace fs = std::filesystem;

namespace {

// World (Z up) -> OBJ (Y up): the inverse of the node's (x, y, z) -> (x, -z, y).
void v(std::ofstream& o, double x, double y, double z) { o << "v " << x << ' ' << z << ' ' << -y << '\n'; }

// A quad with uv from world coordinates (metres / 4), so the texture repeats.
void quad(std::ofstream& o, int& n, const std::array<std::array<double, 3>, 4>& p, bool ground) {
  for (const auto& q : p) {
    v(o, q[0], q[1], q[2]);
    o << "vt " << q[0] / 4 << ' ' << (ground ? q[1] : q[2]) / 4 << '\n';
  }
  o << "f " << n + 1 << '/' << n + 1 << ' ' << n + 2 << '/' << n + 2 << ' ' << n + 3 << '/' << n + 3 << ' ' << n + 4
    << '/' << n + 4 << '\n';
  n += 4;
}

// Blocky random colours: texture MVS can match at 96x72.
void write_texture(const fs::path& file) {
  cv::Mat small(32, 32, CV_8UC3), big;
  cv::RNG rng(7);
  rng.fill(small, cv::RNG::UNIFORM, 20, 235);
  cv::resize(small, big, {256, 256}, 0, 0, cv::INTER_NEAREST);
  ASSERT_TRUE(cv::imwrite(file.string(), big));
}

// Ground x in [-12, 12], y in [-8, 10]; wall A at y = 8; wall B slanted
// from (4, 8) to (12, 2); both 6 m high.
fs::path write_street(const fs::path& dir, const std::string& texture = "tex.png") {
  write_texture(dir / "tex.png");
  std::ofstream m(dir / "street.mtl");
  m << "newmtl street\nKd 1 1 1\nmap_Kd " << texture << "\nnewmtl wall\nKd 1 1 1\nmap_Kd " << texture << '\n';
  std::ofstream o(dir / "street.obj");
  o << "mtllib street.mtl\n";
  int n = 0;
  o << "usemtl street\n";
  quad(o, n, {{{-12, -8, 0}, {12, -8, 0}, {12, 10, 0}, {-12, 10, 0}}}, true);
  o << "usemtl wall\n";
  quad(o, n, {{{-12, 8, 0}, {4, 8, 0}, {4, 8, 6}, {-12, 8, 6}}}, false);
  quad(o, n, {{{4, 8, 0}, {12, 2, 0}, {12, 2, 6}, {4, 8, 6}}}, false);
  return dir / "street.obj";
}

// A 4 x 1.8 x 1.4 m box: red paint sides, a dark "glass" top.
fs::path write_car(const fs::path& dir) {
  std::ofstream m(dir / "car.mtl");
  m << "newmtl paint\nKd 0.8 0.2 0.1\nnewmtl glass\nKd 0.05 0.05 0.05\n";
  std::ofstream o(dir / "car.obj");
  o << "mtllib car.mtl\n";
  for (double z : {0.0, 1.4})
    for (double y : {-0.9, 0.9})
      for (double x : {-2.0, 2.0}) v(o, x, y, z);
  // Vertex k = 1 + x + 2y + 4z (bits).
  o << "usemtl paint\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\nf 1 3 4 2\nusemtl glass\nf 5 6 8 7\n";
  return dir / "car.obj";
}

Graph one_node(const fs::path& dir, json params) {
  Graph g;
  g.id = "assets";
  g.base_dir = dir;
  g.nodes.push_back(ibrflow::test::node("street", "ibr.scene.assets", std::move(params)));
  return g;
}

json small_params(const fs::path& mesh, const std::string& cars) {
  return {{"scene_mesh", mesh.string()},
          {"cars", cars},
          {"views", 10},
          {"heldout_every", 4},
          {"width", 96},
          {"height", 72},
          {"path_start", {-4, -4, 0}},
          {"path_end", {4, -4, 0}},
          {"look_dir", {0, 1, -0.1}},
          {"camera_height", 1.6},
          {"mvs_samples", 0.05}};
}

}  // namespace

TEST(Node, DefaultsAreTheParamsStruct) {
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  ibrflow::test::expect_struct_defaults(rt.registry(), "ibr.scene.assets", scene_assets::param_table());
  const NodeType* t = rt.registry().find("ibr.scene.assets");
  EXPECT_TRUE(t->find_param("scene_mesh")->references);
  EXPECT_TRUE(t->find_param("cars")->path_list);
  EXPECT_TRUE(t->find_param("cars")->references);
  json fixed = t->default_params();
  fixed["ground_raycast"] = false;
  EXPECT_FALSE(param_enabled(*t->find_param("ground_height"), t->default_params()));
  EXPECT_TRUE(param_enabled(*t->find_param("ground_height"), fixed));
}

TEST(Node, RunsOnAWrittenStreetWithACar) {
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  const fs::path mesh = write_street(rt.dir());
  write_car(rt.dir());
  const RunResult r = rt.run(one_node(rt.dir(), small_params(mesh, "car.obj")));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;

  const Artifact sa = rt.output(r, "street", "scene");
  const data::Scene scene = data::read_scene(sa);
  const data::Scene held = data::read_scene(rt.output(r, "street", "heldout"));
  EXPECT_EQ(scene.cameras.size(), 8u);  // views 2 and 6 are held out
  ASSERT_EQ(held.cameras.size(), 2u);
  EXPECT_FALSE(scene.points.empty());
  std::set<std::string> train_names;
  for (const auto& c : scene.cameras) train_names.insert(c.name);
  for (const auto& c : held.cameras) EXPECT_FALSE(train_names.count(c.name)) << c.name;

  const auto truth = data::read_truth(rt.output(r, "street", "truth")).views;
  ASSERT_EQ(truth.size(), 10u);
  std::array<long, scene_synthetic::kMaterialCount> pixels{};
  for (const auto& t : truth) {
    for (int y = 0; y < t.depth.rows; ++y)
      for (int x = 0; x < t.depth.cols; ++x) {
        const int m = t.material.at<std::uint8_t>(y, x);
        ++pixels[static_cast<std::size_t>(m)];
        const float d = t.depth.at<float>(y, x);
        if (m != scene_synthetic::kNone) {
          EXPECT_TRUE(std::isfinite(d) && d > 0) << t.name << " " << x << "," << y;
        }
      }
  }
  EXPECT_GT(pixels[scene_synthetic::kFacade], 0);
  EXPECT_GT(pixels[scene_synthetic::kGround], 0);
  EXPECT_GT(pixels[scene_synthetic::kCarPaint], 0);
  EXPECT_GT(pixels[scene_synthetic::kCarWindow], 0);
  std::cout << "coverage: " << scene.extra.at("synthetic").at("mvs_stats").at("materials").dump() << '\n';
}

// Issue 14 item 6: every car is scored against its truth, so the truth names
// it per view: instance pixels, the visible box (their bounds), the whole
// projected box, and the model file with its pose and dimensions.
TEST(Node, TruthNamesEachCarItsBoxesItsModelAndItsPose) {
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  const fs::path mesh = write_street(rt.dir());
  write_car(rt.dir());
  json p = small_params(mesh, "car.obj;car.obj");
  p["car_spacing"] = 5.0;
  const RunResult r = rt.run(one_node(rt.dir(), p));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Artifact ta = rt.output(r, "street", "truth");
  data::TruthParts parts;
  parts.instance = true;
  const data::Truth truth = data::read_truth(ta, parts);
  const data::TruthObjects objects = data::read_truth_objects(ta);
  ASSERT_EQ(objects.objects.size(), 2u);
  for (const auto& o : objects.objects) {
    EXPECT_NEAR(o.dimensions.x(), 4.0, 1e-6);
    EXPECT_NEAR(o.dimensions.y(), 1.8, 1e-6);
    EXPECT_NEAR(o.dimensions.z(), 1.4, 1e-6);
    EXPECT_EQ(o.name, "car");
    // Model origin (ground contact centre) car_offset = 7 m towards look_dir
    // (flattened) from the path's middle (0, -4), the two cars 5 m apart along x.
    const Eigen::Vector3d at = o.model_to_world.block<3, 1>(0, 3);
    EXPECT_NEAR(at.y(), 3.0, 1e-6);
    EXPECT_NEAR(std::abs(at.x()), 2.5, 1e-6);
    EXPECT_NEAR(at.z(), 0.0, 1e-6);
  }
  int seen = 0;
  for (const auto& t : truth.views) {
    ASSERT_FALSE(t.instance.empty()) << t.name;
    const auto& boxes = objects.views.at(t.name);
    for (const auto& b : boxes) {
      // The visible box is exactly the bounds of the car's instance pixels,
      // and lies inside the amodal one.
      cv::Mat mask = t.instance == b.id;
      const cv::Rect rect = cv::boundingRect(mask);
      EXPECT_EQ(b.pixels, cv::countNonZero(mask)) << t.name;
      if (b.pixels == 0) continue;
      ++seen;
      EXPECT_EQ(b.box.x0, rect.x);
      EXPECT_EQ(b.box.y1, rect.y + rect.height);
      EXPECT_GE(b.box.x0, b.amodal.x0 - 1.0);
      EXPECT_LE(b.box.x1, b.amodal.x1 + 1.0);
      // Car pixels are paint or glass, nothing else.
      for (int y = 0; y < mask.rows; ++y)
        for (int x = 0; x < mask.cols; ++x)
          if (mask.at<std::uint8_t>(y, x)) {
            const int m = t.material.at<std::uint8_t>(y, x);
            ASSERT_TRUE(m == scene_synthetic::kCarPaint || m == scene_synthetic::kCarWindow) << m;
          }
    }
  }
  EXPECT_GT(seen, 10);
}

// Issue 14 item 6: textures with alpha (TORCS tree billboards) were drawn as
// opaque black rectangles in the views and the truth. A wall textured with a
// fully transparent PNG is no surface: no facade pixel, no depth there.
TEST(Node, TransparentTexelsAreNoSurfaceInTheViewsAndTheTruth) {
  const auto facade_pixels = [](const std::string& wall_texture, bool transparent) {
    ibrflow::test::Runtime rt;
    register_scene_assets_nodes(rt.registry());
    const fs::path mesh = write_street(rt.dir());
    cv::Mat clear(16, 16, CV_8UC4, cv::Scalar(0, 0, 0, transparent ? 0 : 255));
    EXPECT_TRUE(cv::imwrite((rt.dir() / wall_texture).string(), clear));
    std::ofstream(rt.dir() / "street.mtl")
        << "newmtl street\nKd 1 1 1\nmap_Kd tex.png\nnewmtl wall\nKd 1 1 1\nmap_Kd " << wall_texture << '\n';
    const RunResult r = rt.run(one_node(rt.dir(), small_params(mesh, "")));
    EXPECT_TRUE(r.ok()) << r.nodes[0].error;
    std::array<long, scene_synthetic::kMaterialCount> pixels{};
    if (!r.ok()) return pixels;
    for (const auto& t : data::read_truth(rt.output(r, "street", "truth")).views)
      for (int y = 0; y < t.material.rows; ++y)
        for (int x = 0; x < t.material.cols; ++x) ++pixels[t.material.at<std::uint8_t>(y, x)];
    return pixels;
  };
  const auto opaque = facade_pixels("wall.png", false);
  const auto clear = facade_pixels("wall.png", true);
  EXPECT_GT(opaque[scene_synthetic::kFacade], 1000) << "the control: an opaque wall is seen";
  EXPECT_EQ(clear[scene_synthetic::kFacade], 0) << "a transparent wall is drawn";
  EXPECT_GT(clear[scene_synthetic::kGround], 0);
  EXPECT_GT(clear[scene_synthetic::kNone], opaque[scene_synthetic::kNone]) << "the sky shows through it";
}

// TORCS car skins keep a reflection mask in their alpha: a car whose
// texture is transparent everywhere is still a whole car (cutting it out
// left scattered fragments of the street-1 cars).
TEST(Node, CarTextureAlphaIsNoCutOut) {
  const auto car_pixels = [](bool transparent) {
    ibrflow::test::Runtime rt;
    register_scene_assets_nodes(rt.registry());
    const fs::path mesh = write_street(rt.dir());
    write_car(rt.dir());
    cv::Mat skin(16, 16, CV_8UC4, cv::Scalar(40, 60, 200, transparent ? 0 : 255));
    EXPECT_TRUE(cv::imwrite((rt.dir() / "skin.png").string(), skin));
    std::ofstream(rt.dir() / "car.mtl") << "newmtl paint\nKd 1 1 1\nmap_Kd skin.png\nnewmtl glass\nKd 0.05 0.05 0.05\n";
    const RunResult r = rt.run(one_node(rt.dir(), small_params(mesh, "car.obj")));
    EXPECT_TRUE(r.ok()) << r.nodes[0].error;
    long n = 0;
    if (!r.ok()) return n;
    for (const auto& t : data::read_truth(rt.output(r, "street", "truth")).views)
      n += cv::countNonZero(t.material == scene_synthetic::kCarPaint);
    return n;
  };
  const long opaque = car_pixels(false);
  EXPECT_GT(opaque, 500);
  EXPECT_EQ(car_pixels(true), opaque);
}

// The executor hashes the mesh file for the cache key, so it refuses the
// graph before the node runs.
TEST(Node, MissingMeshIsAnErrorNamingTheFile) {
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  std::string e;
  try {
    const RunResult r = rt.run(one_node(rt.dir(), small_params(rt.dir() / "no-such-street.obj", "")));
    ASSERT_FALSE(r.ok());
    e = r.nodes[0].error;
  } catch (const std::exception& ex) {
    e = ex.what();
  }
  EXPECT_NE(e.find("no-such-street.obj"), std::string::npos) << e;
}

TEST(Node, MissingCarIsAnErrorNamingTheFile) {
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  // Car files are hashed into the cache key, so a missing one is refused
  // before anything runs, naming the param and the file.
  try {
    rt.run(one_node(rt.dir(), small_params(write_street(rt.dir()), (rt.dir() / "no-car.obj").string())));
    FAIL() << "a missing car file was accepted";
  } catch (const GraphInvalid& e) {
    EXPECT_NE(std::string(e.what()).find("param 'cars'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no-car.obj"), std::string::npos) << e.what();
  }
}

TEST(Node, MissingTextureIsAnErrorNamingMaterialAndFile) {
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  const RunResult r = rt.run(one_node(rt.dir(), small_params(write_street(rt.dir(), "gone.png"), "")));
  ASSERT_FALSE(r.ok());
  const std::string& e = r.nodes[0].error;
  EXPECT_NE(e.find("gone.png"), std::string::npos) << e;
  EXPECT_NE(e.find("street"), std::string::npos) << e;
}

TEST(Node, Street1WithACarRendersAndReportsCoverage) {
  const fs::path shared = IBRFLOW_SHARED_DIR;
  const fs::path mesh = shared / "data/street-1/street-1.obj";
  const fs::path car = shared / "data/cad-cars/car1-stock1/model.obj";
  if (!fs::exists(mesh) || !fs::exists(car)) GTEST_SKIP() << "no " << mesh << " or " << car;
  ibrflow::test::Runtime rt;
  register_scene_assets_nodes(rt.registry());
  // The defaults frame street-1; only the size is made small.
  const json p = {{"scene_mesh", mesh.string()}, {"cars", car.string()}, {"views", 10}, {"width", 128}, {"height", 96},
                  {"mvs_samples", 0.05}};
  const RunResult r = rt.run(one_node(rt.dir(), p));
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const Artifact sa = rt.output(r, "street", "scene");
  const data::Scene scene = data::read_scene(sa);
  for (const auto& c : scene.cameras) {
    const cv::Mat img = data::read_scene_image(sa, c);
    cv::Scalar mean, sd;
    cv::meanStdDev(img.reshape(1), mean, sd);
    EXPECT_GT(sd[0], 5.0) << c.name << " looks blank";
  }
  long car_px = 0, surface_px = 0, total = 0;
  for (const auto& t : data::read_truth(rt.output(r, "street", "truth")).views) {
    for (int y = 0; y < t.material.rows; ++y)
      for (int x = 0; x < t.material.cols; ++x) {
        const int m = t.material.at<std::uint8_t>(y, x);
        car_px += m == scene_synthetic::kCarPaint || m == scene_synthetic::kCarWindow;
        surface_px += m != scene_synthetic::kNone;
        ++total;
      }
  }
  EXPECT_GT(surface_px, total / 3);
  EXPECT_GT(car_px, 0);
  const json& st = scene.extra.at("synthetic").at("mvs_stats").at("materials");
  for (auto it = st.begin(); it != st.end(); ++it)
    std::cout << "street-1 MVS coverage " << it.key() << ": " << it.value().dump() << '\n';
  std::cout << "street-1: " << scene.points.size() << " MVS points, car pixels " << car_px << "/" << total << '\n';
}

// Issue 14 item 6: cars longer than car_spacing were placed through each
// other; the row keeps car_gap free between neighbours.
TEST(Row, LongCarsAreSpacedByTheirLengthsShortOnesByTheSpacing) {
  using scene_assets::row_offsets;
  const std::vector<double> short_row = row_offsets({4.0, 4.0, 4.0}, 6.0, 0.5);
  ASSERT_EQ(short_row.size(), 3u);
  EXPECT_DOUBLE_EQ(short_row[0], -6.0);  // as before: centred, 6 apart
  EXPECT_DOUBLE_EQ(short_row[1], 0.0);
  EXPECT_DOUBLE_EQ(short_row[2], 6.0);
  const std::vector<double> lengths = {10.0, 4.0, 12.0};
  const std::vector<double> at = row_offsets(lengths, 6.0, 0.5);
  for (std::size_t i = 1; i < at.size(); ++i) {
    const double free_space = (at[i] - 0.5 * lengths[i]) - (at[i - 1] + 0.5 * lengths[i - 1]);
    EXPECT_GE(free_space, 0.5 - 1e-12) << "cars " << i - 1 << " and " << i << " overlap";
  }
  EXPECT_NEAR(at.front() + at.back(), 0.0, 1e-12) << "the row stays centred";
  EXPECT_TRUE(row_offsets({}, 6.0, 0.5).empty());
  EXPECT_EQ(row_offsets({7.0}, 6.0, 0.5), std::vector<double>{0.0});
  EXPECT_THROW(row_offsets({-1.0}, 6.0, 0.5), std::invalid_argument);
  EXPECT_THROW(row_offsets({1.0, std::nan("")}, 6.0, 0.5), std::invalid_argument);
  EXPECT_THROW(row_offsets({1.0}, 6.0, -1.0), std::invalid_argument);
}
