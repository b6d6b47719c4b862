// A constructed street for the object-chain evaluation: cameras on a line
// looking along +Y at box-shaped cars standing on Z = 0 (model frame as the
// database's: length along +X, origin at the centre of the ground contact),
// and writers of the artifacts ibr.eval.objects reads: the truth (depth.json
// with objects, boxes from the true poses), detections, poses, a one-model
// database and a scene with photos.
#pragma once

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/eval_objects/score.h"

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <string>
#include <vector>

namespace ibrflow::test {

inline constexpr int kW = 320, kH = 240;

// Camera `i` at (5 i - 5, -15, 1) looking along +Y, image Y down = world -Z.
inline data::Camera street_camera(int i) {
  data::Camera c;
  c.name = "view_" + std::to_string(i);
  c.width = kW, c.height = kH;
  c.fx = c.fy = 300;
  c.cx = kW / 2.0, c.cy = kH / 2.0;
  c.R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  c.t = -c.R * Eigen::Vector3d(5.0 * i - 5.0, -15, 1);
  return c;
}

// The eight corners of a car of these dimensions in the model frame.
inline std::vector<Eigen::Vector3d> box_vertices(const Eigen::Vector3d& dims) {
  std::vector<Eigen::Vector3d> v;
  for (int k = 0; k < 8; ++k)
    v.emplace_back((k & 1 ? 0.5 : -0.5) * dims.x(), (k & 2 ? 0.5 : -0.5) * dims.y(), k & 4 ? dims.z() : 0.0);
  return v;
}

inline data::TriMesh box_mesh(const Eigen::Vector3d& dims) {
  data::TriMesh m;
  m.vertices = box_vertices(dims);
  const int f[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                        {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
  for (const auto& t : f) m.faces.emplace_back(t[0], t[1], t[2]);
  return m;
}

// A similarity: scale, then a turn about Z by `yaw_deg`, then `at`.
inline Eigen::Matrix4d pose(const Eigen::Vector3d& at, double yaw_deg = 0, double scale = 1) {
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  a.translate(at);
  a.rotate(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()));
  a.scale(scale);
  return a.matrix();
}

struct StreetCar {
  int id = 1;
  std::string name = "sedan";
  Eigen::Vector3d dims{4.0, 1.8, 1.5};
  Eigen::Matrix4d model_to_world = Eigen::Matrix4d::Identity();
  long pixels = 5000;  // visible pixels in every view
};

// The truth objects of `cars` seen by `views` cameras: each car's boxes are
// its projected box (visible = amodal: nothing occludes).
inline data::TruthObjects street_truth(const std::vector<StreetCar>& cars, int views) {
  data::TruthObjects t;
  for (const auto& c : cars) {
    data::TruthObject o;
    o.id = c.id;
    o.name = c.name;
    o.model = c.name + "/model.obj";
    o.dimensions = c.dims;
    o.model_to_world = c.model_to_world;
    t.objects.push_back(o);
  }
  for (int i = 0; i < views; ++i) {
    const data::Camera cam = street_camera(i);
    auto& list = t.views[cam.name];
    for (const auto& c : cars)
      if (const auto b = eval_objects::projected_box(box_vertices(c.dims), c.model_to_world, cam)) {
        data::TruthObjectView v;
        v.id = c.id;
        v.box = v.amodal = *b;
        v.pixels = c.pixels;
        list.push_back(v);
      }
  }
  return t;
}

// Perfect detections: one box per shown car, of its object (id = car id + 100).
inline data::Detections perfect_detections(const data::TruthObjects& t, int views) {
  data::Detections d;
  d.detector = "test";
  for (int i = 0; i < views; ++i) {
    data::ViewDetections v;
    v.view = street_camera(i).name;
    v.width = kW, v.height = kH;
    double score = 0.9;
    for (const auto& g : t.views.at(v.view)) {
      data::Detection b;
      b.box = g.box;
      b.score = score -= 0.05;
      b.object = g.id + 100;
      v.boxes.push_back(b);
    }
    d.views.push_back(v);
  }
  return d;
}

// depth.json of the truth (no per-pixel files: the evaluation reads cameras and objects only).
inline void write_truth(ArtifactWriter& out, const data::TruthObjects& t, int views) {
  json objects = json::array(), jviews = json::array();
  for (const auto& o : t.objects)
    objects.push_back({{"id", o.id},
                       {"model", o.model},
                       {"name", o.name},
                       {"dimensions", {o.dimensions.x(), o.dimensions.y(), o.dimensions.z()}},
                       {"model_to_world", data::matrix_to_json(o.model_to_world)},
                       {"scale", 1.0}});
  for (int i = 0; i < views; ++i) {
    const data::Camera cam = street_camera(i);
    json vo = json::array();
    for (const auto& v : t.views.at(cam.name))
      vo.push_back({{"id", v.id},
                    {"box", data::box_to_json(v.box)},
                    {"amodal_box", data::box_to_json(v.amodal)},
                    {"pixels", v.pixels},
                    {"truncated", v.truncated}});
    jviews.push_back({{"name", cam.name},
                      {"split", "train"},
                      {"index", i},
                      {"split_index", i},
                      {"camera", data::camera_to_json(cam)},
                      {"files", json::object()},
                      {"objects", vo}});
  }
  out.write_json("depth.json", {{"ibrflow_depth", 1},
                                {"count", views},
                                {"width", kW},
                                {"height", kH},
                                {"units", "m"},
                                {"materials", json::array()},
                                {"views", jviews},
                                {"objects", objects}});
}

// A database of one box model per entry of `models` (name, dimensions): its
// mesh and a render of one viewpoint.
inline void write_database(ArtifactWriter& out, const std::vector<std::pair<std::string, Eigen::Vector3d>>& models) {
  json jm = json::array();
  for (std::size_t i = 0; i < models.size(); ++i) {
    const auto& [name, d] = models[i];
    jm.push_back({{"index", i},
                  {"name", name},
                  {"file", name + "/model.obj"},
                  {"dimensions", {d.x(), d.y(), d.z()}},
                  {"file_to_model", data::matrix_to_json(Eigen::Matrix4d::Identity())}});
    const int m = static_cast<int>(i);
    data::write_mesh_ply(out.path(cad_database::mesh_file(m)), box_mesh(d));
    cv::Mat render(64, 64, CV_8UC3, cv::Scalar(128, 128, 128)), mask = cv::Mat::zeros(64, 64, CV_8U);
    cv::rectangle(render, cv::Rect(8, 24, 48, 20), cv::Scalar(40, 40, 200), cv::FILLED);
    cv::rectangle(mask, cv::Rect(8, 24, 48, 20), cv::Scalar(255), cv::FILLED);
    cv::imwrite(out.path(cad_database::render_stem(m, 0) + ".png").string(), render);
    cv::imwrite(out.path(cad_database::render_stem(m, 0) + ".mask.png").string(), mask);
  }
  out.write_json("database.json", {{"ibrflow_cad_database", 1},
                                   {"size", 64},
                                   {"distance", 10.0},
                                   {"viewpoints", {{{"index", 0}, {"azimuth_deg", 0.0}, {"elevation_deg", 0.0}}}},
                                   {"models", jm}});
}

inline void write_street_scene(ArtifactWriter& out, const data::TruthObjects& t, int views) {
  data::Scene s;
  s.format = "synthetic";
  s.source = "eval_objects test street";
  std::vector<cv::Mat> images;
  for (int i = 0; i < views; ++i) {
    s.cameras.push_back(street_camera(i));
    cv::Mat m(kH, kW, CV_8UC3, cv::Scalar(90, 140, 90));
    for (const auto& v : t.views.at(s.cameras.back().name))
      cv::rectangle(m, cv::Rect2d(v.box.x0, v.box.y0, v.box.width(), v.box.height()), cv::Scalar(30, 30, 180),
                    cv::FILLED);
    images.push_back(m);
  }
  data::ScenePoint p;
  p.X = Eigen::Vector3d(0, 0, 0.5);
  s.points.push_back(p);
  data::write_scene(out, s, images);
}

}  // namespace ibrflow::test
