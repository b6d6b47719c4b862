#include "ibrflow/data/view_merge.h"

#include "artifact_json.h"
#include "ibrflow/data/image_set.h"

#include <cctype>
#include <filesystem>

namespace ibrflow::data {
namespace {

// "0012.samples.npy" -> 12 and ".samples.npy"; -1 when not per view.
int view_of(const std::string& name, std::string* rest) {
  if (name.size() < 6 || name[4] != '.') return -1;
  for (int i = 0; i < 4; ++i)
    if (!std::isdigit(static_cast<unsigned char>(name[static_cast<std::size_t>(i)]))) return -1;
  *rest = name.substr(4);
  return std::stoi(name.substr(0, 4));
}

std::string renumbered(const std::string& name, int offset) {
  std::string rest;
  const int v = view_of(name, &rest);
  char b[16];
  std::snprintf(b, sizeof b, "%04d", v + offset);
  return b + rest;
}

json without_fractions(const json& v) {
  if (!v.is_object()) return v;
  json o = json::object();
  for (const auto& [k, e] : v.items())
    if (!e.is_number_float()) o[k] = without_fractions(e);
  return o;
}

void merge_meta(json& out, const json& m, const std::string& where, bool first) {
  for (const auto& [k, v] : m.items()) {
    if (k == "producer") continue;
    if (first) {
      if (!v.is_number_float()) out[k] = without_fractions(v);
      continue;
    }
    if (v.is_number_float()) continue;
    if (!out.contains(k)) throw DataError(where + ": meta '" + k + "' is missing from the first chunk");
    json& o = out[k];
    if (v.is_number_integer() && o.is_number_integer()) {
      o = o.get<long long>() + v.get<long long>();
    } else if (v.is_array() && o.is_array()) {
      for (const json& e : v) o.push_back(e);
    } else if (v.is_object() && o.is_object()) {
      merge_meta(o, v, where + ": meta '" + k + "'", false);
    } else if (v != o) {
      throw DataError(where + ": meta '" + k + "' is " + v.dump() + " here but " + o.dump() + " in the first chunk");
    }
  }
}

}  // namespace

void merge_view_sets(ArtifactWriter& out, const std::vector<const Artifact*>& chunks, const std::string& index_file) {
  json views = json::array(), top = json::object(), meta = json::object();
  int offset = 0;
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    const Artifact& a = *chunks[c];
    const std::string where = detail::describe(a.dir()) + " (chunk " + std::to_string(c) + ")";
    if (a.type() != out.type())
      throw DataError(where + " is " + std::string(to_string(a.type())) + ", not " +
                      std::string(to_string(out.type())));
    const json index = detail::read_json(a, index_file);
    const json& entries = detail::index_views(index, where + ": file '" + index_file + "'");
    for (const auto& [k, v] : index.items())
      if (k != "views" && c == 0) top[k] = v;
    for (const auto& [rel, info] : a.files()) {
      (void)info;
      if (rel == index_file) continue;
      std::string rest;
      const int v = view_of(rel, &rest);
      if (v < 0) {
        if (c == 0) out.link(rel, a, rel);
        continue;
      }
      if (v >= static_cast<int>(entries.size()))
        throw DataError(where + ": file '" + rel + "' is of view " + std::to_string(v) + ", but the index lists " +
                        std::to_string(entries.size()));
      out.link(renumbered(rel, offset), a, rel);
    }
    for (json e : entries) {
      for (auto& [k, v] : e.items()) {
        std::string rest;
        if (v.is_string() && view_of(v.get<std::string>(), &rest) >= 0 && a.has_file(v.get<std::string>()))
          v = renumbered(v.get<std::string>(), offset);
      }
      views.push_back(std::move(e));
    }
    merge_meta(meta, a.meta(), where, c == 0);
    offset += static_cast<int>(entries.size());
  }
  top["views"] = views;
  out.write_json(index_file, top);
  for (const auto& [k, v] : meta.items()) out.meta()[k] = v;
}

void merge_view_sets(ArtifactWriter& out, const std::vector<std::map<std::string, Artifact>>& chunks,
                     const std::string& port, const std::string& index_file) {
  std::vector<const Artifact*> parts;
  for (const auto& c : chunks) parts.push_back(&c.at(port));
  merge_view_sets(out, parts, index_file);
}

}  // namespace ibrflow::data
