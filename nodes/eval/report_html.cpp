#include "ibrflow/eval/encode.h"
#include "ibrflow/eval/frame_metrics.h"
#include "ibrflow/eval/report.h"

#include <algorithm>
#include <cmath>

namespace ibrflow::eval {

namespace {

constexpr const char* kStyle = R"(body{font-family:sans-serif;margin:1.5em;color:#222}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #bbb;padding:.25em .6em;text-align:right}
th:first-child,td:first-child{text-align:left}thead th{background:#eee}tr.summary td{font-weight:bold}
caption{caption-side:bottom;font-size:.85em;color:#555;padding-top:.3em}
.strip,.labelmaps{display:flex;flex-wrap:wrap;gap:.5em;margin:.5em 0 1.2em}figure{margin:0}
figcaption{font-size:.85em;text-align:center}img{display:block;image-rendering:pixelated}
.front{fill:#d62728}.other{fill:#888}.axis{stroke:#333}.frontline{stroke:#d62728;fill:none;stroke-width:1.5}
svg text{font-size:11px}
)";

std::string cell(const std::optional<double>& v, int digits = 4) {
  return "<td>" + (v ? format_number(*v, digits) : std::string("&ndash;")) + "</td>";
}

std::string header_row(const std::vector<std::string>& cols) {
  std::string s = "<thead><tr>";
  for (const auto& c : cols) s += "<th>" + html_escape(c) + "</th>";
  return s + "</tr></thead>";
}

const RunSummary* find_run(const std::vector<RunSummary>& runs, const std::string& name) {
  for (const auto& r : runs)
    if (r.name == name) return &r;
  return nullptr;
}

std::string label_table(const LabelSummary& l) {
  const char* names[4] = {"FPLAN", "PLAN", "SWARP", "none"};
  std::string s =
      "<table id=\"label-proportions\">" + header_row({"View", "FPLAN %", "PLAN %", "SWARP %", "none %"}) + "<tbody>";
  for (const auto& v : l.views) {
    s += "<tr><td>" + html_escape(v.name) + "</td>";
    for (double p : v.percent) s += cell(p, 4);
    s += "</tr>";
  }
  s += "<tr class=\"summary\"><td>mean &plusmn; std</td>";
  for (const char* n : names) {
    const bool has = l.summary.contains(n) && l.summary[n].contains("mean") && l.summary[n].contains("std");
    s += has ? "<td>" + format_number(l.summary[n]["mean"].get<double>(), 4) + " &plusmn; " +
                   format_number(l.summary[n]["std"].get<double>(), 3) + "</td>"
             : "<td>&ndash;</td>";
  }
  return s +
         "</tr></tbody><caption>Percent of superpixels per label of the Bayesian selection "
         "(thesis Table 3.1 form).</caption></table>";
}

std::string frame_rate_table(const ReportData& d) {
  const std::vector<std::string> cols = {"Selective", "SWARP", "SWARP_prefactored", "FPLAN", "PLAN"};
  const sorted_json sp = speedups(d.runs);
  std::string s = "<table id=\"frame-rates\">" +
                  header_row({"Scene", "Speedup", "Selective FPS", "SWARP FPS", "SWARP_prefactored FPS", "FPLAN FPS",
                              "PLAN FPS", "Selective / FPLAN frame time"}) +
                  "<tbody><tr><td>" + html_escape(d.scene) + "</td>";
  auto opt = [&](const char* k) { return sp.contains(k) ? std::optional<double>(sp[k].get<double>()) : std::nullopt; };
  s += cell(opt("selective_over_swarp"), 3);
  for (const auto& c : cols) {
    const RunSummary* r = find_run(d.runs, c);
    s += cell(r ? r->fps() : std::nullopt, 4);
  }
  s += cell(opt("selective_ms_over_fplan_ms"), 3);
  return s +
         "</tr></tbody><caption>Frames per second from the median frame time (thesis Table 3.2 "
         "form); the speed-up is Selective's FPS over SWARP's.</caption></table>";
}

bool any_value(const std::vector<RunSummary>& runs, const std::string& key) {
  return std::any_of(runs.begin(), runs.end(), [&](const RunSummary& r) { return r.value(key).has_value(); });
}

std::string quality_table(const ReportData& d) {
  std::vector<std::string> cols = {"Method",      "Solver",     "PSNR dB",   "SSIM",   "PSNR masked",
                                   "SSIM masked", "Coverage %", "ms median", "ms p95", "FPS"};
  std::vector<std::string> extra;
  for (const char* k : {"psnr_color_fit", "ssim_color_fit"})
    if (any_value(d.runs, k)) extra.push_back(k);
  for (const auto& g : material_group_names())
    if (any_value(d.runs, "psnr_" + g)) extra.push_back("psnr_" + g);
  for (const char* k : {"depth_abs_rel", "depth_within_1pct", "depth_within_5pct"})
    if (any_value(d.runs, k)) extra.push_back(k);
  for (const auto& e : extra) cols.push_back(e);
  cols.push_back("Pareto");
  std::string s = "<table id=\"quality\">" + header_row(cols) + "<tbody>";
  for (const auto& r : d.runs) {
    s += "<tr><td>" + html_escape(r.name) + "</td><td>" + html_escape(r.solver) + "</td>";
    s += cell(r.value("psnr")) + cell(r.value("ssim")) + cell(r.value("psnr_masked")) + cell(r.value("ssim_masked"));
    const auto cov = r.value("coverage");
    s += cell(cov ? std::optional<double>(100 * *cov) : std::nullopt);
    s += cell(r.value("frame_ms_median")) + cell(r.value("frame_ms_p95")) + cell(r.fps());
    for (const auto& e : extra) s += cell(r.value(e));
    s += std::string("<td>") + (r.on_front ? "yes" : "") + "</td></tr>";
  }
  return s +
         "</tbody><caption>Means over the held-out frames; masked values on covered pixels only, "
         "per-material PSNR from the ground-truth material maps.</caption></table>";
}

// Where each method's frame time goes: the CPU's stages and the GL's own time.
std::string stage_table(const ReportData& d) {
  std::string s = "<table id=\"stages\">" +
                  header_row({"Method", "frame ms", "CPU ms", "warp ms", "upload ms", "submit ms", "GPU ms",
                              "GPU ms p95", "prepare ms / view"}) +
                  "<tbody>";
  for (const auto& r : d.runs) {
    s += "<tr><td>" + html_escape(r.name) + "</td>";
    for (const char* k : {"frame_ms_median", "cpu_ms_median", "warp_ms_median", "upload_ms_median", "submit_ms_median",
                          "gpu_ms_median", "gpu_ms_p95", "prepare_ms_per_view"})
      s += cell(r.value(k));
    s += "</tr>";
  }
  return s +
         "</tbody><caption>Medians over the timed renders. CPU = warp (patches and SWARP solves) + upload + "
         "submit (issuing the draws); GPU = the GL's own time (GL_TIME_ELAPSED queries), which overlaps the "
         "CPU's when frames are not synced; prepare = the SWARP systems built once per view before the "
         "first frame.</caption></table>";
}

std::string name_list(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + html_escape(n);
  return s.empty() ? "none" : s;
}

// Raw and colour-fitted PSNR per view group: on real photos exposure and
// content no training view saw decide the score, and this table says how much.
std::string view_group_table(const ReportData& d) {
  std::string s =
      "<p>Interpolated (training views on both sides along the capture): " + name_list(*d.views_interpolated) +
      ". Extrapolated: " + name_list(*d.views_extrapolated) + ".</p>";
  s += "<table id=\"view-groups\">" +
       header_row({"Method", "PSNR interpolated", "PSNR extrapolated", "colour-fit interpolated",
                   "colour-fit extrapolated", "geometry %", "seen by >= 2 %", "PSNR seen >= 2",
                   "colour-fit seen >= 2"}) +
       "<tbody>";
  for (const auto& r : d.runs) {
    s += "<tr><td>" + html_escape(r.name) + "</td>";
    for (const char* k :
         {"psnr_interpolated", "psnr_extrapolated", "psnr_color_fit_interpolated", "psnr_color_fit_extrapolated"})
      s += cell(r.value(k));
    for (const char* k : {"geometry_share", "seen2_share"}) {
      const auto v = r.value(k);
      s += cell(v ? std::optional<double>(100 * *v) : std::nullopt);
    }
    s += cell(r.value("psnr_seen2")) + cell(r.value("psnr_seen2_color_fit")) + "</tr>";
  }
  return s +
         "</tbody><caption>Mean PSNR (dB) per group of held-out views, raw and after a per-channel affine "
         "colour fit of each render to its photo; geometry: share of pixels with a surface (truth, render "
         "depth or splatted training points); seen by >= 2: share of pixels whose surface at least two "
         "training views see, and the PSNR on those pixels.</caption></table>";
}

struct Range {
  double lo = 0, hi = 1;
};

// Padded so single points and equal values still get a non-degenerate axis.
Range padded_range(const std::vector<double>& v) {
  Range r{*std::min_element(v.begin(), v.end()), *std::max_element(v.begin(), v.end())};
  const double pad = r.hi > r.lo ? 0.1 * (r.hi - r.lo) : 0.1 * std::abs(r.lo) + 1.0;
  return {r.lo - pad, r.hi + pad};
}

std::string num(double v) { return format_number(v, 6); }

// Enough significant digits that neighbouring ticks of a narrow range differ.
int tick_digits(const Range& r) {
  const double span = r.hi - r.lo, mag = std::max(std::abs(r.lo), std::abs(r.hi));
  if (!(span > 0) || !(mag > 0)) return 3;
  return 2 + std::max(1, static_cast<int>(std::ceil(std::log10(mag / span * 4))));
}

}  // namespace

std::string scatter_svg(const std::vector<RunSummary>& runs) {
  constexpr double W = 560, H = 360, L = 60, R = 20, T = 20, B = 45;
  std::vector<std::size_t> idx;
  std::vector<double> xs, ys;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto x = runs[i].value("frame_ms_median"), y = runs[i].value("psnr");
    if (!x || !y || !std::isfinite(*x) || !std::isfinite(*y)) continue;
    idx.push_back(i);
    xs.push_back(*x);
    ys.push_back(*y);
  }
  std::string s = "<svg id=\"scatter\" width=\"" + num(W) + "\" height=\"" + num(H) + "\" viewBox=\"0 0 " + num(W) +
                  " " + num(H) + "\" role=\"img\"><title>frame time vs PSNR</title>";
  if (idx.empty()) return s + "<text x=\"20\" y=\"40\">no run has both a frame time and a PSNR</text></svg>";
  const Range rx = padded_range(xs), ry = padded_range(ys);
  auto px = [&](double x) { return L + (x - rx.lo) / (rx.hi - rx.lo) * (W - L - R); };
  auto py = [&](double y) { return H - B - (y - ry.lo) / (ry.hi - ry.lo) * (H - T - B); };
  s += "<line class=\"axis\" x1=\"" + num(L) + "\" y1=\"" + num(H - B) + "\" x2=\"" + num(W - R) + "\" y2=\"" +
       num(H - B) + "\"/><line class=\"axis\" x1=\"" + num(L) + "\" y1=\"" + num(T) + "\" x2=\"" + num(L) + "\" y2=\"" +
       num(H - B) + "\"/>";
  const int dx = tick_digits(rx), dy = tick_digits(ry);
  for (int k = 0; k <= 4; ++k) {
    const double x = rx.lo + (rx.hi - rx.lo) * k / 4, y = ry.lo + (ry.hi - ry.lo) * k / 4;
    s += "<text x=\"" + num(px(x)) + "\" y=\"" + num(H - B + 15) + "\" text-anchor=\"middle\">" + format_number(x, dx) +
         "</text>";
    s += "<text x=\"" + num(L - 6) + "\" y=\"" + num(py(y) + 4) + "\" text-anchor=\"end\">" + format_number(y, dy) +
         "</text>";
  }
  s += "<text x=\"" + num((L + W - R) / 2) + "\" y=\"" + num(H - 8) +
       "\" text-anchor=\"middle\">frame time, median (ms) &rarr; lower is faster</text>";
  s += "<text transform=\"translate(14 " + num((T + H - B) / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">PSNR (dB) &rarr; higher is better</text>";
  std::vector<std::pair<double, double>> front;
  for (std::size_t k = 0; k < idx.size(); ++k)
    if (runs[idx[k]].on_front) front.emplace_back(xs[k], ys[k]);
  std::sort(front.begin(), front.end());
  if (front.size() > 1) {
    s += "<polyline class=\"frontline\" points=\"";
    for (const auto& [x, y] : front) s += num(px(x)) + "," + num(py(y)) + " ";
    s += "\"/>";
  }
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const RunSummary& r = runs[idx[k]];
    s += "<circle class=\"" + std::string(r.on_front ? "front" : "other") + "\" cx=\"" + num(px(xs[k])) + "\" cy=\"" +
         num(py(ys[k])) + "\" r=\"5\"><title>" + html_escape(r.name) + ": " + format_number(xs[k], 4) + " ms, " +
         format_number(ys[k], 4) + " dB</title></circle>";
    // Names of points in the right half go to their left, so they stay inside the plot.
    const bool right = px(xs[k]) > W / 2;
    s += "<text x=\"" + num(px(xs[k]) + (right ? -7 : 7)) + "\" y=\"" + num(py(ys[k]) - 6) + "\" text-anchor=\"" +
         (right ? "end" : "start") + "\">" + html_escape(r.name) + "</text>";
  }
  return s + "</svg>";
}

namespace {

std::string figure(const std::string& uri, const std::string& caption) {
  if (uri.empty()) return "<figure><figcaption>" + html_escape(caption) + " (no image)</figcaption></figure>";
  return "<figure><img src=\"" + uri + "\" alt=\"" + html_escape(caption) + "\"><figcaption>" + html_escape(caption) +
         "</figcaption></figure>";
}

std::string lookup(const std::map<std::string, std::string>& m, const std::string& k) {
  const auto it = m.find(k);
  return it == m.end() ? std::string() : it->second;
}

std::string strips(const ReportData& d, const HtmlImages& im) {
  std::string s;
  auto in = [](const std::optional<std::vector<std::string>>& g, const std::string& v) {
    return g && std::find(g->begin(), g->end(), v) != g->end();
  };
  for (const auto& v : d.views) {
    const std::string tag = in(d.views_interpolated, v)   ? " (interpolated)"
                            : in(d.views_extrapolated, v) ? " (extrapolated)"
                                                          : "";
    s += "<h3>" + html_escape(v) + tag + "</h3><div class=\"strip\" data-view=\"" + html_escape(v) + "\">";
    s += figure(lookup(im.reference, v), "ground truth");
    for (std::size_t i = 0; i < d.runs.size(); ++i) {
      if (i < im.renders.size()) s += figure(lookup(im.renders[i], v), d.runs[i].name);
      if (i < im.errors.size()) s += figure(lookup(im.errors[i], v), d.runs[i].name + " error");
    }
    s += "</div>";
  }
  return s;
}

std::string preprocess_table(const ReportData& d) {
  std::string s =
      "<table><thead><tr><th>node type</th><th>node</th><th>s per view</th><th>s</th>"
      "<th>peak RSS MB</th></tr></thead><tbody>";
  for (const auto& [type, p] : d.preprocess.items()) {
    char b[160];
    std::snprintf(b, sizeof b, "<td>%.3f</td><td>%.2f</td><td>%.0f</td>", p.value("seconds_per_view", 0.0),
                  p.value("seconds", 0.0), p.value("peak_rss_mb", 0.0));
    s += "<tr><td>" + html_escape(type) + "</td><td>" + html_escape(p.value("node", std::string())) + "</td>" + b +
         "</tr>";
  }
  return s + "</tbody></table>";
}

std::string json_cell(const json& v) {
  if (v.is_number()) return "<td>" + format_number(v.get<double>(), 4) + "</td>";
  if (v.is_boolean()) return std::string("<td>") + (v.get<bool>() ? "yes" : "no") + "</td>";
  if (v.is_string()) return "<td>" + html_escape(v.get<std::string>()) + "</td>";
  return "<td>&ndash;</td>";
}

// A metrics table as it is, less the columns named in `skip`.
std::string metrics_table(const data::MetricsTable& t, const std::string& id, const std::string& skip) {
  std::vector<std::string> cols;
  for (const auto& c : t.columns)
    if (c != skip) cols.push_back(c);
  std::string s = "<table id=\"" + id + "\">" + header_row(cols) + "<tbody>";
  for (const auto& row : t.rows) {
    s += "<tr>";
    for (std::size_t i = 0; i < t.columns.size() && i < row.size(); ++i)
      if (t.columns[i] != skip) s += json_cell(row[i]);
    s += "</tr>";
  }
  return s + "</tbody></table>";
}

// A summary's figures as `key`.<figure> rows, the caption, then its notes.
std::string figures(const ObjectsSummary& o, const std::string& key, const std::string& caption) {
  std::string s = "<table id=\"" + key + "\">" + header_row({"Figure", "Value"}) + "<tbody>";
  for (const auto& [k, v] : o.values.items())
    s += "<tr><td>" + key + "." + html_escape(k) + "</td>" + json_cell(json::parse(v.dump())) + "</tr>";
  s += "</tbody><caption>" + caption + "</caption></table>\n";
  if (!o.notes.empty()) {
    s += "<ul class=\"notes\">";
    for (const auto& n : o.notes) s += "<li>" + html_escape(n) + "</li>";
    s += "</ul>\n";
  }
  return s;
}

std::string objects_section(const ObjectsSummary& o, const HtmlImages& im) {
  std::string s = figures(o, "objects",
                          "Shares (AP, precision, recall, top-k, within10, flip share) are fractions; errors in "
                          "degrees or percent of the true length, scale or dimensions; &ndash;: undefined.");
  if (!o.per_view.rows.empty()) s += "<h3>Per view</h3>" + metrics_table(o.per_view, "objects-per-view", "") + "\n";
  if (!o.per_car.rows.empty()) s += "<h3>Per car</h3>" + metrics_table(o.per_car, "objects-per-car", "crop") + "\n";
  if (!im.object_crops.empty()) {
    s += "<p>Per car: the photo with the chain's box (green) and the true box (white), the retrieved model's "
         "render, the posed model's projected outline (red).</p><div class=\"strip\">";
    for (const auto& [caption, uri] : im.object_crops) s += figure(uri, caption);
    s += "</div>\n";
  }
  return s;
}

std::string cars_section(const ObjectsSummary& o) {
  std::string s = figures(o, "cars",
                          "IoU of the model's silhouette with the car's true pixels (mean over cars of the mean "
                          "over views), at the initial and the aligned pose and of the morphed hull; errors in degrees "
                          "or percent of the true length; &ndash;: undefined.");
  if (!o.per_car.rows.empty()) s += "<h3>Per car</h3>" + metrics_table(o.per_car, "cars-per-car", "") + "\n";
  return s;
}

std::string depth_section(const ObjectsSummary& o, const HtmlImages& im) {
  std::string s = figures(o, "depth",
                          "Depth errors (median relative, over pixels with depth and truth) before and after "
                          "correction, on all pixels and on those labelled missing or extra occluder; recall and "
                          "precision of the labels against the classes the truth gives; PSNR of Selective without "
                          "and with the correction.");
  if (!o.per_view.rows.empty())
    s += "<h3>Confusion (pixels)</h3>" + metrics_table(o.per_view, "depth-confusion", "") + "\n";
  if (!im.depth_maps.empty()) {
    s += "<p>Labels (left) beside the true classes (right): grey reconstructed, green missing occluder, blue "
         "extra occluder, red no geometry.</p><div class=\"strip\">";
    for (const auto& [view, uri] : im.depth_maps) s += figure(uri, view);
    s += "</div>\n";
  }
  return s;
}

}  // namespace

std::string report_html(const ReportData& d, const HtmlImages& im) {
  std::string s = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>ibrflow report: " +
                  html_escape(d.scene) + "</title><style>" + kStyle + "</style></head><body>\n";
  s += "<h1>ibrflow report: " + html_escape(d.scene) + "</h1><p>" + std::to_string(d.views.size()) +
       " held-out views, " + std::to_string(d.runs.size()) + " method runs.</p>\n";
  if (!d.tuning.empty()) s += "<p class=\"tuning\"><b>Tuning:</b> " + html_escape(d.tuning) + "</p>\n";
  if (d.timing.value("mixed", false))
    s += "<p class=\"mixed\" style=\"color:#b00;font-weight:bold\">Frame times of different runs or machines "
         "(allow_mixed_timing): they do not compare. " +
         html_escape(d.timing.value("message", std::string())) + "</p>\n";
  else if (d.timing.contains("run_id"))
    s += "<p>Frame times measured in run " + html_escape(d.timing.value("run_id", std::string())) + " on " +
         html_escape(d.timing.value("host", std::string())) + " (" +
         html_escape(d.timing.value("gl_renderer", std::string())) + ").</p>\n";
  if (d.labels) s += "<h2>Label proportions</h2>" + label_table(*d.labels) + "\n";
  s += "<h2>Frame rates and speed-up</h2>" + frame_rate_table(d) + "\n";
  s += "<h2>Where the time goes</h2>" + stage_table(d) + "\n";
  s += "<h2>Quality</h2>" + quality_table(d) + "\n";
  if (d.views_interpolated && d.views_extrapolated)
    s += "<h2>Interpolated and extrapolated views</h2>" + view_group_table(d) + "\n";
  if (!d.preprocess.empty()) s += "<h2>Preprocessing</h2>" + preprocess_table(d) + "\n";
  if (d.objects) s += "<h2>Cars: detection, retrieval, pose</h2>" + objects_section(*d.objects, im);
  if (d.cars) s += "<h2>Cars: multi-view alignment</h2>" + cars_section(*d.cars);
  if (d.depth) s += "<h2>Depth errors and correction</h2>" + depth_section(*d.depth, im);
  // A summary's figures and its table (per view, or per material).
  auto summary = [&](const std::optional<ObjectsSummary>& o, const std::string& title, const std::string& key,
                     const std::string& caption, const std::string& table_title, const std::string& table_id) {
    if (!o) return;
    s += "<h2>" + title + "</h2>" + figures(*o, key, caption);
    if (!o->per_view.rows.empty())
      s += "<h3>" + table_title + "</h3>" + metrics_table(o->per_view, table_id, "") + "\n";
  };
  summary(d.floor, "Floor plane", "floor",
          "found: a plane within max_tilt of the cameras' up below them; superpixels: share of the training views' "
          "superpixels given samples on it.",
          "Per view", "floor-per-view");
  summary(d.plane_depth, "Depth of the planes", "plane_depth",
          "The depth the selective renderers draw at the training views against the truth, per material: covered "
          "(share of true surface pixels with a depth), median relative error, within (share within tolerance, a "
          "pixel without depth counting as wrong).",
          "Per material", "plane-depth-per-material");
  summary(d.color, "Colour harmonization", "color",
          "Multi-view colour difference: the mean absolute difference (0-255 levels, over channels) between the "
          "colours two training views show of one reconstructed point, before and after the per-view maps; p95 "
          "over the pairs.",
          "Per view", "color-per-view");
  s += "<h2>Speed and quality</h2><p>Median frame time against PSNR; red points are on the Pareto front "
       "(no other run is both faster and better).</p>" +
       scatter_svg(d.runs) + "\n";
  if (!im.label_maps.empty()) {
    s += "<h2>Label maps</h2><p>Dark red FPLAN, medium red PLAN, blue SWARP, black none.</p><div class=\"labelmaps\">";
    for (const auto& [view, uri] : im.label_maps) s += figure(uri, view);
    s += "</div>\n";
  }
  s += "<h2>Held-out views</h2><p>Ground truth, each method, and its error heat map (turbo colour map, "
       "blue no error, red at the metrics' heat_max and above).</p>\n" +
       strips(d, im);
  return s + "\n</body></html>\n";
}

}  // namespace ibrflow::eval
