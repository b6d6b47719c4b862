// COLMAP import: text and binary agree, observations reproject exactly,
// every supported camera model undistorts, dense outputs are picked up.
#include "ibrflow/scene_import/colmap.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow/scene_import/mesh_io.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

using namespace ibrflow;
using namespace ibrflow::scene_import;
using test::make_scene;

namespace {

// COLMAP's own forward models (colmap/sensor/models.h), written out here so
// the mapping of COLMAP params to OpenCV coefficients is checked, not assumed.
Eigen::Vector2d colmap_pixel(const std::string& model, const std::vector<double>& p, const Eigen::Vector2d& n) {
  const double u = n.x(), v = n.y(), u2 = u * u, v2 = v * v, uv = u * v, r2 = u2 + v2;
  double fx, fy, cx, cy, du = 0, dv = 0;
  if (model == "SIMPLE_RADIAL" || model == "RADIAL") {
    fx = fy = p[0], cx = p[1], cy = p[2];
    const double radial = p[3] * r2 + (model == "RADIAL" ? p[4] * r2 * r2 : 0.0);
    du = u * radial, dv = v * radial;
  } else {
    fx = p[0], fy = p[1], cx = p[2], cy = p[3];
    if (model == "OPENCV") {
      const double radial = p[4] * r2 + p[5] * r2 * r2;
      du = u * radial + 2 * p[6] * uv + p[7] * (r2 + 2 * u2);
      dv = v * radial + 2 * p[7] * uv + p[6] * (r2 + 2 * v2);
    } else if (model == "FULL_OPENCV") {
      const double r4 = r2 * r2, r6 = r4 * r2;
      const double radial = (1 + p[4] * r2 + p[5] * r4 + p[8] * r6) / (1 + p[9] * r2 + p[10] * r4 + p[11] * r6);
      du = u * radial + 2 * p[6] * uv + p[7] * (r2 + 2 * u2) - u;
      dv = v * radial + 2 * p[7] * uv + p[6] * (r2 + 2 * v2) - v;
    } else if (model == "OPENCV_FISHEYE") {
      const double r = std::sqrt(r2);
      if (r > 1e-12) {
        const double th = std::atan(r), t2 = th * th, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
        const double thd = th * (1 + p[4] * t2 + p[5] * t4 + p[6] * t6 + p[7] * t8);
        du = u * thd / r - u, dv = v * thd / r - v;
      }
    }
  }
  return {fx * (u + du) + cx, fy * (v + dv) + cy};
}

// The scene's cameras given `model`, observations moved to where that lens sees them.
ColmapModel distorted(const data::Scene& s, const std::string& model, const std::vector<double>& coeffs) {
  ColmapModel m = colmap_from_scene(s);
  for (std::size_t i = 0; i < m.cameras.size(); ++i) {
    const auto& c = s.cameras[i];
    auto& cam = m.cameras[i];
    cam.model = model;
    if (model == "SIMPLE_RADIAL" || model == "RADIAL")
      cam.params = {c.fx, c.cx, c.cy};
    else
      cam.params = {c.fx, c.fy, c.cx, c.cy};
    cam.params.insert(cam.params.end(), coeffs.begin(), coeffs.end());
    for (auto& o : m.images[i].points2d) {
      const Eigen::Vector3d xc = c.to_camera(s.points[static_cast<std::size_t>(o.point3d_id - 1)].X);
      const Eigen::Vector2d px = colmap_pixel(model, cam.params, {xc.x() / xc.z(), xc.y() / xc.z()});
      o.x = px.x(), o.y = px.y();
    }
  }
  return m;
}

class Colmap : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = make_scene();
    test::write_images(scene, tmp / "images");
  }
  test::TempDir tmp;
  data::Scene scene;
};

}  // namespace

TEST_F(Colmap, TextAndBinaryImportIdentically) {
  export_colmap_text(scene, tmp / "text");
  export_colmap_binary(scene, tmp / "bin");
  const Imported t = import_scene(tmp / "text");
  const Imported b = import_scene(tmp / "bin");
  EXPECT_EQ(t.format, Format::ColmapText);
  EXPECT_EQ(b.format, Format::ColmapBinary);
  EXPECT_EQ(t.detected_from, "cameras.txt");
  EXPECT_EQ(b.detected_from, "cameras.bin");
  test::expect_same_scene(t.scene, b.scene);
  ASSERT_EQ(t.images.size(), scene.cameras.size());
  for (std::size_t i = 0; i < t.images.size(); ++i) EXPECT_EQ(cv::norm(t.images[i], b.images[i], cv::NORM_INF), 0);
  // Read back as written, both forms hold the same model.
  const ColmapModel mt = read_colmap_text(tmp / "text"), mb = read_colmap_binary(tmp / "bin");
  ASSERT_EQ(mt.images.size(), mb.images.size());
  EXPECT_EQ(mt.images[2].q, mb.images[2].q);
  EXPECT_EQ(mt.images[2].points2d.size(), mb.images[2].points2d.size());
}

TEST_F(Colmap, ObservationsReprojectExactly) {
  export_colmap_binary(scene, tmp / "sparse");
  for (bool normalise : {false, true}) {
    ImportOptions o;
    o.normalise = normalise;
    o.load_images = false;
    const Imported r = import_scene(tmp / "sparse", o);
    EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6) << "normalise " << normalise;
    EXPECT_EQ(r.scene.points.size(), scene.points.size());
    // to_internal carries the user's points onto ours.
    for (std::size_t i = 0; i < scene.points.size(); ++i) {
      ASSERT_LT((r.scene.to_internal.apply(scene.points[i].X) - r.scene.points[i].X).norm(), 1e-12);
    }
    if (normalise) {
      EXPECT_NE(r.scene.to_internal.scale, 1.0);
    }
  }
}

TEST_F(Colmap, FindsModelAndImagesInProjectLayout) {
  // project/sparse/0 + project/images: the castle's layout, from the project folder.
  fs::create_directories(tmp / "project");
  fs::rename(tmp / "images", tmp / "project" / "images");
  export_colmap_binary(scene, tmp / "project" / "sparse" / "0");
  std::string by;
  EXPECT_EQ(detect_format(tmp / "project", &by), Format::ColmapBinary);
  EXPECT_EQ(by, "sparse/0/cameras.bin");
  const Imported r = import_scene(tmp / "project");
  EXPECT_EQ(r.scene.extra["detected_from"], "sparse/0/cameras.bin");
  EXPECT_EQ(r.images.size(), scene.cameras.size());
  // A file of the model works as well as its folder; a forced wrong format is refused.
  EXPECT_EQ(import_scene(tmp / "project/sparse/0/images.bin").scene.cameras.size(), scene.cameras.size());
  ImportOptions o;
  o.format = Format::ColmapText;
  EXPECT_NE(test::data_error([&] { import_scene(tmp / "project", o); }).find("no colmap-text scene"),
            std::string::npos);
}

TEST_F(Colmap, EveryDistortedModelUndistortsExactly) {
  const std::vector<std::pair<std::string, std::vector<double>>> models{
      {"SIMPLE_RADIAL", {-0.12}},
      {"RADIAL", {-0.1, 0.02}},
      {"OPENCV", {-0.1, 0.01, 0.001, -0.002}},
      {"FULL_OPENCV", {-0.1, 0.01, 0.001, -0.002, 0.001, 0.01, 0.002, 0.0005}},
      {"OPENCV_FISHEYE", {0.05, -0.01, 0.002, -0.0005}},
  };
  for (const auto& [model, coeffs] : models) {
    const fs::path dir = tmp / model;
    write_colmap_text(distorted(scene, model, coeffs), dir);
    ImportOptions o;
    o.normalise = false;
    o.images_dir = tmp / "images";
    const Imported r = import_scene(dir, o);
    EXPECT_LT(test::max_reprojection_error(r.scene), 1e-6) << model;
    EXPECT_TRUE(r.warnings.empty()) << model << ": " << r.warnings.front();
    EXPECT_EQ(r.scene.extra["camera_models"], json::array({model}));
    EXPECT_TRUE(r.scene.extra["undistorted"].get<bool>());
    // Observations land where the pinhole camera sees the points.
    for (std::size_t i = 0; i < scene.points.size(); ++i)
      for (std::size_t k = 0; k < scene.points[i].track.size(); ++k)
        ASSERT_LT((r.scene.points[i].track[k].xy - scene.points[i].track[k].xy).norm(), 1e-6) << model;
  }
}

TEST_F(Colmap, UnsupportedModelNamesModelFileAndLine) {
  ColmapModel m = colmap_from_scene(scene);
  m.cameras[2].model = "FOV";
  m.cameras[2].params = {150, 150, 80, 60, 0.1};
  write_colmap_text(m, tmp / "fov");
  const std::string e = test::data_error([&] { import_scene(tmp / "fov"); });
  EXPECT_NE(e.find("unsupported camera model FOV in"), std::string::npos) << e;
  EXPECT_NE(e.find("cameras.txt line 6"), std::string::npos) << e;  // 3 comment lines, then cameras 1, 2, 3
}

TEST_F(Colmap, DenseOutputsBesideTheModel) {
  export_colmap_binary(scene, tmp / "sparse" / "0");
  fs::create_directories(tmp / "dense" / "0");
  std::ofstream(tmp / "dense/0/fused.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                              "property float y\nproperty float z\nproperty uchar red\n"
                                              "property uchar green\nproperty uchar blue\nend_header\n"
                                              "0 0 0 255 0 0\n0.5 0 0 0 255 0\n0 0.5 0 0 0 255\n";
  std::ofstream(tmp / "dense/0/meshed-poisson.ply") << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                                                       "property float y\nproperty float z\nelement face 2\n"
                                                       "property list uchar int vertex_indices\nend_header\n"
                                                       "0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n";
  ImportOptions o;
  o.normalise = false;
  o.load_images = false;
  const Imported r = import_scene(tmp.path(), o);
  ASSERT_EQ(r.scene.points.size(), scene.points.size() + 3);
  const auto& last = r.scene.points.back();
  EXPECT_TRUE(last.track.empty());
  EXPECT_EQ(last.X, Eigen::Vector3d(0, 0.5, 0));
  EXPECT_EQ(last.rgb, (std::array<std::uint8_t, 3>{0, 0, 255}));
  ASSERT_TRUE(r.scene.mesh.has_value());
  EXPECT_EQ(r.scene.mesh->faces.size(), 2u);
  EXPECT_EQ(r.scene.mesh->vertices.size(), 4u);
  EXPECT_EQ(r.scene.extra["dense"]["mesh"], "meshed-poisson.ply");
  EXPECT_EQ(r.scene.extra["dense"]["fused_points"], 3);
}

TEST(MeshIo, ObjPolygonsAreTriangulatedAndPlaced) {
  test::TempDir tmp;
  std::ofstream(tmp / "quad.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
  const data::TriMesh m = read_mesh(tmp / "quad.obj");
  EXPECT_EQ(m.faces.size(), 2u);
  EXPECT_EQ(m.vertices.size(), 4u);
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) EXPECT_LT(static_cast<std::size_t>(f[k]), m.vertices.size());
  std::ofstream(tmp / "points.obj") << "v 0 0 0\nv 1 0 0\n";
  EXPECT_NE(test::data_error([&] { read_mesh(tmp / "points.obj"); }).find("no triangles"), std::string::npos);
  EXPECT_NE(test::data_error([&] { read_mesh(tmp / "missing.ply"); }).find("file not found"), std::string::npos);
}
