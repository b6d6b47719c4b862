#include "ibrflow/scene_synthetic/truth.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/npy.h"
#include "ibrflow/data/objects.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <map>

namespace ibrflow::scene_synthetic {
namespace {

std::string file_name(int index, const char* what) {
  char b[48];
  std::snprintf(b, sizeof b, "%04d.%s", index, what);
  return b;
}

// Per object seen or projected in the view: the box of its visible pixels,
// the box of its whole projection (vertices in front of the camera, clipped)
// and whether that projection leaves the image.
json view_objects(const SceneModel& model, const data::Camera& cam, const cv::Mat& instance) {
  struct Acc {
    data::Box box{1e30, 1e30, -1e30, -1e30}, amodal{1e30, 1e30, -1e30, -1e30};
    long pixels = 0;
    bool projected = false, behind = false;
  };
  std::map<int, Acc> acc;
  for (int y = 0; y < instance.rows; ++y) {
    const auto* row = instance.ptr<std::uint16_t>(y);
    for (int x = 0; x < instance.cols; ++x) {
      if (!row[x]) continue;
      Acc& a = acc[row[x]];
      a.box = {std::min(a.box.x0, double(x)), std::min(a.box.y0, double(y)), std::max(a.box.x1, x + 1.0),
               std::max(a.box.y1, y + 1.0)};
      ++a.pixels;
    }
  }
  for (const auto& p : model.parts) {
    if (!p.instance) continue;
    Acc& a = acc[p.instance];
    for (const auto& v : p.vertices) {
      const Eigen::Vector3d xc = cam.to_camera(Eigen::Vector3d(v.position[0], v.position[1], v.position[2]));
      if (xc.z() <= 1e-6) {
        a.behind = true;
        continue;
      }
      const Eigen::Vector2d px = cam.project_camera(xc);
      a.amodal = {std::min(a.amodal.x0, px.x()), std::min(a.amodal.y0, px.y()), std::max(a.amodal.x1, px.x()),
                  std::max(a.amodal.y1, px.y())};
      a.projected = true;
    }
  }
  json out = json::array();
  for (auto& [id, a] : acc) {
    if (!a.projected && !a.pixels) continue;
    const data::Box whole = a.projected ? a.amodal : data::Box{};
    const data::Box amodal = data::clip(whole, cam.width, cam.height);
    if (!a.pixels && amodal.empty()) continue;  // outside the view
    // Vertices behind the camera project anywhere: the object is cut by the view.
    const bool truncated = a.behind || whole.x0 < 0 || whole.y0 < 0 || whole.x1 > cam.width || whole.y1 > cam.height;
    out.push_back({{"id", id},
                   {"box", data::box_to_json(a.pixels ? a.box : data::Box{})},
                   {"amodal_box", data::box_to_json(amodal)},
                   {"pixels", a.pixels},
                   {"truncated", truncated}});
  }
  return out;
}

}  // namespace

void TruthWriter::set_objects(const SceneModel& model, json objects) {
  model_ = &model;
  objects_ = std::move(objects);
}

json material_table() {
  json t = json::array();
  for (int m = 0; m < kMaterialCount; ++m) t.push_back({{"id", m}, {"name", material_name(m)}});
  return t;
}

void TruthWriter::add(const PathView& v, int split_index, const ViewRender& r) {
  const int w = r.depth.cols, h = r.depth.rows;
  width_ = w, height_ = h;
  const std::string depth = file_name(v.index, "depth.npy"), normal = file_name(v.index, "normal.npy"),
                    material = file_name(v.index, "material.png");
  const auto H = static_cast<std::size_t>(h), W = static_cast<std::size_t>(w);
  CV_Assert(r.depth.isContinuous() && r.normal.isContinuous());
  data::write_npy<float>(out_.path(depth), {H, W}, r.depth.ptr<float>());
  data::write_npy<float>(out_.path(normal), {H, W, 3}, r.normal.ptr<float>());
  if (!cv::imwrite(out_.path(material).string(), r.material)) throw data::DataError("truth: cannot write " + material);
  json files = {{"depth", depth}, {"normal", normal}, {"material", material}};
  json view = {{"name", v.camera.name},
               {"split", v.heldout ? "heldout" : "train"},
               {"index", v.index},
               {"split_index", split_index},
               {"camera", data::camera_to_json(v.camera)}};
  if (model_) {
    const std::string instance = file_name(v.index, "instance.png");
    if (r.instance.empty() || !cv::imwrite(out_.path(instance).string(), r.instance))
      throw data::DataError("truth: cannot write " + instance);
    files["instance"] = instance;
    view["objects"] = view_objects(*model_, v.camera, r.instance);
  }
  view["files"] = files;
  views_.push_back(std::move(view));
}

void TruthWriter::add_written(json view, int width, int height) {
  width_ = width, height_ = height;
  views_.push_back(std::move(view));
}

void TruthWriter::finish(const std::string& units) {
  json index = {{"ibrflow_depth", 1},
                {"count", views_.size()},
                {"width", width_},
                {"height", height_},
                {"units", units},
                {"depth", "camera-space Z in scene units, float32 [H, W]; 0 = no surface"},
                {"normal_frame", "world"},
                {"normal", "unit normal turned towards the camera, float32 [H, W, 3] (x, y, z); 0 = no surface"},
                {"materials", material_table()},
                {"views", views_}};
  if (model_) {
    index["objects"] = objects_;
    out_.meta()["objects"] = objects_.size();
  }
  out_.write_json("depth.json", index);
  out_.meta()["count"] = views_.size();
  out_.meta()["width"] = width_;
  out_.meta()["height"] = height_;
}

}  // namespace ibrflow::scene_synthetic
