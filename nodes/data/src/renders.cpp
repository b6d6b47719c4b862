#include "ibrflow/data/renders.h"

#include "artifact_json.h"
#include "ibrflow/data/npy.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstring>
#include <limits>

namespace ibrflow::data {

using detail::describe;

namespace {

constexpr const char* kIndex = "renders.json";

json timing_json(const RenderTiming& t, const fs::path& dir) {
  for (double v :
       {t.frame_ms_median, t.frame_ms_p95, t.frame_ms_mean, t.cpu_ms_median, t.cpu_ms_p95, t.gpu_ms_median,
        t.gpu_ms_p95, t.warp_ms_median, t.upload_ms_median, t.submit_ms_median, t.prepare_ms, t.prepare_ms_per_view})
    detail::expect_finite(v, dir, "a frame time");
  return {{"frames", t.frames},
          {"warmup", t.warmup},
          {"synced", t.synced},
          {"gpu_clock", t.gpu_clock},
          {"frame_ms_median", t.frame_ms_median},
          {"frame_ms_p95", t.frame_ms_p95},
          {"frame_ms_mean", t.frame_ms_mean},
          {"cpu_ms_median", t.cpu_ms_median},
          {"cpu_ms_p95", t.cpu_ms_p95},
          {"gpu_ms_median", t.gpu_ms_median},
          {"gpu_ms_p95", t.gpu_ms_p95},
          {"warp_ms_median", t.warp_ms_median},
          {"upload_ms_median", t.upload_ms_median},
          {"submit_ms_median", t.submit_ms_median},
          {"prepare_ms", t.prepare_ms},
          {"prepare_ms_per_view", t.prepare_ms_per_view},
          {"prepared_views", t.prepared_views}};
}

double number(const json& j, const char* key, const std::string& where) {
  const json& v = detail::field(j, key, where);
  if (!v.is_number()) throw DataError(where + ": '" + key + "' is not a number");
  return v.get<double>();
}

// Fields renders of older versions (and other producers) may lack.
double optional_number(const json& j, const char* key, double fallback, const std::string& where) {
  if (!j.contains(key)) return fallback;
  const double v = number(j, key, where);
  if (!std::isfinite(v)) throw DataError(where + ": '" + key + "' is not finite");
  return v;
}

cv::Mat read_png(const Artifact& a, const std::string& rel, int flags, const std::string& where) {
  if (!a.has_file(rel)) throw DataError(where + ": missing file '" + rel + "'");
  cv::Mat m = cv::imread(a.file(rel).string(), flags);
  if (m.empty()) throw DataError(where + ": cannot read image '" + rel + "'");
  return m;
}

}  // namespace

void write_renders(ArtifactWriter& out, const std::string& method, const std::string& solver,
                   const std::vector<RenderedFrame>& frames, const RenderTiming& timing, const json& extra) {
  const std::string where = describe(out.dir());
  if (out.type() != DataType::Renders) throw DataError(where + " is not a renders output");
  int width = 0, height = 0;
  json names = json::array(), files = json::array(), jframes = json::array();
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const RenderedFrame& f = frames[i];
    const std::string what = where + ": frame " + std::to_string(i) + " ('" + f.name + "')";
    if (f.image.empty() || f.image.type() != CV_8UC3) throw DataError(what + " is not an 8-bit BGR image");
    if (i == 0) {
      width = f.image.cols;
      height = f.image.rows;
    } else if (f.image.cols != width || f.image.rows != height) {
      throw DataError(what + " differs in size from frame 0");
    }
    detail::expect_finite(f.frame_ms, out.dir(), "frame time of '" + f.name + "'");
    const std::string png = detail::view_file(i, "png");
    if (!cv::imwrite(out.path(png).string(), f.image)) throw DataError(where + ": cannot write " + png);
    for (double v : {f.cpu_ms, f.gpu_ms, f.warp_ms, f.upload_ms, f.submit_ms})
      detail::expect_finite(v, out.dir(), "a stage time of '" + f.name + "'");
    json jf = {{"name", f.name},
               {"camera", camera_to_json(f.camera)},
               {"frame_ms", f.frame_ms},
               {"cpu_ms", f.cpu_ms},
               {"gpu_ms", f.gpu_ms},
               {"warp_ms", f.warp_ms},
               {"upload_ms", f.upload_ms},
               {"submit_ms", f.submit_ms},
               {"source_views", f.source_views},
               {"image", png}};
    if (!f.coverage.empty()) {
      if (f.coverage.type() != CV_8U || f.coverage.size() != f.image.size())
        throw DataError(what + ": coverage must be an 8-bit mask of the image's size");
      const std::string cov = detail::view_file(i, "coverage.png");
      if (!cv::imwrite(out.path(cov).string(), f.coverage)) throw DataError(where + ": cannot write " + cov);
      jf["coverage_mask"] = cov;
      jf["coverage"] = cv::countNonZero(f.coverage) / static_cast<double>(f.coverage.total());
    }
    if (!f.depth.empty()) {
      if (f.depth.type() != CV_32F || f.depth.size() != f.image.size() || !f.depth.isContinuous())
        throw DataError(what + ": depth must be a continuous CV_32F map of the image's size");
      const std::string dep = detail::view_file(i, "depth.npy");
      write_npy(out.path(dep), {static_cast<std::size_t>(height), static_cast<std::size_t>(width)},
                f.depth.ptr<float>());
      jf["depth"] = dep;
    }
    names.push_back(f.name);
    files.push_back(png);
    jframes.push_back(std::move(jf));
  }
  // images.json in the ImageSet form, so image tools read renders like any image set.
  out.write_json("images.json", {{"count", frames.size()},
                                 {"width", width},
                                 {"height", height},
                                 {"channels", 3},
                                 {"encoding", "srgb8"},
                                 {"names", names},
                                 {"files", files}});
  json index = {{"method", method}, {"solver", solver},  {"width", width},
                {"height", height}, {"frames", jframes}, {"timing", timing_json(timing, out.dir())}};
  for (const auto& [k, v] : extra.items()) index[k] = v;
  out.write_json(kIndex, index);
  out.meta()["method"] = method;
  out.meta()["solver"] = solver;
  out.meta()["timing"] = index["timing"];
}

RendersInfo read_renders(const Artifact& a) {
  detail::expect_type(a, DataType::Renders);
  const json j = detail::read_json(a, kIndex);
  const std::string where = describe(a.dir()) + ": file '" + kIndex + "'";
  RendersInfo r;
  r.method = detail::string_field(j, "method", where);
  r.solver = detail::string_field(j, "solver", where);
  const json& t = detail::field(j, "timing", where);
  r.timing.frames = detail::int_field(t, "frames", 0, std::numeric_limits<int>::max(), where);
  r.timing.warmup = detail::int_field(t, "warmup", 0, std::numeric_limits<int>::max(), where);
  r.timing.frame_ms_median = number(t, "frame_ms_median", where);
  r.timing.frame_ms_p95 = number(t, "frame_ms_p95", where);
  r.timing.frame_ms_mean = number(t, "frame_ms_mean", where);
  r.timing.cpu_ms_median = number(t, "cpu_ms_median", where);
  r.timing.gpu_ms_median = number(t, "gpu_ms_median", where);
  r.timing.cpu_ms_p95 = optional_number(t, "cpu_ms_p95", 0, where);
  r.timing.gpu_ms_p95 = optional_number(t, "gpu_ms_p95", -1, where);
  r.timing.warp_ms_median = optional_number(t, "warp_ms_median", 0, where);
  r.timing.upload_ms_median = optional_number(t, "upload_ms_median", 0, where);
  r.timing.submit_ms_median = optional_number(t, "submit_ms_median", 0, where);
  r.timing.prepare_ms = optional_number(t, "prepare_ms", 0, where);
  r.timing.prepare_ms_per_view = optional_number(t, "prepare_ms_per_view", 0, where);
  r.timing.prepared_views = static_cast<int>(optional_number(t, "prepared_views", 0, where));
  if (t.contains("synced")) {
    if (!t["synced"].is_boolean()) throw DataError(where + ": 'synced' is not true or false");
    r.timing.synced = t["synced"].get<bool>();
  }
  if (t.contains("gpu_clock")) r.timing.gpu_clock = detail::string_field(t, "gpu_clock", where);
  const json& fr = detail::field(j, "frames", where);
  if (!fr.is_array()) throw DataError(where + ": 'frames' is not an array");
  for (const json& f : fr) {
    const std::string w = where + " frame " + std::to_string(r.frames.size());
    RenderedFrame out;
    out.name = detail::string_field(f, "name", w);
    try {
      out.camera = camera_from_json(detail::field(f, "camera", w), w);
    } catch (const json::exception& e) {
      throw DataError(w + ": bad camera: " + e.what());
    }
    out.frame_ms = number(f, "frame_ms", w);
    out.cpu_ms = optional_number(f, "cpu_ms", 0, w);
    out.gpu_ms = optional_number(f, "gpu_ms", -1, w);
    out.warp_ms = optional_number(f, "warp_ms", 0, w);
    out.upload_ms = optional_number(f, "upload_ms", 0, w);
    out.submit_ms = optional_number(f, "submit_ms", 0, w);
    if (f.contains("source_views") && f["source_views"].is_array())
      for (const auto& s : f["source_views"])
        if (s.is_string()) out.source_views.push_back(s.get<std::string>());
    out.image = read_png(a, detail::string_field(f, "image", w), cv::IMREAD_COLOR, w);
    if (f.contains("coverage_mask"))
      out.coverage = read_png(a, detail::string_field(f, "coverage_mask", w), cv::IMREAD_GRAYSCALE, w);
    if (f.contains("depth")) {
      const std::string rel = detail::string_field(f, "depth", w);
      const NpyArray d = detail::read_listed_npy(a, rel);
      if (d.dtype != "<f4" || d.shape.size() != 2 || d.shape[0] != static_cast<std::size_t>(out.image.rows) ||
          d.shape[1] != static_cast<std::size_t>(out.image.cols))
        throw DataError(w + ": '" + rel + "' must be float32 of the image's size");
      out.depth = cv::Mat(out.image.rows, out.image.cols, CV_32F);
      std::memcpy(out.depth.data, d.bytes.data(), d.bytes.size());
    }
    r.frames.push_back(std::move(out));
  }
  r.extra = j;
  return r;
}

}  // namespace ibrflow::data
