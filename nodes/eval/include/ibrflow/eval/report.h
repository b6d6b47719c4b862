// The report comparing method runs (ibr.eval.report): what it gathers from
// the metrics artifacts and labels, and the report.json / report.csv /
// report.html it writes. Plain functions of the gathered data so they test
// without the runtime.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/metrics.h"

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::data {
struct Scene;
}  // namespace ibrflow::data

namespace ibrflow::eval {

// Keys sorted, so report.json does not depend on insertion order.
using sorted_json = nlohmann::json;

// The name a run is reported under: the method, with "_prefactored" for
// every method that solves SWARP systems (SWARP, Selective) when it uses the
// prefactored solver, so runs with different solvers never share a name (the
// paper's per-frame solver is the plain name).
std::string run_name(const std::string& method, const std::string& solver);

struct RunSummary {
  std::string name, method, solver;
  std::map<std::string, double> values;                     // the metrics' values
  std::vector<std::string> frames;                          // per_frame names, in order
  std::map<std::string, std::filesystem::path> error_maps;  // frame -> heat map file
  bool on_front = false;                                    // speed/quality Pareto front
  // Held-out frames by their place along the capture (metrics meta
  // interpolated / extrapolated); absent when the metrics had no training input.
  std::optional<std::vector<std::string>> interpolated, extrapolated;

  std::optional<double> value(const std::string& key) const;
  // 1000 / frame_ms_median; nullopt when the time is missing or not positive.
  std::optional<double> fps() const;
};

// Reads an ibr.eval.metrics artifact; NodeError naming `where` (the input and
// link index) when it lacks the method, the values or the per_frame table.
RunSummary summarize_metrics(const Artifact& metrics, const std::string& where);
// Renames repeated run names "NAME#2", "NAME#3", ... in order.
void make_names_unique(std::vector<RunSummary>& runs);
// Sets on_front by frame_ms_median (lower better) and psnr (higher better).
void mark_pareto_front(std::vector<RunSummary>& runs);

// Label proportions of the Bayesian selection, per view and over views.
struct LabelSummary {
  struct View {
    std::string name;
    std::array<double, 4> percent{0, 0, 0, 0};  // FPLAN, PLAN, SWARP, none
    std::filesystem::path image;                // the label map, NNNN.png
  };
  std::vector<View> views;
  sorted_json summary;  // {"FPLAN": {"mean", "std"}, "PLAN", "SWARP", "none"}, percent
};
// From labels.json; NodeError naming the file and field on bad data.
LabelSummary read_label_summary(const Artifact& labels);

// The object chain's figures, from an ibr.eval.objects artifact: its meta
// "objects" ({key: number | null}, every key of the node's summary) and
// "notes" (why a figure is null), its tables objects_per_view and
// objects_per_car, and the per-car crops the latter's "crop" column names.
struct ObjectsSummary {
  sorted_json values = sorted_json::object();
  std::vector<std::string> notes;
  data::MetricsTable per_view, per_car;
  std::vector<std::pair<std::string, std::filesystem::path>> crops;  // caption, PNG
};
// NodeError naming `where` when the meta has no "objects".
ObjectsSummary summarize_objects(const Artifact& metrics, const std::string& where);
// The aligned cars' figures, from an ibr.eval.cars artifact, in the same
// form: meta "cars", "notes", table cars_per_car (no per-view table, no
// crops). NodeError naming `where` when the meta has no "cars".
ObjectsSummary summarize_cars(const Artifact& metrics, const std::string& where);
// The depth-error labels' and correction's figures, from an
// ibr.eval.depth_errors artifact: its meta "depth". NodeError naming
// `where` when the meta has none.
ObjectsSummary summarize_depth(const Artifact& metrics, const std::string& where);
// The colour harmonization's figures, from an ibr.color.harmonize metrics
// artifact: its meta "color" (spread_before, spread_after, ...) and its
// per-view table. NodeError naming `where` when the meta has no "color".
ObjectsSummary summarize_color(const Artifact& metrics, const std::string& where);
// The floor plane's figures (ibr.geometry.floor): meta "floor" (found,
// superpixels, ...) and its per-view table.
ObjectsSummary summarize_floor(const Artifact& metrics, const std::string& where);
// The planes' depth against the truth (ibr.eval.plane_depth): meta
// "plane_depth" (<material>_covered, _median_rel_error, _within) and its
// table 'materials' as per_view. NodeError naming `where` when absent.
ObjectsSummary summarize_plane_depth(const Artifact& metrics, const std::string& where);

struct ReportData {
  std::string scene;
  std::string tuning;              // what the defaults were tuned on (the report's param), empty: not said
  std::vector<std::string> views;  // held-out views, in reference order
  std::vector<RunSummary> runs;
  // Held-out views between training views along the capture, and beyond them;
  // absent when no run was measured with the training views (set_view_groups).
  std::optional<std::vector<std::string>> views_interpolated, views_extrapolated;
  std::optional<LabelSummary> labels;
  std::optional<ObjectsSummary> objects;
  std::optional<ObjectsSummary> cars;         // ibr.eval.cars (thesis §4.5-4.6)
  std::optional<ObjectsSummary> depth;        // ibr.eval.depth_errors (thesis 5.2)
  std::optional<ObjectsSummary> color;        // ibr.color.harmonize (thesis App. C)
  std::optional<ObjectsSummary> floor;        // ibr.geometry.floor (thesis App. A)
  std::optional<ObjectsSummary> plane_depth;  // ibr.eval.plane_depth
  // Preprocessing cost per node type from the producer records of the linked
  // artifacts: {"<type>": {"node", "seconds", "cpu_seconds", "seconds_per_view",
  // "peak_rss_mb"}}; views = the training views.
  sorted_json preprocess = sorted_json::object();
  double producers_peak_rss_mb = 0;  // highest peak RSS any linked producer recorded
  // Where the training views' geometry came from: {"points", "source":
  // "mvs" | "simulated" | "sparse", "superpixels_with_3_samples"}; empty
  // without a linked training scene.
  sorted_json geometry = sorted_json::object();
  // Where the frame times were measured (ibrflow/provenance.h TimingCheck):
  // {"mixed", "run_id", "host", "gl_renderer", "sources"}; mixed only when allowed.
  sorted_json timing = sorted_json::object();
};

// Adds the producer record of one artifact (its meta "producer", written by
// the executor) to d.preprocess; artifacts without one are skipped.
void add_preprocess(ReportData& d, const Artifact& a, int training_views);
// The geometry section from the training scene (`scene`, may be null) and
// the linked depth samples (ibr.depth.samples' fraction of superpixels with
// >= 3 samples, over the training views).
sorted_json geometry_of(const data::Scene* scene, const std::vector<const Artifact*>& depth_samples);
// d.views_interpolated / _extrapolated from the runs that have them; NodeError
// naming both runs when two disagree (their metrics saw different training views).
void set_view_groups(ReportData& d);

// Frame-rate ratios from median frame times, each present only when both runs
// are: selective_over_swarp (SWARP ms / Selective ms = Selective FPS over
// SWARP FPS, Table 3.2), selective_over_swarp_prefactored,
// selective_ms_over_fplan_ms (how many FPLAN frame times a Selective frame
// takes), and the same split by stage: selective_over_swarp_warp_cpu (SWARP's
// warp CPU ms over Selective's) and selective_over_swarp_gpu (GL timer ms).
sorted_json speedups(const std::vector<RunSummary>& runs);

// The paired difference of one scene: Selective's PSNR minus the best of the
// single methods it chooses among (FPLAN, PLAN, SWARP, SWARP_prefactored):
// {"selective_minus_best_single_psnr", "best_single"}; empty without Selective
// or any single method. Over seeds (ibrflow sweep) its mean and spread say
// whether selection pays.
sorted_json paired_difference(const std::vector<RunSummary>& runs);

// report.json: {"methods": {NAME: {method, solver, psnr, ssim, psnr_masked,
// ssim_masked, coverage, frame_ms_median, frame_ms_p95, cpu_ms_median,
// gpu_ms_median, fps, pareto, ...every metrics value}; Selective also
// psnr_minus_best_single}, "scene", "views", "views_held_out",
// "views_interpolated", "views_extrapolated" (lists, null when unknown),
// "speedup", "paired", "timing", "pareto",
// "label_proportions" (+ "label_proportions_per_view") when labels are given,
// "peak_rss_mb"}; with objects also "objects" (the ObjectsSummary values)
// and "objects_notes". Sorted keys and no timestamp, so equal inputs give equal files
// except for peak_rss_mb.
sorted_json report_json(const ReportData& d, double peak_rss_mb);
// One row per run: name, method, solver, the quality and timing columns, pareto.
std::string report_csv(const ReportData& d);

// Images the HTML embeds, as data URIs (see encode.h).
struct HtmlImages {
  std::map<std::string, std::string> reference;                   // view -> ground truth
  std::vector<std::map<std::string, std::string>> renders;        // per run: view -> render
  std::vector<std::map<std::string, std::string>> errors;         // per run: view -> heat map
  std::vector<std::pair<std::string, std::string>> label_maps;    // view, label map
  std::vector<std::pair<std::string, std::string>> object_crops;  // caption, crop
  std::vector<std::pair<std::string, std::string>> depth_maps;    // view, labels beside the true classes
};
// The self-contained page: inline CSS and SVG, images as data URIs, no links.
std::string report_html(const ReportData& d, const HtmlImages& images);
// The speed/quality scatter (frame ms vs PSNR) as an inline <svg>, the Pareto
// front drawn as a line through its highlighted points.
std::string scatter_svg(const std::vector<RunSummary>& runs);

}  // namespace ibrflow::eval
