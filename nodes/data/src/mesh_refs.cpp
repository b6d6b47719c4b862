#include "ibrflow/data/mesh_refs.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/json_io.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace ibrflow::data {
namespace {

namespace fs = std::filesystem;

// A mesh naming more is not a mesh anyone made by hand; stop listing.
constexpr std::size_t kMaxReferences = 10000;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// Calls f(line) for each line of a regular file; nothing for anything else.
template <class F>
void for_each_line(const fs::path& file, F&& f) {
  if (!regular_file_problem(file).empty()) return;
  std::ifstream in(file, std::ios::binary);
  for (std::string line; std::getline(in, line);) f(line);
}

// MTL statements that name a file: the name is the last word, after options
// such as "-s 1 1 1"; names with spaces are taken whole when they exist.
bool is_map_statement(const std::string& kw) {
  return kw.rfind("map_", 0) == 0 || kw == "bump" || kw == "disp" || kw == "decal" || kw == "refl" || kw == "norm";
}

fs::path name_on_line(const fs::path& dir, const std::string& rest) {
  const fs::path whole = dir / rest;
  std::error_code ec;
  if (fs::exists(whole, ec)) return whole;
  const auto sp = rest.find_last_of(" \t");
  return dir / (sp == std::string::npos ? rest : rest.substr(sp + 1));
}

void mtl_refs(const fs::path& mtl, std::vector<fs::path>& out) {
  const fs::path dir = mtl.parent_path();
  for_each_line(mtl, [&](const std::string& raw) {
    const std::string line = trim(raw);
    std::istringstream ws(line);
    std::string kw;
    ws >> kw;
    if (!is_map_statement(lower(kw))) return;
    const std::string rest = trim(line.substr(kw.size()));
    if (!rest.empty() && out.size() < kMaxReferences) out.push_back(name_on_line(dir, rest));
  });
}

void obj_refs(const fs::path& obj, std::vector<fs::path>& out) {
  const fs::path dir = obj.parent_path();
  std::vector<fs::path> libs;
  for_each_line(obj, [&](const std::string& raw) {
    // Only lines starting "mtllib": the vertex lines of a big OBJ cost one compare each.
    if (raw.rfind("mtllib", 0) != 0 || raw.size() < 7 || !std::isspace(static_cast<unsigned char>(raw[6]))) return;
    const std::string rest = trim(raw.substr(6));
    std::error_code ec;
    if (fs::exists(dir / rest, ec)) {
      libs.push_back(dir / rest);
      return;
    }
    std::istringstream ws(rest);
    for (std::string name; ws >> name;) libs.push_back(dir / name);
  });
  for (const auto& lib : libs) {
    if (out.size() >= kMaxReferences) break;
    out.push_back(lib);
    mtl_refs(lib, out);
  }
}

// glTF uris are percent-encoded.
std::string uri_decode(const std::string& u) {
  std::string s;
  for (std::size_t i = 0; i < u.size(); ++i) {
    if (u[i] == '%' && i + 2 < u.size() && std::isxdigit(static_cast<unsigned char>(u[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(u[i + 2]))) {
      s += static_cast<char>(std::stoi(u.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      s += u[i];
    }
  }
  return s;
}

void gltf_refs(const fs::path& gltf, std::vector<fs::path>& out) {
  json j;
  try {
    j = read_json_file(gltf, {}, std::uintmax_t(256) << 20);
  } catch (const std::exception&) {
    return;
  }
  for (const char* list : {"buffers", "images"}) {
    if (!j.contains(list) || !j[list].is_array()) continue;
    for (const auto& e : j[list]) {
      if (!e.is_object() || !e.contains("uri") || !e["uri"].is_string()) continue;
      const std::string uri = e["uri"].get<std::string>();
      if (uri.rfind("data:", 0) == 0 || uri.find("://") != std::string::npos) continue;
      if (out.size() < kMaxReferences) out.push_back(gltf.parent_path() / uri_decode(uri));
    }
  }
}

}  // namespace

std::vector<fs::path> mesh_references(const fs::path& mesh) {
  std::vector<fs::path> all;
  const std::string ext = lower(mesh.extension().string());
  if (ext == ".obj")
    obj_refs(mesh, all);
  else if (ext == ".gltf")
    gltf_refs(mesh, all);
  std::vector<fs::path> out;
  std::set<fs::path> seen;
  for (auto& p : all)
    if (seen.insert(p.lexically_normal()).second) out.push_back(p.lexically_normal());
  return out;
}

}  // namespace ibrflow::data
