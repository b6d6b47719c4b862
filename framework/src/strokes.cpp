#include "ibrflow/strokes.h"

#include "ibrflow/fsutil.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow {

const std::vector<Stroke>& StrokeFile::of(const std::string& view) const {
  static const std::vector<Stroke> none;
  const auto it = views.find(view);
  return it == views.end() ? none : it->second;
}

std::size_t StrokeFile::count() const {
  std::size_t n = 0;
  for (const auto& [name, strokes] : views) n += strokes.size();
  return n;
}

StrokeFile parse_strokes(const json& j, const std::string& where, const std::vector<std::string>& labels) {
  if (!j.is_object() || !j.contains("views") || !j["views"].is_object())
    throw std::invalid_argument(where + ": no object 'views'");
  StrokeFile f;
  for (const auto& [key, value] : j.items())
    if (key != "views") f.other[key] = value;
  for (const auto& [view, list] : j["views"].items()) {
    if (!list.is_array()) throw std::invalid_argument(where + ": views." + view + " is not a list of strokes");
    std::vector<Stroke>& out = f.views[view];
    for (std::size_t k = 0; k < list.size(); ++k) {
      const json& s = list[k];
      const std::string at = where + ": views." + view + "[" + std::to_string(k) + "]";
      Stroke st;
      st.label = s.is_object() && s.contains("label") && s["label"].is_string() ? s["label"].get<std::string>() : "";
      if (st.label.empty() || (!labels.empty() && std::find(labels.begin(), labels.end(), st.label) == labels.end())) {
        std::string want;
        for (const auto& l : labels) want += (want.empty() ? "'" : " or '") + l + "'";
        throw std::invalid_argument(at + ".label is not " + (want.empty() ? "a name" : want));
      }
      if (!s.contains("points") || !s["points"].is_array() || s["points"].empty())
        throw std::invalid_argument(at + ".points is not a list of [x, y]");
      for (const json& p : s["points"]) {
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
            !std::isfinite(p[0].get<double>()) || !std::isfinite(p[1].get<double>()))
          throw std::invalid_argument(at + ".points has an entry that is not [x, y]");
        st.points.push_back({p[0].get<double>(), p[1].get<double>()});
      }
      out.push_back(std::move(st));
    }
  }
  return f;
}

json to_json(const StrokeFile& f) {
  json j = f.other.is_object() ? f.other : json::object();
  json views = json::object();
  for (const auto& [view, strokes] : f.views) {
    if (strokes.empty()) continue;
    json list = json::array();
    for (const auto& s : strokes) {
      json pts = json::array();
      for (const auto& p : s.points) pts.push_back({p[0], p[1]});
      list.push_back({{"label", s.label}, {"points", std::move(pts)}});
    }
    views[view] = std::move(list);
  }
  j["views"] = std::move(views);
  return j;
}

StrokeFile read_strokes(const std::filesystem::path& file, const std::vector<std::string>& labels) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return {};
  json j;
  try {
    j = json::parse(read_file(file));
  } catch (const json::exception& e) {
    throw std::invalid_argument(file.string() + " is not JSON: " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::invalid_argument(e.what());
  }
  return parse_strokes(j, file.string(), labels);
}

void write_strokes(const std::filesystem::path& file, const StrokeFile& f) {
  write_file_atomic(file, to_json(f).dump(2) + "\n");
}

}  // namespace ibrflow
