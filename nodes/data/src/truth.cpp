#include "ibrflow/data/truth.h"

#include "artifact_json.h"
#include "ibrflow/data/npy.h"

#include <opencv2/imgcodecs.hpp>

#include <cstring>

namespace ibrflow::data {
namespace {

constexpr const char* kIndex = "depth.json";

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// `at` names the artifact and view; every error adds the file.
void expect_listed(const Artifact& a, const std::string& rel, const std::string& at) {
  if (!a.has_file(rel)) throw DataError(at + ": missing file '" + rel + "'");
}

cv::Mat read_float_map(const Artifact& a, const std::string& rel, int channels, const Camera& cam,
                       const std::string& at) {
  expect_listed(a, rel, at);
  NpyArray n;
  try {
    n = read_npy(a.dir() / rel);
  } catch (const DataError& e) {
    throw DataError(at + ": " + e.what());
  }
  const auto H = static_cast<std::size_t>(cam.height), W = static_cast<std::size_t>(cam.width);
  const std::vector<std::size_t> shape =
      channels == 1 ? std::vector<std::size_t>{H, W} : std::vector<std::size_t>{H, W, std::size_t(channels)};
  cv::Mat m(cam.height, cam.width, CV_32FC(channels));
  // The byte count is checked too: memcpy must not trust the header alone.
  if (n.dtype != "<f4" || n.shape != shape || n.bytes.size() != m.total() * m.elemSize())
    throw DataError(at + ": " + rel + " is not float32 [" + std::to_string(H) + ", " + std::to_string(W) +
                    (channels > 1 ? ", " + std::to_string(channels) : "") + "] as the camera's " +
                    size_text(cam.width, cam.height) + " requires");
  std::memcpy(m.data, n.bytes.data(), n.bytes.size());
  return m;
}

cv::Mat read_id_map(const Artifact& a, const std::string& rel, const Camera& cam, const std::string& at, int type) {
  expect_listed(a, rel, at);
  cv::Mat m = cv::imread((a.dir() / rel).string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw DataError(at + ": " + rel + " is not a readable image");
  if (m.type() != type || m.cols != cam.width || m.rows != cam.height)
    throw DataError(at + ": " + rel + " is " + size_text(m.cols, m.rows) + " with " + std::to_string(m.channels()) +
                    " channel(s) of " + std::to_string(m.elemSize1() * 8) + " bits, not the " +
                    (type == CV_8U ? "8" : "16") + "-bit one-channel " + size_text(cam.width, cam.height) +
                    " of the camera");
  return m;
}

MaterialTable read_materials(const json& list, const std::string& where) {
  MaterialTable t;
  for (const auto& m : list)
    if (!t.emplace(m.at("id").get<int>(), m.at("name").get<std::string>()).second)
      throw DataError(where + ": depth.json lists material id " + m.at("id").dump() + " twice");
  return t;
}

TruthView read_view(const Artifact& a, const json& v, TruthParts parts, const std::string& where) {
  TruthView t;
  t.name = v.at("name").get<std::string>();
  const std::string at = where + ": view '" + t.name + "'";
  t.split = v.at("split").get<std::string>();
  t.index = v.at("index").get<int>();
  t.split_index = v.at("split_index").get<int>();
  t.camera = camera_from_json(v.at("camera"), at);
  const json& f = v.at("files");
  if (parts.depth) t.depth = read_float_map(a, f.at("depth").get<std::string>(), 1, t.camera, at);
  if (parts.normal) t.normal = read_float_map(a, f.at("normal").get<std::string>(), 3, t.camera, at);
  if (parts.material) t.material = read_id_map(a, f.at("material").get<std::string>(), t.camera, at, CV_8U);
  if (parts.instance && f.contains("instance"))
    t.instance = read_id_map(a, f.at("instance").get<std::string>(), t.camera, at, CV_16U);
  return t;
}

}  // namespace

Truth read_truth(const Artifact& a, TruthParts parts) {
  const std::string where = "truth '" + a.dir().string() + "'";
  const json j = detail::read_json(a, kIndex);
  Truth out;
  try {
    if (!j.is_object() || j.value("ibrflow_depth", 0) != 1)
      throw DataError(where + ": depth.json has no 'ibrflow_depth': 1");
    out.materials = read_materials(j.at("materials"), where);
  } catch (const json::exception& e) {
    throw DataError(where + ": malformed depth.json: " + e.what());
  }
  const json* views = j.contains("views") ? &j["views"] : nullptr;
  if (!views || !views->is_array()) throw DataError(where + ": malformed depth.json: no 'views' array");
  for (std::size_t i = 0; i < views->size(); ++i) {
    try {
      out.views.push_back(read_view(a, (*views)[i], parts, where));
    } catch (const json::exception& e) {
      throw DataError(where + ": malformed depth.json, view " + std::to_string(i) + ": " + e.what());
    }
  }
  return out;
}

}  // namespace ibrflow::data
