#include "ibrflow/eval/encode.h"
#include "ibrflow/eval/pareto.h"
#include "ibrflow/eval/report.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/node.h"

#include <cctype>
#include <algorithm>
#include <cmath>

namespace ibrflow::eval {

std::string run_name(const std::string& method, const std::string& solver) {
  if ((method == "SWARP" || method == "Selective") && solver == "prefactored") return method + "_prefactored";
  return method;
}

std::optional<double> RunSummary::value(const std::string& key) const {
  const auto it = values.find(key);
  if (it == values.end()) return std::nullopt;
  return it->second;
}

std::optional<double> RunSummary::fps() const {
  const auto ms = value("frame_ms_median");
  if (!ms || !(*ms > 0) || !std::isfinite(*ms)) return std::nullopt;
  return 1000.0 / *ms;
}

namespace {

std::string meta_string(const Artifact& a, const char* key, const std::string& where) {
  const json& m = a.meta();
  if (!m.contains(key) || !m[key].is_string())
    throw NodeError(where + " has no '" + key + "' in its meta: link the output of ibr.eval.metrics");
  return m[key].get<std::string>();
}

std::optional<std::vector<std::string>> meta_names(const Artifact& a, const char* key, const std::string& where) {
  const json& m = a.meta();
  if (!m.contains(key)) return std::nullopt;
  std::vector<std::string> out;
  if (!m[key].is_array()) throw NodeError(where + ": meta '" + key + "' is not a list of frame names");
  for (const json& n : m[key]) {
    if (!n.is_string()) throw NodeError(where + ": meta '" + key + "' holds a frame name that is not a string");
    out.push_back(n.get<std::string>());
  }
  return out;
}

int column(const data::MetricsTable& t, const std::string& name, const std::string& where) {
  for (std::size_t i = 0; i < t.columns.size(); ++i)
    if (t.columns[i] == name) return static_cast<int>(i);
  throw NodeError(where + ": table per_frame has no column '" + name + "'");
}

}  // namespace

RunSummary summarize_metrics(const Artifact& a, const std::string& where) {
  data::Metrics m;
  try {
    m = data::read_metrics(a);
  } catch (const std::exception& e) {
    throw NodeError(where + ": " + e.what());
  }
  RunSummary r;
  r.method = meta_string(a, "method", where);
  r.solver = meta_string(a, "solver", where);
  r.name = run_name(r.method, r.solver);
  for (const auto& [k, v] : m.values) r.values[k] = v;
  r.interpolated = meta_names(a, "interpolated", where);
  r.extrapolated = meta_names(a, "extrapolated", where);
  const data::MetricsTable* t = m.find_table("per_frame");
  if (!t) throw NodeError(where + " has no table 'per_frame': link the output of ibr.eval.metrics");
  const int name_col = column(*t, "name", where), map_col = column(*t, "error_map", where);
  for (const auto& row : t->rows) {
    const json& n = row[static_cast<std::size_t>(name_col)];
    if (!n.is_string()) throw NodeError(where + ": table per_frame has a frame name that is not a string");
    r.frames.push_back(n.get<std::string>());
    const json& f = row[static_cast<std::size_t>(map_col)];
    if (f.is_string() && a.has_file(f.get<std::string>())) r.error_maps[r.frames.back()] = a.file(f.get<std::string>());
  }
  return r;
}

void make_names_unique(std::vector<RunSummary>& runs) {
  std::map<std::string, int> seen;
  for (auto& r : runs) {
    const int n = ++seen[r.name];
    if (n > 1) r.name += "#" + std::to_string(n);
  }
}

void mark_pareto_front(std::vector<RunSummary>& runs) {
  std::vector<ParetoPoint> pts;
  for (const auto& r : runs) pts.push_back({r.value("frame_ms_median").value_or(NAN), r.value("psnr").value_or(NAN)});
  const std::vector<bool> front = pareto_front(pts);
  for (std::size_t i = 0; i < runs.size(); ++i) runs[i].on_front = front[i];
}

void set_view_groups(ReportData& d) {
  const RunSummary* first = nullptr;
  for (const auto& r : d.runs) {
    if (!r.interpolated || !r.extrapolated) continue;
    if (!first) {
      first = &r;
      d.views_interpolated = r.interpolated;
      d.views_extrapolated = r.extrapolated;
    } else if (r.interpolated != first->interpolated || r.extrapolated != first->extrapolated) {
      throw NodeError("runs " + first->name + " and " + r.name +
                      " class the held-out views differently (interpolated / extrapolated): link the same "
                      "training scene into every ibr.eval.metrics");
    }
  }
}

namespace {

// The summary `key` of a metrics artifact's meta and its notes.
ObjectsSummary summary_of(const Artifact& a, const std::string& where, const std::string& key,
                          const std::string& producer) {
  const json& meta = a.meta();
  if (!meta.contains(key) || !meta[key].is_object())
    throw NodeError(where + " has no '" + key + "' in its meta: link the output of " + producer);
  ObjectsSummary s;
  s.values = sorted_json::parse(meta[key].dump());
  if (meta.contains("notes") && meta["notes"].is_array())
    for (const json& n : meta["notes"])
      if (n.is_string()) s.notes.push_back(n.get<std::string>());
  return s;
}

}  // namespace

ObjectsSummary summarize_objects(const Artifact& a, const std::string& where) {
  ObjectsSummary s = summary_of(a, where, "objects", "ibr.eval.objects");
  data::Metrics m;
  try {
    m = data::read_metrics(a);
  } catch (const std::exception& e) {
    throw NodeError(where + ": " + e.what());
  }
  if (const auto* t = m.find_table("objects_per_view")) s.per_view = *t;
  if (const auto* t = m.find_table("objects_per_car")) s.per_car = *t;
  const auto& cols = s.per_car.columns;
  const auto crop = std::find(cols.begin(), cols.end(), "crop"), car = std::find(cols.begin(), cols.end(), "car"),
             name = std::find(cols.begin(), cols.end(), "name");
  if (crop != cols.end())
    for (const auto& row : s.per_car.rows) {
      const json& f = row.at(static_cast<std::size_t>(crop - cols.begin()));
      if (!f.is_string() || !a.has_file(f.get<std::string>())) continue;
      std::string caption = "car";
      if (car != cols.end()) caption += " " + row.at(static_cast<std::size_t>(car - cols.begin())).dump();
      if (name != cols.end() && row.at(static_cast<std::size_t>(name - cols.begin())).is_string())
        caption += " (" + row.at(static_cast<std::size_t>(name - cols.begin())).get<std::string>() + ")";
      s.crops.emplace_back(caption, a.file(f.get<std::string>()));
    }
  return s;
}

ObjectsSummary summarize_cars(const Artifact& a, const std::string& where) {
  ObjectsSummary s = summary_of(a, where, "cars", "ibr.eval.cars");
  try {
    const data::Metrics m = data::read_metrics(a);
    if (const auto* t = m.find_table("cars_per_car")) s.per_car = *t;
  } catch (const std::exception& e) {
    throw NodeError(where + ": " + e.what());
  }
  return s;
}

ObjectsSummary summarize_depth(const Artifact& a, const std::string& where) {
  ObjectsSummary s = summary_of(a, where, "depth", "ibr.eval.depth_errors");
  try {
    const data::Metrics m = data::read_metrics(a);
    if (const auto* t = m.find_table("confusion")) s.per_view = *t;
  } catch (const std::exception& e) {
    throw NodeError(where + ": " + e.what());
  }
  const json& maps = a.meta().value("class_maps", json::array());
  for (const json& e : maps)
    if (e.is_object() && e.value("file", json()).is_string() && a.has_file(e["file"].get<std::string>()))
      s.crops.emplace_back(e.value("view", std::string("view")), a.file(e["file"].get<std::string>()));
  return s;
}

namespace {

// A summary and the artifact's table `table` (per view, or per material).
ObjectsSummary summary_with_views(const Artifact& a, const std::string& where, const std::string& key,
                                  const std::string& producer, const std::string& table = "views") {
  ObjectsSummary s = summary_of(a, where, key, producer);
  try {
    const data::Metrics m = data::read_metrics(a);
    if (const auto* t = m.find_table(table)) s.per_view = *t;
  } catch (const std::exception& e) {
    throw NodeError(where + ": " + e.what());
  }
  return s;
}

}  // namespace

ObjectsSummary summarize_color(const Artifact& a, const std::string& where) {
  return summary_with_views(a, where, "color", "ibr.color.harmonize");
}

ObjectsSummary summarize_floor(const Artifact& a, const std::string& where) {
  return summary_with_views(a, where, "floor", "ibr.geometry.floor");
}

ObjectsSummary summarize_plane_depth(const Artifact& a, const std::string& where) {
  return summary_with_views(a, where, "plane_depth", "ibr.eval.plane_depth", "materials");
}

LabelSummary read_label_summary(const Artifact& a) {
  const std::string where = "input 'labels' file '" + (a.dir() / "labels.json").string() + "'";
  LabelSummary s;
  try {
    const json j = json::parse(read_file(a.file("labels.json")));
    for (const json& v : j.at("views")) {
      LabelSummary::View out;
      out.name = v.at("name").get<std::string>();
      const json& p = v.at("proportions");
      if (!p.is_array() || p.size() != 3) throw NodeError(where + ": view '" + out.name + "' needs 3 proportions");
      double sum = 0;
      for (int k = 0; k < 3; ++k)
        sum += out.percent[static_cast<std::size_t>(k)] = p[static_cast<std::size_t>(k)].get<double>();
      // labels.json keeps FPLAN/PLAN/SWARP; the rest of a non-empty view had no depth.
      out.percent[3] = v.at("count").get<long long>() > 0 ? std::max(0.0, 100.0 - sum) : 0.0;
      out.image = a.file(v.at("image").get<std::string>());
      s.views.push_back(std::move(out));
    }
    s.summary = sorted_json::parse(j.at("proportions").dump());
  } catch (const NodeError&) {
    throw;
  } catch (const std::exception& e) {  // malformed JSON, unlisted file
    throw NodeError(where + ": " + e.what());
  }
  return s;
}

namespace {

const RunSummary* find_run(const std::vector<RunSummary>& runs, const std::string& name) {
  for (const auto& r : runs)
    if (r.name == name) return &r;
  return nullptr;
}

// a's median time (frame, or a stage) over b's, when both are positive.
std::optional<double> time_ratio(const RunSummary* a, const RunSummary* b, const char* key = "frame_ms_median") {
  if (!a || !b) return std::nullopt;
  const auto ta = a->value(key), tb = b->value(key);
  if (!ta || !tb || !(*ta > 0) || !(*tb > 0)) return std::nullopt;
  return *ta / *tb;
}

}  // namespace

sorted_json speedups(const std::vector<RunSummary>& runs) {
  sorted_json s = sorted_json::object();
  const RunSummary* sel = find_run(runs, "Selective");
  if (const auto v = time_ratio(find_run(runs, "SWARP"), sel)) s["selective_over_swarp"] = *v;
  if (const auto v = time_ratio(find_run(runs, "SWARP_prefactored"), sel)) s["selective_over_swarp_prefactored"] = *v;
  if (const auto v = time_ratio(sel, find_run(runs, "FPLAN"))) s["selective_ms_over_fplan_ms"] = *v;
  if (const auto v = time_ratio(find_run(runs, "SWARP"), sel, "warp_ms_median"))
    s["selective_over_swarp_warp_cpu"] = *v;
  if (const auto v = time_ratio(find_run(runs, "SWARP"), sel, "gpu_ms_median")) s["selective_over_swarp_gpu"] = *v;
  return s;
}

sorted_json paired_difference(const std::vector<RunSummary>& runs) {
  sorted_json out = sorted_json::object();
  const RunSummary* sel = find_run(runs, "Selective");
  const auto sel_psnr = sel ? sel->value("psnr") : std::nullopt;
  if (!sel_psnr) return out;
  std::optional<double> best;
  std::string best_name;
  for (const char* name : {"FPLAN", "PLAN", "SWARP", "SWARP_prefactored"})
    if (const RunSummary* r = find_run(runs, name))
      if (const auto v = r->value("psnr"); v && (!best || *v > *best)) {
        best = v;
        best_name = name;
      }
  if (!best) return out;
  out["selective_minus_best_single_psnr"] = *sel_psnr - *best;
  out["best_single"] = best_name;
  return out;
}

sorted_json geometry_of(const data::Scene* scene, const std::vector<const Artifact*>& depth_samples) {
  sorted_json g = sorted_json::object();
  if (!scene) return g;
  g["points"] = scene->points.size();
  // Fused stereo, the synthetic scenes' simulated MVS, or a calibration's sparse points.
  g["source"] = scene->extra.value("points_source", std::string()) == "ibr.mvs.fuse" ? "mvs"
                : scene->format == "synthetic"                                       ? "simulated"
                                                                                     : "sparse";
  for (const Artifact* a : depth_samples) {
    const json& m = a->meta();
    const bool samples = m.contains("producer") && m["producer"].value("type", std::string()) == "ibr.depth.samples";
    if (samples && m.contains("fraction_with_3_samples") && m["fraction_with_3_samples"].is_number())
      g["superpixels_with_3_samples"] = m["fraction_with_3_samples"];
  }
  return g;
}

void add_preprocess(ReportData& d, const Artifact& a, int training_views) {
  if (!a.meta().contains("producer") || !a.meta()["producer"].is_object()) return;
  const json& p = a.meta()["producer"];
  auto num = [&](const char* k) { return p.contains(k) && p[k].is_number() ? p[k].get<double>() : 0.0; };
  const std::string type = p.contains("type") && p["type"].is_string() ? p["type"].get<std::string>() : "?";
  const double views = training_views > 0 ? training_views : 1;
  d.preprocess[type] = {{"node", p.value("node", std::string())},
                        {"seconds", num("wall_s")},
                        {"cpu_seconds", num("cpu_s")},
                        {"seconds_per_view", num("wall_s") / views},
                        {"peak_rss_mb", num("peak_rss_mb")}};
  d.producers_peak_rss_mb = std::max(d.producers_peak_rss_mb, num("peak_rss_mb"));
}

namespace {

// A run's name as a key: lower case, anything but letters and digits '_'.
std::string key_of(const std::string& name) {
  std::string k;
  for (char c : name) k += std::isalnum(static_cast<unsigned char>(c)) ? static_cast<char>(std::tolower(c)) : '_';
  return k;
}

sorted_json car_pixel_values(const std::vector<RunSummary>& runs) {
  sorted_json j = sorted_json::object();
  const auto find = [&](const std::string& name) -> const RunSummary* {
    for (const auto& r : runs)
      if (r.name == name) return &r;
    return nullptr;
  };
  for (const auto& r : runs) {
    const auto psnr = r.value("psnr_car");
    if (!psnr) continue;
    const std::string k = key_of(r.name);
    j["car_psnr_" + k] = *psnr;
    if (const auto ssim = r.value("ssim_car")) j["car_ssim_" + k] = *ssim;
    // Against Selective on the same cameras: "Mixed far" against "Selective far".
    const std::size_t space = r.name.find(' ');
    const RunSummary* base = find("Selective" + (space == std::string::npos ? "" : r.name.substr(space)));
    if (!base || base == &r) continue;
    if (const auto b = base->value("psnr_car")) j["car_psnr_gain_" + k] = *psnr - *b;
    const auto f = r.value("frame_ms_median"), fb = base->value("frame_ms_median");
    if (f && fb && *f > 0 && *fb > 0) j["frame_ratio_" + k] = *f / *fb;
  }
  return j;
}

}  // namespace

sorted_json report_json(const ReportData& d, double peak_rss_mb) {
  sorted_json methods = sorted_json::object(), pareto = sorted_json::array();
  for (const auto& r : d.runs) {
    sorted_json m = sorted_json::object();
    for (const auto& [k, v] : r.values) m[k] = v;
    // The summary keys are always there, null when the metrics lack them.
    for (const char* k : {"psnr", "ssim", "psnr_masked", "ssim_masked", "coverage", "frame_ms_median", "frame_ms_p95"})
      if (!m.contains(k)) m[k] = nullptr;
    m["method"] = r.method;
    m["solver"] = r.solver;
    m["fps"] = r.fps() ? sorted_json(*r.fps()) : sorted_json(nullptr);
    m["pareto"] = r.on_front;
    m["frames"] = r.frames;
    for (const char* k : {"cpu_ms_median", "gpu_ms_median"})
      if (!m.contains(k)) m[k] = nullptr;
    methods[r.name] = std::move(m);
    if (r.on_front) pareto.push_back(r.name);
  }
  const sorted_json paired = paired_difference(d.runs);
  if (paired.contains("selective_minus_best_single_psnr"))
    methods["Selective"]["psnr_minus_best_single"] = paired["selective_minus_best_single_psnr"];
  sorted_json j = {{"ibrflow_report", 1},
                   {"scene", d.scene},
                   {"paired", paired},
                   {"tuning", d.tuning.empty() ? sorted_json(nullptr) : sorted_json(d.tuning)},
                   {"timing", d.timing},
                   {"views", d.views},
                   {"views_held_out", d.views.size()},
                   {"views_interpolated", d.views_interpolated ? sorted_json(*d.views_interpolated) : sorted_json()},
                   {"views_extrapolated", d.views_extrapolated ? sorted_json(*d.views_extrapolated) : sorted_json()},
                   {"methods", methods},
                   {"pareto", pareto},
                   {"speedup", speedups(d.runs)},
                   {"peak_rss_mb", std::max(peak_rss_mb, d.producers_peak_rss_mb)},
                   {"preprocess", d.preprocess}};
  if (!d.geometry.empty()) j["geometry"] = d.geometry;
  if (d.labels) {
    j["label_proportions"] = d.labels->summary;
    sorted_json per_view = sorted_json::array();
    for (const auto& v : d.labels->views)
      per_view.push_back({{"view", v.name},
                          {"FPLAN", v.percent[0]},
                          {"PLAN", v.percent[1]},
                          {"SWARP", v.percent[2]},
                          {"none", v.percent[3]}});
    j["label_proportions_per_view"] = per_view;
  }
  if (d.objects) {
    j["objects"] = d.objects->values;
    j["objects_notes"] = d.objects->notes;
  }
  if (d.cars) {
    j["cars"] = d.cars->values;
    // The renders' car pixels (thesis §4.5): cars.car_psnr_<run>, car_ssim_<run>,
    // and for each run its car PSNR gain and frame time over Selective's.
    j["cars"].update(car_pixel_values(d.runs));
    j["cars_notes"] = d.cars->notes;
  }
  if (d.depth) j["depth"] = d.depth->values;
  if (d.color) j["color"] = d.color->values;
  if (d.floor) j["floor"] = d.floor->values;
  if (d.plane_depth) j["plane_depth"] = d.plane_depth->values;
  return j;
}

namespace {

const char* const kCsvValues[] = {
    "psnr",         "ssim",          "psnr_masked",    "ssim_masked",   "coverage",           "frame_ms_median",
    "frame_ms_p95", "cpu_ms_median", "warp_ms_median", "gpu_ms_median", "prepare_ms_per_view"};

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

}  // namespace

std::string report_csv(const ReportData& d) {
  std::string csv = "name,method,solver";
  for (const char* k : kCsvValues) csv += std::string(",") + k;
  csv += ",fps,pareto\n";
  for (const auto& r : d.runs) {
    csv += csv_field(r.name) + "," + csv_field(r.method) + "," + csv_field(r.solver);
    for (const char* k : kCsvValues) {
      const auto v = r.value(k);
      csv += "," + (v ? format_number(*v, 8) : std::string());
    }
    csv += "," + (r.fps() ? format_number(*r.fps(), 8) : std::string()) + "," + (r.on_front ? "1" : "0") + "\n";
  }
  return csv;
}

}  // namespace ibrflow::eval
