// ibr.eval.metrics: one method run's renders against the held-out views.
#include "ibrflow/eval/frame_metrics.h"
#include "ibrflow/eval/nodes.h"
#include "ibrflow/eval/report.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/renders.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/truth.h"

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <map>
#include <stdexcept>

namespace ibrflow::eval {

namespace {

std::string frame_file(std::size_t i, const char* what) {
  char b[48];
  std::snprintf(b, sizeof b, "%04zu.%s", i, what);
  return b;
}

json optional_cell(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string camera_list(const data::Scene& s) {
  std::string out;
  for (std::size_t i = 0; i < s.cameras.size() && i < 8; ++i) out += (i ? ", '" : "'") + s.cameras[i].name + "'";
  if (s.cameras.size() > 8) out += ", ...";
  return out;
}

const data::Camera& reference_camera(const data::Scene& ref, const std::string& frame) {
  for (const auto& c : ref.cameras)
    if (c.name == frame) return c;
  throw NodeError("input 'renders' frame '" + frame + "' has no camera of that name in input 'reference' (" +
                  std::to_string(ref.cameras.size()) + " cameras: " + camera_list(ref) +
                  "); render the held-out scene's cameras");
}

const data::TruthView& truth_view(const std::vector<data::TruthView>& truth, const std::string& frame, cv::Size size) {
  for (const auto& t : truth)
    if (t.name == frame) {
      if (t.material.size() != size)
        throw NodeError("input 'truth' view '" + frame + "' is " + std::to_string(t.material.cols) + "x" +
                        std::to_string(t.material.rows) + " but the render is " + std::to_string(size.width) + "x" +
                        std::to_string(size.height));
      return t;
    }
  throw NodeError("input 'renders' frame '" + frame + "' has no view of that name in input 'truth'");
}

// Per-run accumulators, one entry per frame.
struct RunTotals {
  std::vector<double> psnr, ssim, psnr_masked, ssim_masked, coverage;
  std::map<std::string, std::vector<double>> material_psnr;
  DepthError depth;
  int capped = 0, masked_empty = 0, frames_with_depth = 0;
};

void put_optional(data::Metrics& m, const std::string& name, const std::optional<double>& v) {
  if (v) m.set(name, *v);
}

struct FrameInputs {
  const data::RenderedFrame& frame;
  const cv::Mat& reference;
  const data::TruthView* truth;              // null without truth
  const std::vector<MaterialGroup>& groups;  // from the truth's material table
};

// Computes a frame's row and adds it to the totals; std::invalid_argument
// from the maths names what did not match.
std::vector<json> measure_frame(const FrameInputs& in, const std::string& error_map, RunTotals& t) {
  const cv::Mat& img = in.frame.image;
  const cv::Mat mask = in.frame.coverage.empty() ? cv::Mat(img.size(), CV_8U, cv::Scalar(255)) : in.frame.coverage;
  const image::Psnr p = image::psnr(img, in.reference);
  const double s = image::ssim(img, in.reference);
  const auto mp = masked_psnr(img, in.reference, mask);
  const auto ms = masked_ssim(img, in.reference, mask);
  const double cov = coverage_fraction(mask);
  t.psnr.push_back(p.db);
  t.ssim.push_back(s);
  t.coverage.push_back(cov);
  t.capped += p.capped ? 1 : 0;
  if (mp) t.psnr_masked.push_back(mp->db);
  if (ms) t.ssim_masked.push_back(*ms);
  t.masked_empty += mp ? 0 : 1;
  std::vector<json> row = {in.frame.name,
                           p.db,
                           p.capped,
                           s,
                           mp ? json(mp->db) : json(nullptr),
                           optional_cell(ms),
                           cov,
                           in.frame.frame_ms,
                           in.frame.cpu_ms,
                           in.frame.gpu_ms >= 0 ? json(in.frame.gpu_ms) : json(nullptr)};
  for (const auto& g : in.groups) {
    std::optional<double> v;
    if (in.truth)
      if (const auto gp = masked_psnr(img, in.reference, material_mask(in.truth->material, g))) v = gp->db;
    if (v) t.material_psnr[g.name].push_back(*v);
    row.push_back(optional_cell(v));
  }
  std::optional<double> depth_rel;
  if (in.truth && !in.frame.depth.empty()) {
    const DepthError e = depth_error(in.frame.depth, in.truth->depth);
    t.depth.add(e);
    t.frames_with_depth += 1;
    depth_rel = e.mean_abs_rel();
  }
  row.push_back(optional_cell(depth_rel));
  row.push_back(error_map);
  return row;
}

std::vector<std::string> per_frame_columns() {
  std::vector<std::string> c = {"name",        "psnr",     "psnr_capped", "ssim",   "psnr_masked",
                                "ssim_masked", "coverage", "frame_ms",    "cpu_ms", "gpu_ms"};
  for (const auto& g : material_group_names()) c.push_back("psnr_" + g);
  c.push_back("depth_abs_rel");
  c.push_back("error_map");
  return c;
}

void put_run_values(data::Metrics& m, const RunTotals& t, const data::RenderTiming& timing, std::size_t frames) {
  m.set("frames", static_cast<double>(frames));
  put_optional(m, "psnr", mean(t.psnr));
  put_optional(m, "ssim", mean(t.ssim));
  put_optional(m, "psnr_masked", mean(t.psnr_masked));
  put_optional(m, "ssim_masked", mean(t.ssim_masked));
  m.set("masked_empty_frames", t.masked_empty);
  put_optional(m, "coverage", mean(t.coverage));
  m.set("psnr_capped_frames", t.capped);
  m.set("psnr_cap_db", image::kPsnrCapDb);
  m.set("frame_ms_median", timing.frame_ms_median);
  m.set("frame_ms_p95", timing.frame_ms_p95);
  m.set("frame_ms_mean", timing.frame_ms_mean);
  // Where the time goes (renders.json): the CPU's stages and the GL's own time.
  m.set("cpu_ms_median", timing.cpu_ms_median);
  m.set("cpu_ms_p95", timing.cpu_ms_p95);
  m.set("warp_ms_median", timing.warp_ms_median);
  m.set("upload_ms_median", timing.upload_ms_median);
  m.set("submit_ms_median", timing.submit_ms_median);
  if (timing.gpu_ms_median >= 0) {
    m.set("gpu_ms_median", timing.gpu_ms_median);
    m.set("gpu_ms_p95", timing.gpu_ms_p95);
  }
  if (timing.prepared_views > 0) {
    m.set("prepare_ms", timing.prepare_ms);
    m.set("prepare_ms_per_view", timing.prepare_ms_per_view);
  }
  for (const auto& [name, v] : t.material_psnr) put_optional(m, "psnr_" + name, mean(v));
  if (t.frames_with_depth > 0) {
    m.set("depth_pixels", static_cast<double>(t.depth.pixels));
    put_optional(m, "depth_abs_rel", t.depth.mean_abs_rel());
    put_optional(m, "depth_within_1pct", t.depth.fraction_within_1pct());
    put_optional(m, "depth_within_5pct", t.depth.fraction_within_5pct());
  }
}

void run_metrics(NodeContext& ctx) {
  const data::RendersInfo r = data::read_renders(ctx.input("renders"));
  if (r.frames.empty()) throw NodeError("input 'renders' (" + r.method + ") has no frames");
  const Artifact& ref_art = ctx.input("reference");
  const data::Scene ref = data::read_scene(ref_art);
  data::Truth truth;
  const bool with_truth = ctx.has_input("truth");
  // Normals are not scored; without them 5 of the 17 truth bytes per pixel are read.
  if (with_truth) truth = data::read_truth(ctx.input("truth"), {.depth = true, .normal = false, .material = true});
  const std::vector<MaterialGroup> groups = material_groups(truth.materials);
  const double heat_max = metrics_params().read(ctx.params()).heat_max;

  ArtifactWriter& out = ctx.output("metrics");
  data::Metrics m;
  data::MetricsTable& rows = m.table("per_frame");
  rows.columns = per_frame_columns();
  RunTotals totals;
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    ctx.check_cancel();
    const data::RenderedFrame& f = r.frames[i];
    const cv::Mat reference = data::read_scene_image(ref_art, reference_camera(ref, f.name));
    if (reference.size() != f.image.size())
      throw NodeError("input 'renders' frame '" + f.name + "' is " + std::to_string(f.image.cols) + "x" +
                      std::to_string(f.image.rows) + " but its image in input 'reference' is " +
                      std::to_string(reference.cols) + "x" + std::to_string(reference.rows));
    const data::TruthView* tv = with_truth ? &truth_view(truth.views, f.name, f.image.size()) : nullptr;
    const std::string heat = frame_file(i, "error.png");
    try {
      rows.rows.push_back(measure_frame({f, reference, tv, groups}, heat, totals));
      if (!cv::imwrite(out.path(heat).string(), error_heat_map(f.image, reference, heat_max)))
        throw NodeError("cannot write " + heat);
    } catch (const std::invalid_argument& e) {
      throw NodeError("input 'renders' frame '" + f.name + "': " + e.what());
    }
    ctx.progress(static_cast<double>(i + 1) / static_cast<double>(r.frames.size()), "measured " + f.name);
  }
  put_run_values(m, totals, r.timing, r.frames.size());
  const std::string name = run_name(r.method, r.solver);
  data::MetricsTable& run = m.table("run");
  run.columns = {"name", "method", "solver", "frames"};
  run.rows.push_back({name, r.method, r.solver, static_cast<double>(r.frames.size())});
  data::write_metrics(out, m);
  out.meta() = {{"name", name},
                {"method", r.method},
                {"solver", r.solver},
                {"scene", ref.source},
                {"frames", r.frames.size()},
                {"truth", with_truth},
                {"heat_max", heat_max},
                {"psnr", m.get("psnr").value_or(0)},
                {"synced", r.timing.synced}};
  ctx.log().info("{}: {} frames, PSNR {:.2f} dB, SSIM {:.4f}, coverage {:.3f}", name, r.frames.size(),
                 m.get("psnr").value_or(0), m.get("ssim").value_or(0), m.get("coverage").value_or(0));
}

}  // namespace

const ParamTable<MetricsOptions>& metrics_params() {
  static const auto t = ParamTable<MetricsOptions>().number(
      "heat_max", &MetricsOptions::heat_max, 1.0, 255.0, "grey levels",
      "absolute error shown as the hottest colour of the heat maps (larger errors saturate)");
  return t;
}

NodeType metrics_node() {
  // 2: stage and GPU times, the renders' producer record in the meta.
  return NodeTypeBuilder("ibr.eval.metrics", 2)
      .label("Render metrics")
      .category("eval")
      .doc(
          "Quality of one method run's renders against the held-out views (frames matched to "
          "reference cameras by name): PSNR and SSIM (as ibr.eval.image_metrics) on the whole "
          "frame and on the covered pixels only, mean coverage, frame times from the renders' "
          "timing; with ground truth also the depth error (mean |d - t| / t and fractions within "
          "1 % and 5 %, where both depths exist) and PSNR per material (facade, vegetation, car = "
          "paint + window + tyre, ground; all pixels of the material). Values are means over frames "
          "(depth error pooled over pixels); a masked value is left out when no frame has a "
          "covered pixel (masked_empty_frames counts those); renders without a coverage mask "
          "count as fully covered. Writes an "
          "error heat map per frame (NNNN.error.png) and the tables per_frame and run.")
      .input("renders", DataType::Renders, "frames rendered at the held-out cameras by one method")
      .input("reference", DataType::Scene, "the held-out views: cameras (by name) and their images")
      .input("truth", DataType::DepthMaps,
             "optional ground truth of a synthetic scene: depth and material maps per view, by name", false)
      .output("metrics", DataType::Metrics,
              "values psnr, ssim, psnr_masked, ssim_masked, coverage, frame_ms_median, frame_ms_p95, "
              "cpu_ms_median, cpu_ms_p95, warp_ms_median, upload_ms_median, submit_ms_median, gpu_ms_median, "
              "gpu_ms_p95 (GL timer queries), prepare_ms, prepare_ms_per_view (SWARP systems), "
              "psnr_<material>, depth_*; tables per_frame and run; meta method, solver, name; "
              "NNNN.error.png heat maps")
      .params(metrics_params())
      .run(run_metrics)
      .build();
}

}  // namespace ibrflow::eval
