// `ibrflow scene info|topview`: a look at a scene without running a graph.
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/fsutil.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow/scene_import/nodes.h"
#include "ibrflow/scene_import/topview.h"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <iostream>
#include <optional>

namespace ibrflow::scene_import {

namespace {

constexpr const char* kUsage =
    "usage: ibrflow scene info PATH [--json] [--format F] [--images DIR]\n"
    "       ibrflow scene topview PATH OUT.png [--size N] [--format F] [--images DIR]\n"
    "  PATH      scene folder or file (COLMAP sparse text/binary, Bundler bundle.out, NeRF transforms.json)\n"
    "  --format  auto (default), colmap-text, colmap-bin, bundler, nerf\n"
    "  --images  image folder, if not the format's usual place\n"
    "  --json    one JSON object on stdout\n"
    "  --size    longer side of the picture in pixels (default 1024)\n"
    "exit codes: 0 done, 1 usage or unwritable output, 2 bad input\n";

struct Args {
  std::string sub;
  std::vector<std::string> positional;
  bool json = false;
  Format format = Format::Auto;
  fs::path images;
  int size = 1024;
};

struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

Args parse(const std::vector<std::string>& a) {
  Args r;
  r.sub = a.at(0);
  for (std::size_t i = 1; i < a.size(); ++i) {
    std::string w = a[i], value;
    const bool opt = w.rfind("--", 0) == 0;
    if (opt && w.find('=') != std::string::npos) {
      value = w.substr(w.find('=') + 1);
      w = w.substr(0, w.find('='));
    }
    auto take = [&]() -> std::string {
      if (!value.empty()) return value;
      if (i + 1 >= a.size()) throw Usage("option " + w + " needs a value");
      return a[++i];
    };
    if (w == "--json") {
      r.json = true;
    } else if (w == "--format") {
      const std::string f = take();
      const auto fmt = format_from_string(f);
      if (!fmt) throw Usage("unknown format '" + f + "' (auto, colmap-text, colmap-bin, bundler, nerf)");
      r.format = *fmt;
    } else if (w == "--images") {
      r.images = take();
    } else if (w == "--size") {
      const std::string v = take();
      const auto res = std::from_chars(v.data(), v.data() + v.size(), r.size);
      if (res.ec != std::errc() || res.ptr != v.data() + v.size() || r.size < 16 || r.size > 16384)
        throw Usage("--size must be an integer in 16..16384, got '" + v + "'");
    } else if (opt || (w.size() > 1 && w[0] == '-')) {
      throw Usage("unknown option '" + w + "'");
    } else {
      r.positional.push_back(w);
    }
  }
  return r;
}

std::string fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// The mean of the error each point carries from the source (COLMAP's own
// figure), when the source stores one.
std::optional<double> source_error(const data::Scene& s) {
  double sum = 0;
  std::size_t n = 0;
  bool any = false;
  for (const auto& p : s.points) {
    if (p.track.empty()) continue;
    sum += p.error;
    ++n;
    any = any || p.error != 0;
  }
  if (!any || n == 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

Imported load(const Args& a, bool normalise) {
  ImportOptions o;
  o.format = a.format;
  o.normalise = normalise;
  o.load_images = false;  // files are still checked: existence and size
  o.images_dir = a.images;
  return import_scene(a.positional[0], o);
}

int info(const Args& a, std::ostream& out) {
  if (a.positional.size() != 1) throw Usage("scene info takes one PATH");
  // Every figure below is invariant to the similarity normalisation applies.
  const Imported r = load(a, false);
  const data::Scene& s = r.scene;
  const data::SceneSummary sum = data::summarize(s);
  std::vector<std::size_t> ppv = sum.points_per_view;
  std::sort(ppv.begin(), ppv.end());
  const std::size_t pmin = ppv.empty() ? 0 : ppv.front(), pmax = ppv.empty() ? 0 : ppv.back();
  const std::size_t pmed = ppv.empty() ? 0 : ppv[ppv.size() / 2];
  int wmin = sum.width, wmax = sum.width, hmin = sum.height, hmax = sum.height;
  for (const auto& c : s.cameras) {
    wmin = std::min(wmin, c.width), wmax = std::max(wmax, c.width);
    hmin = std::min(hmin, c.height), hmax = std::max(hmax, c.height);
  }
  const auto own = source_error(s);
  std::size_t tracked = 0;
  for (const auto& p : s.points) tracked += p.track.empty() ? 0 : 1;
  if (a.json) {
    json j = sum.to_json();
    j["format"] = s.format;
    j["detected_from"] = r.detected_from;
    j["source"] = s.source;
    j["points_with_tracks"] = tracked;
    j["points_per_view_min"] = pmin;
    j["points_per_view_median"] = pmed;
    j["points_per_view_max"] = pmax;
    j["source_mean_error_px"] = own ? json(*own) : json();
    j["camera_models"] = s.extra.value("camera_models", json::array());
    j["mesh"] = s.mesh ? json{{"vertices", s.mesh->vertices.size()}, {"faces", s.mesh->faces.size()}} : json();
    if (s.extra.contains("dense")) j["dense"] = s.extra["dense"];
    j["warnings"] = r.warnings;
    out << j.dump(2) << "\n";
    return 0;
  }
  out << "scene:            " << s.source << "\n"
      << "format:           " << s.format << " (decided by " << r.detected_from << ")\n"
      << "views:            " << sum.views << "\n"
      << "resolution:       " << sum.width << "x" << sum.height
      << (wmin != wmax || hmin != hmax ? " (first view; " + std::to_string(wmin) + "x" + std::to_string(hmin) + " to " +
                                             std::to_string(wmax) + "x" + std::to_string(hmax) + ")"
                                       : std::string())
      << "\n"
      << "camera models:    " << s.extra.value("camera_models", json::array()).dump()
      << (s.extra.value("undistorted", false) ? " (undistorted to pinhole)" : "") << "\n"
      << "points:           " << sum.points;
  if (tracked != sum.points) out << " (" << tracked << " with tracks)";
  out << "\n"
      << "observations:     " << sum.observations << "\n"
      << "points per view:  min " << pmin << ", median " << pmed << ", max " << pmax << "\n"
      << "mean track length: " << fixed(sum.mean_track_length, 2) << "\n"
      << "mean reprojection error: " << fixed(sum.mean_reprojection_error_px, 3) << " px";
  if (own) out << " (the source's own: " << fixed(*own, 3) << " px)";
  out << "\n";
  if (s.mesh)
    out << "mesh:             " << s.mesh->vertices.size() << " vertices, " << s.mesh->faces.size() << " triangles\n";
  for (const auto& w : r.warnings) out << "warning: " << w << "\n";
  return 0;
}

int topview(const Args& a, std::ostream& out, std::ostream& err) {
  if (a.positional.size() != 2) throw Usage("scene topview takes PATH and OUT.png");
  const fs::path dst = a.positional[1];
  if (dst.extension().empty()) throw Usage("OUT needs an image extension (.png, .jpg)");
  const Imported r = load(a, false);
  const TopView v = draw_topview(r.scene, a.size);
  std::vector<uchar> buf;
  try {
    if (!cv::imencode(dst.extension().string(), v.image, buf)) throw std::runtime_error("encoder failed");
  } catch (const std::exception& e) {
    err << "ibrflow scene: cannot encode '" << dst.string() << "': " << e.what() << "\n";
    return 1;
  }
  try {
    // Temp file + rename: a reader never sees half a picture.
    write_file_atomic(dst, std::string(buf.begin(), buf.end()), false);
  } catch (const std::exception& e) {
    err << "ibrflow scene: cannot write '" << dst.string() << "': " << e.what() << "\n";
    return 1;
  }
  for (const auto& w : r.warnings) err << "warning: " << w << "\n";
  out << "wrote " << dst.string() << " (" << v.image.cols << "x" << v.image.rows << ", " << r.scene.cameras.size()
      << " cameras, " << r.scene.points.size() << " points)\n";
  return 0;
}

}  // namespace

int scene_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  if (args.empty()) {
    err << kUsage;
    return 1;
  }
  if (args[0] == "-h" || args[0] == "--help" || args[0] == "help") {
    out << kUsage;
    return 0;
  }
  try {
    const Args a = parse(args);
    if (a.sub == "info") return info(a, out);
    if (a.sub == "topview") return topview(a, out, err);
    throw Usage("unknown subcommand '" + a.sub + "'");
  } catch (const Usage& e) {
    err << "ibrflow scene: " << e.what() << "\n" << kUsage;
    return 1;
  } catch (const std::exception& e) {
    err << "ibrflow scene: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace ibrflow::scene_import

namespace ibrflow {

void register_scene_command(Registry& registry) {
  CommandSpec c;
  c.name = "scene";
  c.usage = "info PATH [--json] [--format F] | topview PATH OUT.png [--size N]";
  c.doc = "summarise an imported scene, or draw it seen from above";
  c.run = [](const std::vector<std::string>& args) { return scene_import::scene_command(args, std::cout, std::cerr); };
  registry.add_command(std::move(c));
}

}  // namespace ibrflow
