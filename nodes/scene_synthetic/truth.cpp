#include "ibrflow/scene_synthetic/truth.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/npy.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>

namespace ibrflow::scene_synthetic {
namespace {

std::string file_name(int index, const char* what) {
  char b[48];
  std::snprintf(b, sizeof b, "%04d.%s", index, what);
  return b;
}

}  // namespace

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
  views_.push_back({{"name", v.camera.name},
                    {"split", v.heldout ? "heldout" : "train"},
                    {"index", v.index},
                    {"split_index", split_index},
                    {"files", {{"depth", depth}, {"normal", normal}, {"material", material}}},
                    {"camera", data::camera_to_json(v.camera)}});
}

void TruthWriter::finish(const std::string& units) {
  out_.write_json("depth.json",
                  {{"ibrflow_depth", 1},
                   {"count", views_.size()},
                   {"width", width_},
                   {"height", height_},
                   {"units", units},
                   {"depth", "camera-space Z in scene units, float32 [H, W]; 0 = no surface"},
                   {"normal_frame", "world"},
                   {"normal", "unit normal turned towards the camera, float32 [H, W, 3] (x, y, z); 0 = no surface"},
                   {"materials", material_table()},
                   {"views", views_}});
  out_.meta()["count"] = views_.size();
  out_.meta()["width"] = width_;
  out_.meta()["height"] = height_;
}

}  // namespace ibrflow::scene_synthetic
