#include "ibrflow/synthetic/truth.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/npy.h"
#include "ibrflow/fsutil.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstring>

namespace ibrflow::synthetic {
namespace {

std::string file_name(int index, const char* what) {
  char b[48];
  std::snprintf(b, sizeof b, "%04d.%s", index, what);
  return b;
}

cv::Mat npy_mat(const data::NpyArray& a, int channels, int w, int h, const std::string& where) {
  const bool shape_ok = channels == 1 ? a.shape == std::vector<std::size_t>{std::size_t(h), std::size_t(w)}
                                      : a.shape == std::vector<std::size_t>{std::size_t(h), std::size_t(w), std::size_t(channels)};
  if (a.dtype != "<f4" || !shape_ok)
    throw data::DataError(where + ": expected float32 [" + std::to_string(h) + ", " + std::to_string(w) +
                          (channels > 1 ? ", " + std::to_string(channels) : "") + "]");
  cv::Mat m(h, w, CV_32FC(channels));
  std::memcpy(m.data, a.bytes.data(), a.bytes.size());
  return m;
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
  if (!cv::imwrite(out_.path(material).string(), r.material))
    throw data::DataError("truth: cannot write " + material);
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

std::vector<TruthView> read_truth(const Artifact& a) {
  const std::string where = "truth '" + a.dir().string() + "'";
  std::vector<TruthView> out;
  try {
    const json j = json::parse(read_file(a.file("depth.json")));
    if (j.value("ibrflow_depth", 0) != 1) throw data::DataError(where + ": depth.json has no 'ibrflow_depth': 1");
    for (const auto& v : j.at("views")) {
      TruthView t;
      t.name = v.at("name").get<std::string>();
      t.split = v.at("split").get<std::string>();
      t.index = v.at("index").get<int>();
      t.split_index = v.at("split_index").get<int>();
      t.camera = data::camera_from_json(v.at("camera"), where);
      const auto& f = v.at("files");
      const int w = t.camera.width, h = t.camera.height;
      const std::string d = f.at("depth").get<std::string>(), n = f.at("normal").get<std::string>(),
                        m = f.at("material").get<std::string>();
      t.depth = npy_mat(data::read_npy(a.file(d)), 1, w, h, where + ": " + d);
      t.normal = npy_mat(data::read_npy(a.file(n)), 3, w, h, where + ": " + n);
      t.material = cv::imread(a.file(m).string(), cv::IMREAD_UNCHANGED);
      if (t.material.type() != CV_8U || t.material.cols != w || t.material.rows != h)
        throw data::DataError(where + ": " + m + " is not an 8-bit " + std::to_string(w) + "x" + std::to_string(h) + " image");
      out.push_back(std::move(t));
    }
  } catch (const json::exception& e) {
    throw data::DataError(where + ": malformed depth.json: " + e.what());
  }
  return out;
}

}  // namespace ibrflow::synthetic
