// Format detection and the import entry point.
#include "ibrflow/scene_import/import.h"

#include "ibrflow/fsutil.h"
#include "raw.h"
#include "util.h"

#include <array>

namespace ibrflow::scene_import {

using namespace detail;

namespace {

constexpr std::array<std::pair<Format, std::string_view>, 5> kNames{{
    {Format::Auto, "auto"},
    {Format::ColmapText, "colmap-text"},
    {Format::ColmapBinary, "colmap-bin"},
    {Format::Bundler, "bundler"},
    {Format::Nerf, "nerf"},
}};

struct Found {
  Format format = Format::Auto;
  fs::path target;      // COLMAP: the model folder; Bundler: bundle.out; NeRF: the json
  fs::path decided_by;  // the file that decided
  std::vector<std::string> warnings;
};

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool wants(Format want, Format f) { return want == Format::Auto || want == f; }

// Every format this folder holds, in order of preference. `odd` collects
// candidates that exist but are not regular files, for the message when
// nothing is found.
std::vector<Found> found_in(const fs::path& dir, Format want, std::vector<std::string>* odd = nullptr) {
  std::vector<Found> r;
  auto add = [&](Format f, const fs::path& target, const fs::path& file) {
    if (!wants(want, f)) return;
    std::error_code ec;
    if (is_file(file))
      r.push_back({f, target, file, {}});
    else if (odd && fs::exists(file, ec))
      odd->push_back("'" + printable(file.string()) + "' is " + kind_of(file) + ", not a regular file");
  };
  add(Format::ColmapBinary, dir, dir / "cameras.bin");
  add(Format::ColmapText, dir, dir / "cameras.txt");
  add(Format::Bundler, dir / "bundle.out", dir / "bundle.out");
  add(Format::Nerf, dir / "transforms.json", dir / "transforms.json");
  if (r.empty() || r.back().format != Format::Nerf)
    add(Format::Nerf, dir / "transforms_train.json", dir / "transforms_train.json");
  return r;
}

Format implied_by_file(const fs::path& f) {
  const std::string name = f.filename().string(), ext = f.extension().string();
  if (name == "cameras.bin" || name == "images.bin" || name == "points3D.bin") return Format::ColmapBinary;
  if (name == "cameras.txt" || name == "images.txt" || name == "points3D.txt") return Format::ColmapText;
  if (ext == ".out" || name == "list.txt") return Format::Bundler;
  if (ext == ".json") return Format::Nerf;
  return Format::Auto;
}

Found locate(const fs::path& path, Format want) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) {
    const Format f = implied_by_file(path);
    if (f == Format::Auto)
      throw DataError("'" + path.string() +
                      "': not a file of a supported scene format (COLMAP cameras/images/points3D "
                      ".bin/.txt, Bundler bundle.out or list.txt, NeRF transforms.json)");
    if (want != Format::Auto && want != f)
      throw DataError("'" + path.string() + "' is a " + std::string(to_string(f)) + " file, but format " +
                      std::string(to_string(want)) + " was asked for");
    if (f == Format::ColmapBinary || f == Format::ColmapText) return {f, path.parent_path(), path, {}};
    if (f == Format::Nerf) return {f, path, path, {}};
    if (path.extension() == ".out") return {f, path, path, {}};
    for (const auto& d : {path.parent_path(), path.parent_path() / "bundle"})
      if (is_file(d / "bundle.out")) return {f, d / "bundle.out", path, {}};
    throw DataError("'" + path.string() + "': no bundle.out beside it or in bundle/");
  }
  if (!fs::is_directory(path, ec)) {
    if (!fs::exists(path, ec)) throw DataError("'" + printable(path.string()) + "': no such file or folder");
    throw DataError("'" + printable(path.string()) + "' is " + kind_of(path) +
                    ": give a scene folder or one of its files (a regular file)");
  }
  std::vector<std::string> odd;
  for (const fs::path& d : {path, path / "sparse" / "0", path / "sparse", path / "bundle"}) {
    auto all = found_in(d, want, &odd);
    if (all.empty()) continue;
    Found f = all.front();
    for (std::size_t i = 1; i < all.size(); ++i)
      f.warnings.push_back("also found " + all[i].decided_by.string() + " (" + std::string(to_string(all[i].format)) +
                           "); read " + f.decided_by.filename().string() + " (force another with the format option)");
    return f;
  }
  const std::string what =
      want == Format::Auto ? std::string("supported scene") : std::string(to_string(want)) + " scene";
  std::string also;
  for (const auto& o : odd) also += "; " + o;
  throw DataError("no " + what + " in '" + printable(path.string()) +
                  "': looked for cameras.bin/cameras.txt (in ., sparse/0, sparse), bundle.out (in ., bundle) "
                  "and transforms.json / transforms_train.json" +
                  also);
}

std::string relative_name(const fs::path& file, const fs::path& path) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return file.filename().string();
  const fs::path r = fs::relative(file, path, ec);
  return ec || r.empty() ? file.filename().string() : r.generic_string();
}

// The last folders of the path, for reports: never an absolute path.
std::string source_name(const fs::path& path) {
  std::error_code ec;
  fs::path p = fs::absolute(path, ec).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  const fs::path last = p.filename(), before = p.parent_path().filename();
  return before.empty() ? last.generic_string() : (before / last).generic_string();
}

}  // namespace

std::string_view to_string(Format f) {
  for (const auto& [k, n] : kNames)
    if (k == f) return n;
  return "auto";
}

std::optional<Format> format_from_string(std::string_view s) {
  for (const auto& [k, n] : kNames)
    if (n == s) return k;
  return std::nullopt;
}

std::vector<std::pair<std::string, Format>> format_names() {
  std::vector<std::pair<std::string, Format>> out;
  for (const auto& [k, n] : kNames) out.emplace_back(n, k);
  return out;
}

Format detect_format(const fs::path& path, std::string* decided_by) {
  const Found f = locate(path, Format::Auto);
  if (decided_by) *decided_by = relative_name(f.decided_by, path);
  return f.format;
}

Imported import_scene(const fs::path& path, const ImportOptions& opt) {
  const Found f = locate(path, opt.format);
  RawScene raw;
  switch (f.format) {
    case Format::ColmapBinary:
    case Format::ColmapText:
      raw = read_colmap(f.target, f.format == Format::ColmapBinary, opt);
      break;
    case Format::Bundler:
      raw = read_bundler_scene(f.target, opt);
      break;
    case Format::Nerf:
      raw = read_nerf(f.target, opt);
      break;
    case Format::Auto:
      throw DataError("internal: no format located");
  }
  raw.detected_from = relative_name(f.decided_by, path);
  raw.source = source_name(path);
  raw.warnings.insert(raw.warnings.begin(), f.warnings.begin(), f.warnings.end());
  return finish(std::move(raw), opt);
}

}  // namespace ibrflow::scene_import
