#include "ibrflow/artifact.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/hash.h"

#include <stdexcept>

namespace ibrflow {

Artifact Artifact::open(const fs::path& dir) {
  const fs::path mf = dir / "manifest.json";
  json j;
  try {
    j = json::parse(read_file(mf));
  } catch (const json::exception& e) {
    throw std::runtime_error("'" + mf.string() + "': " + e.what());
  }
  Artifact a;
  a.dir_ = dir;
  if (!j.is_object() || j.value("ibrflow_artifact", 0) != kArtifactSchema)
    throw std::runtime_error("'" + mf.string() + "' is not an ibrflow artifact manifest (schema " +
                             std::to_string(kArtifactSchema) + ")");
  const auto t = data_type_from_string(j.value("type", ""));
  if (!t) throw std::runtime_error("'" + mf.string() + "': unknown type " + j.value("type", "?"));
  a.type_ = *t;
  a.meta_ = j.value("meta", json::object());
  for (const auto& [rel, f] : j.at("files").items())
    a.files_[rel] = {f.at("bytes").get<std::uintmax_t>(), f.at("sha256").get<std::string>()};
  a.digest_ = sha256_hex(j.dump());
  return a;
}

fs::path Artifact::file(const std::string& rel) const {
  if (!has_file(rel)) throw std::runtime_error("artifact '" + dir_.string() + "' has no file '" + rel + "'");
  return dir_ / rel;
}

std::optional<std::string> Artifact::verify() const {
  for (const auto& [rel, f] : files_) {
    const fs::path p = dir_ / rel;
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    if (ec) return "missing file '" + p.string() + "'";
    if (size != f.first)
      return "file '" + p.string() + "' has " + std::to_string(size) + " bytes, manifest says " +
             std::to_string(f.first);
    if (sha256_file(p) != f.second) return "file '" + p.string() + "' does not match its checksum";
  }
  return std::nullopt;
}

ArtifactWriter::ArtifactWriter(fs::path dir, DataType type) : dir_(std::move(dir)), type_(type) {
  fs::create_directories(dir_);
}

fs::path ArtifactWriter::path(const std::string& rel) {
  if (rel.empty() || rel == "manifest.json" || fs::path(rel).is_absolute() || rel.find("..") != std::string::npos)
    throw std::invalid_argument("bad artifact file name '" + rel + "'");
  const fs::path p = dir_ / rel;
  fs::create_directories(p.parent_path());
  return p;
}

void ArtifactWriter::write_text(const std::string& rel, const std::string& text) {
  write_file_atomic(path(rel), text, false);
}

void ArtifactWriter::link(const std::string& rel, const Artifact& from, const std::string& from_rel) {
  const fs::path to = path(rel);
  link_or_copy_file(from.file(from_rel), to);
  const auto& [bytes, sha] = from.files().at(from_rel);
  linked_[fs::path(rel).lexically_normal().generic_string()] = {file_stamp(to), bytes, sha};
}

void ArtifactWriter::write_json(const std::string& rel, const json& j) { write_text(rel, j.dump(2) + "\n"); }

Artifact ArtifactWriter::finish() {
  json files = json::object();
  std::vector<fs::path> list;
  for (const auto& e : fs::recursive_directory_iterator(dir_))
    if (e.is_regular_file() && e.path().filename() != "manifest.json") list.push_back(fs::relative(e.path(), dir_));
  std::sort(list.begin(), list.end());
  for (const auto& rel : list) {
    const std::string name = rel.generic_string();
    // A linked file is its source's bytes, hashed when the source was
    // verified: 5.5 GB of a 1,000-view merge are not read again.
    const std::string before = file_stamp(dir_ / rel);
    const auto l = linked_.find(name);
    if (l != linked_.end() && !before.empty() && before == l->second.stat)
      files[name] = {{"bytes", l->second.bytes}, {"sha256", l->second.sha256}};
    else
      files[name] = {{"bytes", fs::file_size(dir_ / rel)}, {"sha256", sha256_file(dir_ / rel)}};
    hashed_[name] = before;
  }
  json m = {{"ibrflow_artifact", kArtifactSchema},
            {"type", std::string(to_string(type_))},
            {"files", files},
            {"meta", meta_}};
  write_file_atomic(dir_ / "manifest.json", m.dump(2) + "\n", false);
  finished_ = true;
  return Artifact::open(dir_);
}

}  // namespace ibrflow
