#include "ibrflow/depth_errors/evaluate.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/depth_errors/proxy_depth.h"
#include "ibrflow/node.h"
#include "ibrflow/param_table.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>

namespace ibrflow::depth_errors {
namespace {

DepthErrorStats stats(std::vector<float> rel) {
  DepthErrorStats s;
  s.pixels = static_cast<long>(rel.size());
  if (rel.empty()) return s;
  long w1 = 0, w5 = 0;
  for (float r : rel) w1 += r <= 0.01f, w5 += r <= 0.05f;
  std::nth_element(rel.begin(), rel.begin() + static_cast<long>(rel.size() / 2), rel.end());
  s.median_rel = rel[rel.size() / 2];
  s.within_1pct = static_cast<double>(w1) / static_cast<double>(rel.size());
  s.within_5pct = static_cast<double>(w5) / static_cast<double>(rel.size());
  return s;
}

struct EvalParams {
  double tolerance = 0.05;
};

const ParamTable<EvalParams>& eval_table() {
  static const auto t = ParamTable<EvalParams>().number(
      "tolerance", &EvalParams::tolerance, 1e-4, 1.0, "fraction",
      "checked depth within this fraction of the true depth is 'reconstructed'; farther is missing or extra occluder");
  return t;
}

void put(data::Metrics& m, const std::string& prefix, const DepthErrorStats& s) {
  m.set(prefix + "pixels", static_cast<double>(s.pixels));
  m.set(prefix + "median_rel_error", s.median_rel);
  m.set(prefix + "within_1pct", s.within_1pct);
  m.set(prefix + "within_5pct", s.within_5pct);
}

// Depth maps by view name, at the labels' size, against the truth: all
// pixels and those the labels flagged.
std::pair<DepthErrorStats, DepthErrorStats> score_depth(const data::FeatureSet& f,
                                                        const std::map<std::string, cv::Mat>& depth_of,
                                                        const data::Truth& truth) {
  std::map<std::string, const data::TruthView*> truth_of;
  for (const auto& t : truth.views) truth_of[t.name] = &t;
  std::vector<float> all, flagged;
  for (const auto& v : f.views) {
    const auto t = truth_of.find(v.name);
    const auto d = depth_of.find(v.name);
    if (t == truth_of.end() || t->second->depth.empty() || d == depth_of.end()) continue;
    for (int y = 0; y < v.map.rows; ++y)
      for (int x = 0; x < v.map.cols; ++x) {
        const float z = d->second.at<float>(y, x), tz = truth_at(t->second->depth, x, y, v.map.cols, v.map.rows);
        if (!(z > 0) || !(tz > 0)) continue;
        const float rel = std::abs(z - tz) / tz;
        all.push_back(rel);
        const int l = static_cast<int>(v.map.ptr<float>(y)[static_cast<std::ptrdiff_t>(x) * f.channels]);
        if (l == kMissingOccluder || l == kExtraOccluder) flagged.push_back(rel);
      }
  }
  return {stats(std::move(all)), stats(std::move(flagged))};
}

// The depth the renderers draw after a correction (planes_after, synthesized
// superpixels included).
std::map<std::string, cv::Mat> depth_after_correction(NodeContext& ctx, const data::FeatureSet& f) {
  for (const char* port : {"scene", "superpixels"})
    if (!ctx.has_input(port)) throw NodeError(std::string("input 'planes_after' needs input '") + port + "' too");
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(ctx.input("scene")); });
  const std::vector<data::PlaneView> planes =
      read_input("planes_after", [&] { return data::read_planes(ctx.input("planes_after")); });
  const Artifact& spa = ctx.input("superpixels");
  const std::map<std::string, int> sp_index =
      read_input("superpixels", [&] { return data::superpixel_view_index(spa); });
  std::map<std::string, const data::PlaneView*> plane_of;
  for (const auto& p : planes) plane_of[p.name] = &p;
  std::map<std::string, const data::Camera*> camera_of;
  for (const auto& c : scene.cameras) camera_of[c.name] = &c;
  std::map<std::string, cv::Mat> out;
  for (const auto& v : f.views) {
    const auto c = camera_of.find(v.name);
    const auto p = plane_of.find(v.name);
    const auto sp = sp_index.find(v.name);
    if (c == camera_of.end() || p == plane_of.end() || sp == sp_index.end())
      throw NodeError("view '" + v.name +
                      "' of input 'errors' is missing from input 'scene', 'planes_after' or "
                      "'superpixels'");
    const cv::Mat labels = read_input("superpixels", [&] { return data::read_superpixel_labels(spa, sp->second); });
    out[v.name] = plane_depth(*c->second, v.camera, labels, *p->second, true);
  }
  return out;
}

// The learned refinement's depth (ibr.depth.refine), channel 0.
std::map<std::string, cv::Mat> refined_depth(NodeContext& ctx, const data::FeatureSet& f) {
  const data::FeatureSet r = read_input("refined", [&] { return data::read_features(ctx.input("refined")); });
  if (r.kind != "refined_depth" || r.channels < 1)
    throw NodeError("input 'refined': features of kind '" + r.kind + "', not ibr.depth.refine's 'refined_depth'");
  std::map<std::string, cv::Mat> out;
  for (const auto& v : r.views) {
    cv::Mat d;
    cv::extractChannel(v.map, d, 0);
    out[v.name] = d;
  }
  for (const auto& v : f.views) {
    const auto it = out.find(v.name);
    if (it != out.end() && it->second.size() != v.map.size())
      throw NodeError("input 'refined': view '" + v.name + "' is not the size of the labels");
  }
  return out;
}

// The label map beside the true classes, for the report (BGR; grey
// reconstructed, green missing occluder, blue extra occluder, red no
// geometry, as the node's previews), 2x enlarged.
cv::Mat classes_beside_truth(const data::FeatureView& v, int channels, const cv::Mat& T, double tolerance) {
  static const cv::Vec3b colour[kErrorLabels] = {{150, 150, 150}, {60, 220, 60}, {230, 120, 40}, {40, 40, 230}};
  const int W = v.map.cols, H = v.map.rows;
  cv::Mat out(H, 2 * W + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float* px = v.map.ptr<float>(y) + static_cast<std::ptrdiff_t>(x) * channels;
      const int l = std::clamp(static_cast<int>(px[0]), 0, kErrorLabels - 1);
      out.at<cv::Vec3b>(y, x) = colour[l];
      out.at<cv::Vec3b>(y, W + 4 + x) = colour[true_class(px[4], truth_at(T, x, y, W, H), tolerance)];
    }
  cv::resize(out, out, {}, 2, 2, cv::INTER_NEAREST);
  return out;
}

// The first views' maps (a report shows a few, not every view).
constexpr std::size_t kReportMaps = 4;

void run(NodeContext& ctx) {
  const EvalParams p = eval_table().read(ctx.params());
  const data::FeatureSet f = read_input("errors", [&] { return data::read_features(ctx.input("errors")); });
  const data::Truth truth = read_input("truth", [&] {
    return data::read_truth(ctx.input("truth"), {true, false, false, false});
  });
  ErrorScore s;
  try {
    s = score_errors(f, truth, p.tolerance);
  } catch (const data::DataError& e) {
    throw NodeError(std::string("input 'errors': ") + e.what());
  }
  if (s.views == 0) throw NodeError("no view of input 'errors' is in input 'truth' (matched by name)");
  data::Metrics m;
  for (int l = 0; l < kErrorLabels; ++l) {
    m.set(std::string("precision_") + label_name(l), s.precision[static_cast<std::size_t>(l)]);
    m.set(std::string("recall_") + label_name(l), s.recall[static_cast<std::size_t>(l)]);
  }
  put(m, "abs_error_all_", s.all);
  put(m, "abs_error_flagged_", s.flagged);
  m.set("views", s.views);
  data::MetricsTable& t = m.table("confusion");
  t.columns = {"true class"};
  for (int l = 0; l < kErrorLabels; ++l) t.columns.push_back(std::string("labelled ") + label_name(l));
  for (int a = 0; a < kErrorLabels; ++a) {
    std::vector<json> row = {label_name(a)};
    for (int b = 0; b < kErrorLabels; ++b)
      row.push_back(s.confusion[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)]);
    t.rows.push_back(std::move(row));
  }
  // The report's depth.* keys (ibr.eval.report copies this meta).
  json depth = {{"abs_error_before", s.all.median_rel},
                {"flagged_abs_error_before", s.flagged.median_rel},
                {"recall_missing_occluder", s.recall[kMissingOccluder]},
                {"precision_missing_occluder", s.precision[kMissingOccluder]},
                {"recall_extra_occluder", s.recall[kExtraOccluder]},
                {"precision_extra_occluder", s.precision[kExtraOccluder]},
                {"recall_no_geometry", s.recall[kNoGeometry]}};
  if (ctx.has_input("planes_after")) {
    const auto [all, flagged] = score_depth(f, depth_after_correction(ctx, f), truth);
    put(m, "abs_error_after_all_", all);
    put(m, "abs_error_after_flagged_", flagged);
    depth["abs_error_after"] = all.median_rel;
    depth["flagged_abs_error_after"] = flagged.median_rel;
  }
  if (ctx.has_input("refined")) {
    const auto [all, flagged] = score_depth(f, refined_depth(ctx, f), truth);
    put(m, "abs_error_learned_all_", all);
    put(m, "abs_error_learned_flagged_", flagged);
    depth["learned_abs_error_after"] = all.median_rel;
    depth["learned_flagged_abs_error_after"] = flagged.median_rel;
  }
  for (const auto& [port, key] :
       {std::pair{"metrics_without", "psnr_without_correction"}, std::pair{"metrics_with", "psnr_with_correction"}})
    if (ctx.has_input(port)) {
      const data::Metrics r = read_input(port, [&] { return data::read_metrics(ctx.input(port)); });
      const auto psnr = r.get("psnr");
      if (!psnr) throw NodeError(std::string("input '") + port + "' has no 'psnr': link an ibr.eval.metrics output");
      m.set(key, *psnr);
      depth[key] = *psnr;
    }
  ArtifactWriter& w = ctx.output("metrics");
  data::write_metrics(w, m);
  json maps = json::array();
  {
    std::map<std::string, const data::TruthView*> truth_of;
    for (const auto& t : truth.views) truth_of[t.name] = &t;
    for (const auto& v : f.views) {
      if (maps.size() >= kReportMaps) break;
      const auto t = truth_of.find(v.name);
      if (t == truth_of.end() || t->second->depth.empty()) continue;
      const std::string file = "classes_" + std::to_string(maps.size()) + ".png";
      if (!cv::imwrite(w.path(file).string(), classes_beside_truth(v, f.channels, t->second->depth, p.tolerance)))
        throw NodeError("cannot write " + w.path(file).string());
      maps.push_back({{"view", v.name}, {"file", file}});
    }
  }
  w.meta()["class_maps"] = maps;
  w.meta()["depth"] = depth;
}

}  // namespace

float truth_at(const cv::Mat& T, int x, int y, int w, int h) {
  const int tx = std::min(static_cast<int>((x + 0.5) * T.cols / w), T.cols - 1);
  const int ty = std::min(static_cast<int>((y + 0.5) * T.rows / h), T.rows - 1);
  return T.at<float>(ty, tx);
}

int true_class(float depth, float truth, double tolerance) {
  if (!(depth > 0)) return kNoGeometry;
  if (!(truth > 0)) return kExtraOccluder;
  if (std::abs(depth - truth) <= tolerance * truth) return kReconstructed;
  return depth > truth ? kMissingOccluder : kExtraOccluder;
}

ErrorScore score_errors(const data::FeatureSet& f, const data::Truth& truth, double tolerance) {
  if (f.kind != "depth_errors" || f.channels < 5)
    throw data::DataError("features of kind '" + f.kind + "' with " + std::to_string(f.channels) +
                          " channels, not 'depth_errors' with 5");
  std::map<std::string, const data::TruthView*> by_name;
  for (const auto& v : truth.views) by_name[v.name] = &v;
  ErrorScore s;
  std::vector<float> all, flagged;
  for (const auto& v : f.views) {
    const auto it = by_name.find(v.name);
    if (it == by_name.end() || it->second->depth.empty()) continue;
    const cv::Mat& T = it->second->depth;
    ++s.views;
    for (int y = 0; y < v.map.rows; ++y)
      for (int x = 0; x < v.map.cols; ++x) {
        const float* px = v.map.ptr<float>(y) + static_cast<std::ptrdiff_t>(x) * f.channels;
        const int predicted = std::clamp(static_cast<int>(px[0]), 0, kErrorLabels - 1);
        const float z = px[4], t = truth_at(T, x, y, v.map.cols, v.map.rows);
        ++s.confusion[static_cast<std::size_t>(true_class(z, t, tolerance))][static_cast<std::size_t>(predicted)];
        if (z > 0 && t > 0) {
          const float rel = std::abs(z - t) / t;
          all.push_back(rel);
          if (predicted == kMissingOccluder || predicted == kExtraOccluder) flagged.push_back(rel);
        }
      }
  }
  for (int l = 0; l < kErrorLabels; ++l) {
    long labelled = 0, actual = 0;
    for (int k = 0; k < kErrorLabels; ++k)
      labelled += s.confusion[static_cast<std::size_t>(k)][static_cast<std::size_t>(l)],
          actual += s.confusion[static_cast<std::size_t>(l)][static_cast<std::size_t>(k)];
    const double hit = static_cast<double>(s.confusion[static_cast<std::size_t>(l)][static_cast<std::size_t>(l)]);
    s.precision[static_cast<std::size_t>(l)] = labelled ? hit / static_cast<double>(labelled) : -1;
    s.recall[static_cast<std::size_t>(l)] = actual ? hit / static_cast<double>(actual) : -1;
  }
  s.all = stats(std::move(all));
  s.flagged = stats(std::move(flagged));
  return s;
}

void register_depth_errors_eval_node(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.eval.depth_errors", 2)
          .label("Score depth-error labels")
          .category("eval")
          .doc("The labels of ibr.depth.errors against a synthetic scene's truth: each label pixel's true "
               "class from its checked depth and the true depth (within `tolerance`: reconstructed; "
               "behind the true surface: missing occluder; in front of it or on the sky: extra "
               "occluder; none: no geometry). Output: precision and recall per class, the confusion "
               "table, and the checked depth's error (median relative, share within 1 % and 5 %) on all "
               "pixels and on those labelled missing or extra occluder; with planes_after, the same for the depth "
               "after correction; with the two renders' metrics, their PSNR. Its meta 'depth' is what "
               "ibr.eval.report writes as report.json depth.*. (ibr.eval.depth scores the stereo's depth "
               "maps.)")
          .input("errors", DataType::Features, "the labels (ibr.depth.errors)")
          .input("truth", DataType::DepthMaps, "the scene's truth (ibr.scene.synthetic, ibr.scene.assets)")
          .input("scene", DataType::Scene, "optional, with planes_after: the views", false)
          .input("superpixels", DataType::Superpixels, "optional, with planes_after: their superpixels", false)
          .input("planes_after", DataType::Planes,
                 "optional: the planes after ibr.depth.correct and a second synthesis, scored the same way", false)
          .input("refined", DataType::Features,
                 "optional: the learned refinement (ibr.depth.refine), scored the same way (depth.learned_*)", false)
          .input("metrics_without", DataType::Metrics,
                 "optional: ibr.eval.metrics of the renders without correction (depth.psnr_without_correction)", false)
          .input("metrics_with", DataType::Metrics,
                 "optional: ibr.eval.metrics of the renders with correction (depth.psnr_with_correction)", false)
          .output("metrics", DataType::Metrics, "precision_<class>, recall_<class>, abs_error_*, confusion")
          .params(eval_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::depth_errors
