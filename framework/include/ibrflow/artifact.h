// One port value on disk: a folder with manifest.json and standard files.
//
// manifest.json:
//   {"ibrflow_artifact": 1, "type": "<data type id>",
//    "files": {"<relative path>": {"bytes": N, "sha256": "<hex>"}, ...},
//    "meta": { ...type-specific small data... }}
// A reader trusts an artifact only after verify(): every listed file exists
// with its size and hash, so a partial or corrupted entry is never used.
#pragma once

#include "ibrflow/data_types.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <optional>
#include <string>

namespace ibrflow {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

inline constexpr int kArtifactSchema = 1;

class Artifact {
 public:
  // Loads dir/manifest.json; throws std::runtime_error naming the file on error.
  static Artifact open(const fs::path& dir);

  DataType type() const { return type_; }
  const fs::path& dir() const { return dir_; }
  const json& meta() const { return meta_; }
  // Absolute path of a listed file; throws if the manifest does not list it.
  fs::path file(const std::string& rel) const;
  bool has_file(const std::string& rel) const { return files_.count(rel) != 0; }
  const std::map<std::string, std::pair<std::uintmax_t, std::string>>& files() const { return files_; }
  // Digest of the manifest: identifies the content.
  const std::string& digest() const { return digest_; }

  // Empty when every file matches its size and hash, else what is wrong.
  std::optional<std::string> verify() const;

 private:
  fs::path dir_;
  DataType type_ = DataType::Value;
  json meta_;
  std::map<std::string, std::pair<std::uintmax_t, std::string>> files_;  // rel -> (bytes, sha)
  std::string digest_;
};

class ArtifactWriter {
 public:
  ArtifactWriter(fs::path dir, DataType type);

  DataType type() const { return type_; }
  const fs::path& dir() const { return dir_; }
  // The path to write `rel` to (parent folders created); listed on finish().
  fs::path path(const std::string& rel);
  // Convenience for small files.
  void write_text(const std::string& rel, const std::string& text);
  void write_json(const std::string& rel, const json& j);
  json& meta() { return meta_; }
  // Puts `from`'s file `from_rel` at `rel` as a hard link (a copy across
  // file systems), so a merge of chunks moves no bytes. finish() then takes
  // its size and hash from `from`'s manifest instead of reading it again,
  // unless the file changed after the link (its inode, size or ctime).
  // `from` must be verified, as every cached input is.
  void link(const std::string& rel, const Artifact& from, const std::string& from_rel);
  // Hashes every file under dir and writes manifest.json atomically.
  Artifact finish();
  bool finished() const { return finished_; }
  // Each file's file_stamp() as it was when finish() hashed it: a file
  // that still has it holds the bytes the manifest lists.
  const std::map<std::string, std::string>& hashed_stamps() const { return hashed_; }

 private:
  fs::path dir_;
  DataType type_;
  json meta_ = json::object();
  bool finished_ = false;
  struct Linked {
    std::string stat;  // of the file right after it was linked
    std::uintmax_t bytes = 0;
    std::string sha256;
  };
  std::map<std::string, Linked> linked_;
  std::map<std::string, std::string> hashed_;
};

}  // namespace ibrflow
