// ibr.eval.metrics: one method run's renders against the held-out views.
#include "ibrflow/eval/frame_metrics.h"
#include "ibrflow/eval/nodes.h"
#include "ibrflow/eval/report.h"
#include "ibrflow/eval/seen_counts.h"
#include "photo_protocol.h"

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
  std::map<std::string, std::vector<double>> material_psnr, material_ssim;
  DepthError depth;
  int capped = 0, masked_empty = 0, frames_with_depth = 0;
  // The photo protocol's per-frame values by name, over all frames and per
  // view group ("interpolated", "extrapolated"); absent values are left out.
  std::map<std::string, std::vector<double>> photo;
  std::map<std::string, std::map<std::string, std::vector<double>>> grouped;
  std::vector<std::string> interpolated, extrapolated;
  int identity_fits = 0;

  void add(const std::string& key, const std::optional<double>& v, const std::optional<bool>& interp) {
    if (!v) return;
    photo[key].push_back(*v);
    if (interp) grouped[view_class_name(*interp)][key].push_back(*v);
  }
};

void put_optional(data::Metrics& m, const std::string& name, const std::optional<double>& v) {
  if (v) m.set(name, *v);
}

struct FrameInputs {
  const data::RenderedFrame& frame;
  const cv::Mat& reference;
  const data::Camera& camera;                // the reference camera
  const data::TruthView* truth;              // null without truth
  const std::vector<MaterialGroup>& groups;  // from the truth's material table
  const TrainingViews* training;             // null without training
};

// Cells of the per_frame columns photo_columns() names, in that order.
void add_photo_cells(std::vector<json>& row, const PhotoFrame& p, const std::string& seen_map) {
  row.push_back(optional_cell(p.psnr_fit));
  row.push_back(optional_cell(p.ssim_fit));
  row.push_back(optional_cell(p.psnr_masked_fit));
  row.push_back(optional_cell(p.ssim_masked_fit));
  row.push_back(p.interpolated ? json(view_class_name(*p.interpolated)) : json(nullptr));
  row.push_back(optional_cell(p.position));
  row.push_back(p.geometry.empty() ? json(nullptr) : json(p.geometry));
  row.push_back(optional_cell(p.geometry_share));
  row.push_back(optional_cell(p.seen2_share));
  row.push_back(optional_cell(p.psnr_seen2));
  row.push_back(optional_cell(p.psnr_seen2_fit));
  row.push_back(p.counts.empty() ? json(nullptr) : json(seen_map));
}

std::vector<std::string> photo_columns() {
  return {"psnr_color_fit", "ssim_color_fit",   "psnr_masked_color_fit", "ssim_masked_color_fit",
          "view_class",     "capture_position", "seen_geometry",         "geometry_share",
          "seen2_share",    "psnr_seen2",       "psnr_seen2_color_fit",  "seen_map"};
}

// The colour fit's row: name, status, pixels, gain and offset per channel (r, g, b).
std::vector<json> fit_row(const std::string& name, const ColorFit& f) {
  std::vector<json> row = {name, f.status, static_cast<double>(f.pixels)};
  const bool bgr = f.channels.size() == 3;
  for (int c : {2, 1, 0}) row.push_back(bgr ? json(f.channels[static_cast<std::size_t>(c)].gain) : json(nullptr));
  for (int c : {2, 1, 0}) row.push_back(bgr ? json(f.channels[static_cast<std::size_t>(c)].offset) : json(nullptr));
  return row;
}

void add_photo_totals(RunTotals& t, const std::string& name, const image::Psnr& p, double s, const PhotoFrame& f) {
  const auto& g = f.interpolated;
  t.add("psnr", p.db, g);
  t.add("ssim", s, g);
  t.add("psnr_color_fit", f.psnr_fit, g);
  t.add("ssim_color_fit", f.ssim_fit, g);
  t.add("psnr_masked_color_fit", f.psnr_masked_fit, g);
  t.add("ssim_masked_color_fit", f.ssim_masked_fit, g);
  t.add("geometry_share", f.geometry_share, g);
  t.add("seen2_share", f.seen2_share, g);
  t.add("psnr_seen2", f.psnr_seen2, g);
  t.add("psnr_seen2_color_fit", f.psnr_seen2_fit, g);
  t.identity_fits += f.fit.identity() ? 1 : 0;
  if (g) (*g ? t.interpolated : t.extrapolated).push_back(name);
}

// Computes a frame's row and adds it to the totals; std::invalid_argument
// from the maths names what did not match.
std::vector<json> measure_frame(const FrameInputs& in, const MetricsOptions& o, std::size_t index, RunTotals& t,
                                PhotoFrame& photo) {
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
  const cv::Mat* truth_depth = in.truth ? &in.truth->depth : nullptr;
  photo = measure_photo({img, mask, in.reference, in.camera, truth_depth, in.frame.depth, in.training}, o);
  add_photo_totals(t, in.frame.name, p, s, photo);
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
  std::vector<json> ssim_cells;
  for (const auto& g : in.groups) {
    std::optional<double> v, sv;
    if (in.truth) {
      const cv::Mat gm = material_mask(in.truth->material, g);
      if (const auto gp = masked_psnr(img, in.reference, gm)) v = gp->db;
      // Structure inside one material: the car pixels a substituted model
      // must get right (thesis §4.5), not only their colour.
      if (v) sv = masked_ssim(img, in.reference, gm);
    }
    if (v) t.material_psnr[g.name].push_back(*v);
    if (sv) t.material_ssim[g.name].push_back(*sv);
    row.push_back(optional_cell(v));
    ssim_cells.push_back(optional_cell(sv));
  }
  row.insert(row.end(), ssim_cells.begin(), ssim_cells.end());
  std::optional<double> depth_rel;
  if (in.truth && !in.frame.depth.empty()) {
    const DepthError e = depth_error(in.frame.depth, in.truth->depth);
    t.depth.add(e);
    t.frames_with_depth += 1;
    depth_rel = e.mean_abs_rel();
  }
  row.push_back(optional_cell(depth_rel));
  add_photo_cells(row, photo, frame_file(index, "seen.png"));
  row.push_back(frame_file(index, "error.png"));
  return row;
}

std::vector<std::string> per_frame_columns() {
  std::vector<std::string> c = {"name",        "psnr",     "psnr_capped", "ssim",   "psnr_masked",
                                "ssim_masked", "coverage", "frame_ms",    "cpu_ms", "gpu_ms"};
  for (const auto& g : material_group_names()) c.push_back("psnr_" + g);
  for (const auto& g : material_group_names()) c.push_back("ssim_" + g);
  c.push_back("depth_abs_rel");
  for (auto& p : photo_columns()) c.push_back(std::move(p));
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
  for (const auto& [name, v] : t.material_ssim) put_optional(m, "ssim_" + name, mean(v));
  if (t.frames_with_depth > 0) {
    m.set("depth_pixels", static_cast<double>(t.depth.pixels));
    put_optional(m, "depth_abs_rel", t.depth.mean_abs_rel());
    put_optional(m, "depth_within_1pct", t.depth.fraction_within_1pct());
    put_optional(m, "depth_within_5pct", t.depth.fraction_within_5pct());
  }
  // psnr and ssim are the plain means above; the grouped values include them.
  for (const auto& [key, v] : t.photo)
    if (key != "psnr" && key != "ssim") put_optional(m, key, mean(v));
  for (const auto& [group, values] : t.grouped)
    for (const auto& [key, v] : values) put_optional(m, key + "_" + group, mean(v));
  m.set("color_fit_identity_frames", t.identity_fits);
  if (!t.interpolated.empty() || !t.extrapolated.empty()) {
    m.set("frames_interpolated", static_cast<double>(t.interpolated.size()));
    m.set("frames_extrapolated", static_cast<double>(t.extrapolated.size()));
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
  const MetricsOptions o = metrics_params().read(ctx.params());
  const double heat_max = o.heat_max;
  std::optional<TrainingViews> training;
  if (ctx.has_input("training")) {
    try {
      training = training_views(data::read_scene(ctx.input("training")), truth, o);
    } catch (const std::exception& e) {
      throw NodeError(std::string("input 'training': ") + e.what());
    }
    if (!training->axis.valid)
      ctx.log().warn("input 'training': {}; every held-out view counts as extrapolated", training->axis.note);
    if (training->depth_source == "none")
      ctx.log().warn("input 'training' has no points and no truth depth: seen counts test the frustum only");
  }

  ArtifactWriter& out = ctx.output("metrics");
  data::Metrics m;
  // Filled locally: Metrics::table references move when a table is added.
  data::MetricsTable rows, fits;
  rows.columns = per_frame_columns();
  fits.columns = {"name", "status", "pixels", "gain_r", "gain_g", "gain_b", "offset_r", "offset_g", "offset_b"};
  RunTotals totals;
  for (std::size_t i = 0; i < r.frames.size(); ++i) {
    ctx.check_cancel();
    const data::RenderedFrame& f = r.frames[i];
    const data::Camera& camera = reference_camera(ref, f.name);
    const cv::Mat reference = data::read_scene_image(ref_art, camera);
    if (reference.size() != f.image.size())
      throw NodeError("input 'renders' frame '" + f.name + "' is " + std::to_string(f.image.cols) + "x" +
                      std::to_string(f.image.rows) + " but its image in input 'reference' is " +
                      std::to_string(reference.cols) + "x" + std::to_string(reference.rows));
    const data::TruthView* tv = with_truth ? &truth_view(truth.views, f.name, f.image.size()) : nullptr;
    const std::string heat = frame_file(i, "error.png"), seen = frame_file(i, "seen.png");
    try {
      PhotoFrame photo;
      rows.rows.push_back(
          measure_frame({f, reference, camera, tv, groups, training ? &*training : nullptr}, o, i, totals, photo));
      fits.rows.push_back(fit_row(f.name, photo.fit));
      if (!cv::imwrite(out.path(heat).string(), error_heat_map(f.image, reference, heat_max)))
        throw NodeError("cannot write " + heat);
      if (!photo.counts.empty() && !cv::imwrite(out.path(seen).string(), seen_map_image(photo.counts)))
        throw NodeError("cannot write " + seen);
      ctx.log().info("{}: {}, PSNR {:.2f} dB, colour-fit {:.2f} dB ({}), seen by >= 2 training views {:.3f}", f.name,
                     photo.interpolated ? view_class_name(*photo.interpolated) : "unclassified", totals.psnr.back(),
                     photo.psnr_fit.value_or(0), photo.fit.status, photo.seen2_share.value_or(0));
    } catch (const std::invalid_argument& e) {
      throw NodeError("input 'renders' frame '" + f.name + "': " + e.what());
    }
    ctx.progress(static_cast<double>(i + 1) / static_cast<double>(r.frames.size()), "measured " + f.name);
  }
  m.table("per_frame") = std::move(rows);
  m.table("color_fit") = std::move(fits);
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
                {"synced", r.timing.synced},
                {"training", training.has_value()}};
  if (training) {
    out.meta()["interpolated"] = totals.interpolated;
    out.meta()["extrapolated"] = totals.extrapolated;
    out.meta()["capture_axis"] =
        training->axis.valid ? "principal axis of " + std::to_string(training->centres.size()) + " training centres"
                             : training->axis.note;
    out.meta()["training_depth"] = training->depth_source;
  }
  ctx.log().info("{}: {} frames, PSNR {:.2f} dB, SSIM {:.4f}, coverage {:.3f}", name, r.frames.size(),
                 m.get("psnr").value_or(0), m.get("ssim").value_or(0), m.get("coverage").value_or(0));
}

}  // namespace

const ParamTable<MetricsOptions>& metrics_params() {
  using O = MetricsOptions;
  static const auto t =
      ParamTable<O>()
          .number("heat_max", &O::heat_max, 1.0, 255.0, "grey levels",
                  "absolute error shown as the hottest colour of the heat maps (larger errors saturate)")
          .number("color_fit_min_pixels", &O::color_fit_min_pixels, 1, 1 << 30, "px",
                  "covered pixels the per-frame colour fit needs; fewer keep the render's colours (identity)")
          .advanced()
          .number("splat_px", &O::splat_px, 0.0, 1000.0, "px",
                  "radius of the discs the training points are drawn as, for the depth of real photos "
                  "(seen counts); 0 takes the image width / 100, at least 2")
          .advanced()
          .number("occlusion_tolerance", &O::occlusion_tolerance, 0.0, 10.0, "fraction of depth",
                  "how far behind a training view's surface a point still counts as seen by it")
          .advanced();
  return t;
}

NodeType metrics_node() {
  // Version 2: stage and GPU times; colour-fitted scores, the training input
  // (view groups, seen counts) and the color_fit table; per_frame has new columns.
  // 3: SSIM per material (ssim_<material>).
  return NodeTypeBuilder("ibr.eval.metrics", 3)
      .label("Render metrics")
      .category("eval")
      .doc(
          "Quality of one method run's renders against the held-out views (frames matched to "
          "reference cameras by name): PSNR and SSIM (as ibr.eval.image_metrics) on the whole "
          "frame and on the covered pixels only, mean coverage, frame times from the renders' "
          "timing; with ground truth also the depth error (mean |d - t| / t and fractions within "
          "1 % and 5 %, where both depths exist) and PSNR and SSIM per material (facade, vegetation, car = "
          "paint + window + tyre, ground; all pixels of the material). Values are means over frames "
          "(depth error pooled over pixels); a masked value is left out when no frame has a "
          "covered pixel (masked_empty_frames counts those); renders without a coverage mask "
          "count as fully covered. Writes an "
          "error heat map per frame (NNNN.error.png) and the tables per_frame and run. "
          "Photo protocol: every frame is also scored after a per-channel affine colour fit of the render "
          "to the photo (least squares over covered pixels; identity when too few pixels or a constant "
          "channel; table color_fit): *_color_fit values. With the training scene linked, each held-out "
          "view is interpolated (training centres on both sides of it along their principal axis) or "
          "extrapolated (per_frame view_class; values <value>_interpolated / _extrapolated, absent for an "
          "empty group; meta interpolated / extrapolated list the frames), and each pixel's surface "
          "(truth depth, else the render's depth, else the training points splatted) is projected into "
          "every training camera (inside, in front, not behind its depth: truth or splatted points; "
          "frustum only without either): seen2_share (share of pixels seen by >= 2 training views), "
          "psnr_seen2 and psnr_seen2_color_fit on those pixels, NNNN.seen.png (grey no geometry, black "
          "0 views, red 1, viridis purple 2 to yellow >= 10).")
      .input("renders", DataType::Renders, "frames rendered at the held-out cameras by one method")
      .input("reference", DataType::Scene, "the held-out views: cameras (by name) and their images")
      .input("truth", DataType::DepthMaps,
             "optional ground truth of a synthetic scene: depth and material maps per view, by name", false)
      .input("training", DataType::Scene,
             "optional: the training views (cameras, points), for interpolated / extrapolated views and "
             "seen counts",
             false)
      .output("metrics", DataType::Metrics,
              "values psnr, ssim, psnr_masked, ssim_masked, coverage, frame_ms_median, frame_ms_p95, "
              "cpu_ms_median, cpu_ms_p95, warp_ms_median, upload_ms_median, submit_ms_median, gpu_ms_median, "
              "gpu_ms_p95 (GL timer queries), prepare_ms, prepare_ms_per_view (SWARP systems), "
              "psnr_<material>, ssim_<material>, depth_*, *_color_fit, *_interpolated, *_extrapolated, seen2_share, "
              "psnr_seen2; tables per_frame, color_fit and run; meta method, solver, name, interpolated, "
              "extrapolated; NNNN.error.png heat maps, NNNN.seen.png seen counts")
      .params(metrics_params())
      .run(run_metrics)
      .build();
}

}  // namespace ibrflow::eval
