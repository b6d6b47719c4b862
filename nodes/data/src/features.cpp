#include "ibrflow/data/features.h"

#include "artifact_json.h"
#include "ibrflow/data/npy.h"

#include <algorithm>
#include <cctype>
#include <cstring>

namespace ibrflow::data {
namespace {

constexpr const char* kIndex = "features.json";

bool plain_word(const std::string& s) {
  return !s.empty() && s.size() <= 32 &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalnum(c) || c == '_'; });
}

}  // namespace

Camera camera_at_size(const Camera& c, int width, int height) {
  Camera o = c;
  const double sx = static_cast<double>(width) / c.width, sy = static_cast<double>(height) / c.height;
  o.width = width, o.height = height;
  o.fx *= sx, o.cx *= sx, o.fy *= sy, o.cy *= sy;
  return o;
}

void write_features(ArtifactWriter& out, const FeatureSet& f) {
  if (!plain_word(f.kind)) throw DataError("features: kind '" + f.kind + "' is not a plain word (letters, digits, _)");
  if (f.channels < 1 || f.channels > CV_CN_MAX)
    throw DataError("features: " + std::to_string(f.channels) + " channels (1 to " + std::to_string(CV_CN_MAX) + ")");
  json views = json::array();
  for (std::size_t i = 0; i < f.views.size(); ++i) {
    const FeatureView& v = f.views[i];
    if (v.map.type() != CV_32FC(f.channels) || v.map.cols != v.camera.width || v.map.rows != v.camera.height ||
        !v.map.isContinuous())
      throw DataError("features: the map of view '" + v.name + "' is not continuous float32 with " +
                      std::to_string(f.channels) + " channels at its camera's " + std::to_string(v.camera.width) + "x" +
                      std::to_string(v.camera.height));
    const std::string file = detail::view_file(i, (f.kind + ".npy").c_str());
    write_npy<float>(out.path(file),
                     {static_cast<std::size_t>(v.map.rows), static_cast<std::size_t>(v.map.cols),
                      static_cast<std::size_t>(f.channels)},
                     v.map.ptr<float>());
    views.push_back({{"name", v.name}, {"camera", camera_to_json(v.camera)}, {"file", file}});
  }
  out.write_json(
      kIndex,
      {{"ibrflow_features", 1}, {"kind", f.kind}, {"channels", f.channels}, {"options", f.options}, {"views", views}});
}

FeatureSet read_features(const Artifact& a) {
  detail::expect_type(a, DataType::Features);
  const std::string where = detail::describe(a.dir()) + ": " + kIndex;
  const json j = detail::read_json(a, kIndex);
  if (!j.is_object() || j.value("ibrflow_features", 0) != 1) throw DataError(where + ": no 'ibrflow_features': 1");
  FeatureSet f;
  f.kind = detail::string_field(j, "kind", where);
  if (!plain_word(f.kind)) throw DataError(where + ": kind '" + f.kind + "' is not a plain word");
  f.channels = detail::int_field(j, "channels", 1, CV_CN_MAX, where);
  f.options = j.contains("options") && j["options"].is_object() ? j["options"] : json::object();
  const json& views = detail::index_views(j, where);
  for (std::size_t i = 0; i < views.size(); ++i) {
    const std::string at = where + ", view " + std::to_string(i);
    FeatureView v;
    v.name = detail::string_field(views[i], "name", at);
    v.camera = camera_from_json(detail::field(views[i], "camera", at), at);
    const std::string file = detail::string_field(views[i], "file", at);
    const NpyArray n = detail::read_listed_npy(a, file);
    const std::vector<std::size_t> shape = {static_cast<std::size_t>(v.camera.height),
                                            static_cast<std::size_t>(v.camera.width),
                                            static_cast<std::size_t>(f.channels)};
    v.map = cv::Mat(v.camera.height, v.camera.width, CV_32FC(f.channels));
    if (n.dtype != "<f4" || n.shape != shape || n.bytes.size() != v.map.total() * v.map.elemSize())
      throw DataError(at + ": " + file + " is not float32 [" + std::to_string(shape[0]) + ", " +
                      std::to_string(shape[1]) + ", " + std::to_string(shape[2]) + "] as its camera and channels say");
    std::memcpy(v.map.data, n.bytes.data(), n.bytes.size());
    f.views.push_back(std::move(v));
  }
  return f;
}

}  // namespace ibrflow::data
