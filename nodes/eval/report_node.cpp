// ibr.eval.report: the runs' metrics side by side, as JSON, CSV and one
// self-contained HTML page.
#include "ibrflow/eval/encode.h"
#include "ibrflow/eval/nodes.h"
#include "ibrflow/eval/report.h"

#include "ibrflow/data/renders.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/image/filters.h"
#include "ibrflow/provenance.h"

#include <opencv2/imgcodecs.hpp>
#include <spdlog/spdlog.h>

#include <sys/resource.h>

#include <algorithm>

namespace ibrflow::eval {

namespace {

// The high-water mark of this process (Linux: ru_maxrss in KiB). Nodes
// upstream may have run in earlier processes (cache hits), so this is a lower
// bound of the pipeline's peak, not its measure.
double process_peak_rss_mb() {
  rusage u{};
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

std::string strip_uri(const cv::Mat& image, int width) {
  if (image.cols <= width) return png_data_uri(image);
  return png_data_uri(
      image::resize_image(image, image::resized_size(image.size(), image::ResizeMode::Width, 1, width)));
}

// Renders and metrics are not preprocessing, but their producers' peak RSS
// counts towards the pipeline's.
void add_preprocess_peak(ReportData& d, const Artifact& a) {
  if (a.meta().contains("producer") && a.meta()["producer"].contains("peak_rss_mb") &&
      a.meta()["producer"]["peak_rss_mb"].is_number())
    d.producers_peak_rss_mb = std::max(d.producers_peak_rss_mb, a.meta()["producer"]["peak_rss_mb"].get<double>());
}

std::string link_name(const char* port, std::size_t i) {
  return "input '" + std::string(port) + "' #" + std::to_string(i + 1);
}

// The renders of run i: checked against its metrics, then its frames as strip images.
std::map<std::string, std::string> render_strips(const Artifact& a, const RunSummary& run, std::size_t i,
                                                 const std::string& name_before_dedup, int width) {
  const data::RendersInfo r = data::read_renders(a);
  const std::string name = run_name(r.method, r.solver);
  if (name != name_before_dedup)
    throw NodeError(link_name("renders", i) + " is a " + name + " run but " + link_name("metrics", i) + " is " +
                    name_before_dedup + "; link renders and metrics in the same order");
  std::map<std::string, std::string> out;
  for (const auto& frame : run.frames) {
    const auto it =
        std::find_if(r.frames.begin(), r.frames.end(), [&](const data::RenderedFrame& f) { return f.name == frame; });
    if (it == r.frames.end())
      throw NodeError(link_name("renders", i) + " has no frame '" + frame + "' that " + link_name("metrics", i) +
                      " measured; link the renders the metrics were computed from");
    out[frame] = strip_uri(it->image, width);
  }
  return out;
}

std::map<std::string, std::string> error_strips(const RunSummary& run, int width) {
  std::map<std::string, std::string> out;
  for (const auto& [frame, file] : run.error_maps) {
    const cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (m.empty()) throw NodeError("cannot read the error heat map '" + file.string() + "' of " + run.name);
    out[frame] = strip_uri(m, width);
  }
  return out;
}

std::vector<std::string> frame_union(const std::vector<RunSummary>& runs) {
  std::vector<std::string> views;
  for (const auto& r : runs)
    for (const auto& f : r.frames)
      if (std::find(views.begin(), views.end(), f) == views.end()) views.push_back(f);
  return views;
}

// Frame times compare only within one run on one machine: the timed nodes
// upstream of every linked input (their producer records' timing_sources)
// must name one run, host and GL.
sorted_json check_frame_times(const NodeContext& ctx, bool allow_mixed, spdlog::logger& log) {
  std::vector<TimingSource> sources;
  for (const char* port : {"metrics", "renders"})
    for (const Artifact* a : ctx.inputs(port))
      if (a->meta().contains("producer"))
        for (auto& s : timing_sources(a->meta()["producer"])) sources.push_back(std::move(s));
  const TimingCheck c = check_timing(sources);
  if (c.mixed && !allow_mixed)
    throw NodeError(c.message +
                    ". Their frame times do not compare: run again with --retime (re-times the cached renders "
                    "in this run), or set allow_mixed_timing to keep them flagged");
  if (c.mixed) log.warn("mixed frame times kept (allow_mixed_timing): {}", c.message);
  sorted_json j = sorted_json::parse(c.to_json().dump());
  if (c.mixed) j["message"] = c.message;
  return j;
}

std::string scene_name(const std::string& p, const data::Scene* ref, const std::vector<const Artifact*>& metrics) {
  if (!p.empty()) return p;
  if (ref && !ref->source.empty()) return ref->source;
  for (const Artifact* m : metrics)
    if (m->meta().contains("scene") && m->meta()["scene"].is_string() && !m->meta()["scene"].get<std::string>().empty())
      return m->meta()["scene"].get<std::string>();
  return "unnamed scene";
}

void run_report(NodeContext& ctx) {
  const auto metrics = ctx.inputs("metrics");
  const auto renders = ctx.inputs("renders");
  if (metrics.empty() && !ctx.has_input("objects") && !ctx.has_input("cars"))
    throw NodeError(
        "input 'metrics' has no links: link one ibr.eval.metrics per method run (or ibr.eval.objects "
        "to input 'objects', ibr.eval.cars to input 'cars')");
  if (!renders.empty() && renders.size() != metrics.size())
    throw NodeError("input 'renders' has " + std::to_string(renders.size()) + " links but input 'metrics' has " +
                    std::to_string(metrics.size()) + "; link one renders per metrics run, in the same order");
  const ReportOptions o = report_params().read(ctx.params());
  const int width = o.strip_width;
  ReportData d;
  d.timing = check_frame_times(ctx, o.allow_mixed_timing, ctx.log());
  for (std::size_t i = 0; i < metrics.size(); ++i)
    d.runs.push_back(summarize_metrics(*metrics[i], link_name("metrics", i)));
  std::vector<std::string> raw_names;
  for (const auto& r : d.runs) raw_names.push_back(r.name);
  make_names_unique(d.runs);
  mark_pareto_front(d.runs);
  set_view_groups(d);

  HtmlImages im;
  std::optional<data::Scene> ref;
  if (ctx.has_input("reference")) {
    const Artifact& a = ctx.input("reference");
    ref = data::read_scene(a);
    for (const auto& c : ref->cameras) {
      d.views.push_back(c.name);
      im.reference[c.name] = strip_uri(data::read_scene_image(a, c), width);
    }
  } else {
    d.views = frame_union(d.runs);
  }
  d.scene = scene_name(o.scene_name, ref ? &*ref : nullptr, metrics);
  d.tuning = o.tuning;
  for (std::size_t i = 0; i < d.runs.size(); ++i) {
    ctx.check_cancel();
    if (!renders.empty()) im.renders.push_back(render_strips(*renders[i], d.runs[i], i, raw_names[i], width));
    im.errors.push_back(error_strips(d.runs[i], width));
    ctx.progress(0.9 * static_cast<double>(i + 1) / static_cast<double>(d.runs.size()), "gathered " + d.runs[i].name);
  }
  if (ctx.has_input("labels")) {
    d.labels = read_label_summary(ctx.input("labels"));
    for (const auto& v : d.labels->views) {
      const cv::Mat m = cv::imread(v.image.string(), cv::IMREAD_COLOR);
      if (m.empty()) throw NodeError("input 'labels': cannot read the label map '" + v.image.string() + "'");
      im.label_maps.emplace_back(v.name, strip_uri(m, width));
    }
  }

  if (ctx.has_input("objects")) {
    const Artifact& a = ctx.input("objects");
    d.objects = summarize_objects(a, "input 'objects'");
    for (const auto& [caption, file] : d.objects->crops) {
      const cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
      if (m.empty()) throw NodeError("input 'objects': cannot read the crop '" + file.string() + "'");
      im.object_crops.emplace_back(caption, strip_uri(m, width));
    }
    add_preprocess_peak(d, a);
  }
  if (ctx.has_input("cars")) {
    d.cars = summarize_cars(ctx.input("cars"), "input 'cars'");
    add_preprocess_peak(d, ctx.input("cars"));
  }
  if (ctx.has_input("color")) d.color = summarize_color(ctx.input("color"), "input 'color'");
  if (ctx.has_input("floor")) d.floor = summarize_floor(ctx.input("floor"), "input 'floor'");
  if (ctx.has_input("plane_depth"))
    d.plane_depth = summarize_plane_depth(ctx.input("plane_depth"), "input 'plane_depth'");
  if (ctx.has_input("depth")) {
    d.depth = summarize_depth(ctx.input("depth"), "input 'depth'");
    for (const auto& [view, file] : d.depth->crops) {
      const cv::Mat m = cv::imread(file.string(), cv::IMREAD_COLOR);
      if (m.empty()) throw NodeError("input 'depth': cannot read the class map '" + file.string() + "'");
      im.depth_maps.emplace_back(view, strip_uri(m, width));
    }
  }

  // Preprocessing time per node type, per training view.
  int training_views = 0;
  std::optional<data::Scene> training;
  if (ctx.has_input("scene")) {
    training = data::read_scene(ctx.input("scene"));
    training_views = static_cast<int>(training->cameras.size());
  } else if (d.labels) {
    training_views = static_cast<int>(d.labels->views.size());
  }
  d.geometry = geometry_of(training ? &*training : nullptr, ctx.inputs("depth_samples"));
  for (const char* port : {"scene", "superpixels", "depth_samples", "planes", "labels", "depth_maps"})
    for (const Artifact* a : ctx.inputs(port)) add_preprocess(d, *a, training_views);
  for (const Artifact* a : metrics) add_preprocess_peak(d, *a);
  for (const Artifact* a : renders) add_preprocess_peak(d, *a);

  ArtifactWriter& out = ctx.output("report");
  out.write_text("report.json", report_json(d, process_peak_rss_mb()).dump(2) + "\n");
  out.write_text("report.csv", report_csv(d));
  out.write_text("report.html", report_html(d, im));
  json names = json::array();
  for (const auto& r : d.runs) names.push_back(r.name);
  out.meta() = {{"scene", d.scene}, {"views_held_out", d.views.size()}, {"methods", names}};
  ctx.log().info("report of {} runs on {} held-out views of {}", d.runs.size(), d.views.size(), d.scene);
}

}  // namespace

const ParamTable<ReportOptions>& report_params() {
  using P = ReportOptions;
  static const auto t =
      ParamTable<P>()
          .text("tuning", &P::tuning,
                "what the shipped defaults were tuned on (seeds, scenes), shown at the top of the report so a "
                "reader knows whether this run's figures were tuned on")
          .text("scene_name", &P::scene_name,
                "scene name in the report; empty takes the reference scene's source, else the metrics'")
          .number("strip_width", &P::strip_width, 16, 4096, "px", "images wider than this are shrunk to it in the HTML")
          .flag("allow_mixed_timing", &P::allow_mixed_timing,
                "keep frame times measured in different runs or on different machines (cached renders "
                "of an earlier run), flagged in red, instead of failing; without it such a table is "
                "refused (re-time with ibrflow run --retime)");
  return t;
}

NodeType report_node() {
  // 2: refuses frame times of different runs; timing, paired, stage times,
  // views_interpolated / views_extrapolated in report.json; the HTML view-group table.
  // 3: the object chain's section (input 'objects'); 'metrics' may then be left unlinked.
  return NodeTypeBuilder("ibr.eval.report", 3)
      .label("Evaluation report")
      .category("eval")
      .doc(
          "Compares method runs: report.json (methods.<NAME> with psnr, ssim, masked values, coverage, "
          "frame times (cpu_ms_median, gpu_ms_median and the stages), fps and every other metric; scene, "
          "views, views_held_out, views_interpolated and views_extrapolated (null unless the metrics had "
          "the training views), speedup (frame, warp CPU and GL ratios), paired (Selective minus the "
          "best single method), timing (the run, host and GL the frame times were measured on; tables "
          "mixing runs are refused unless allow_mixed_timing), Pareto "
          "front, label proportions, preprocess.<type>.seconds_per_view from the linked preprocessing "
          "outputs, peak_rss_mb (the highest of this process and every linked producer)), "
          "report.csv (one row per run) and a self-contained report.html (inline CSS and SVG, "
          "images as data URIs): label-proportion table (Table 3.1 form), frame rates and speed-up "
          "(Table 3.2 form), quality table, raw and colour-fitted PSNR of interpolated and extrapolated "
          "views with the share seen by >= 2 training views, frame-time/PSNR scatter with the Pareto front, label "
          "maps, "
          "and per held-out view a strip of ground truth, each method and its error heat map. NAME is "
          "the method, with _prefactored for SWARP or Selective on the prefactored solver; repeated names get #2, #3. "
          "With ibr.eval.objects linked to 'objects': report.json objects.<key> (its summary, null where "
          "undefined) and objects_notes, and an HTML section with its figures, per-view and per-car tables "
          "and per-car crops. With ibr.eval.cars linked to 'cars': report.json cars.<key> and cars_notes, and an "
          "HTML section with its figures and per-car table. With the training scene linked: geometry.points, "
          "geometry.source (mvs: fused by ibr.mvs.fuse; simulated: a synthetic scene's; sparse: the calibration's) "
          "and, with ibr.depth.samples linked, geometry.superpixels_with_3_samples.")
      .multi_input("metrics", DataType::Metrics,
                   "one ibr.eval.metrics output per method run (may be left unlinked when 'objects' is linked)", false)
      .input("objects", DataType::Metrics, "optional: the ibr.eval.objects output, for the cars' section", false)
      .input("cars", DataType::Metrics, "optional: the ibr.eval.cars output, for the aligned cars' section", false)
      .input("color", DataType::Metrics,
             "optional: the ibr.color.harmonize metrics, for report.json color.* (multi-view colour difference)", false)
      .input("floor", DataType::Metrics,
             "optional: the ibr.geometry.floor metrics, for report.json floor.* (found, share of superpixels)", false)
      .input("plane_depth", DataType::Metrics,
             "optional: the ibr.eval.plane_depth output, for report.json plane_depth.* (the planes' depth error "
             "per material)",
             false)
      .input("depth", DataType::Metrics,
             "optional: the ibr.eval.depth_errors output, for report.json depth.* (labels and correction)", false)
      .multi_input("renders", DataType::Renders,
                   "optional: the renders of each run, in the metrics' order, for the strips", false)
      .input("labels", DataType::Labels, "optional: the Bayesian labels, for the proportions and label maps", false)
      .input("reference", DataType::Scene, "optional: the held-out views, for the ground truth in the strips", false)
      .input("scene", DataType::Scene,
             "optional: the training scene (view count and its producer's time, for preprocess.*)", false)
      .input("superpixels", DataType::Superpixels, "optional: for the segmentation's time per view", false)
      .multi_input("depth_samples", DataType::DepthSamples,
                   "optional: depth samples and synthesis outputs, for their times per view", false)
      .input("planes", DataType::Planes, "optional: for the plane fitting's time per view", false)
      .input("depth_maps", DataType::DepthMaps, "optional: the stereo's depth maps, for its time per view", false)
      .output("report", DataType::Report, "report.json, report.csv, report.html")
      .params(report_params())
      .run(run_report)
      .build();
}

}  // namespace ibrflow::eval
