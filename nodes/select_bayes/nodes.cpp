#include "ibrflow/select_bayes/nodes.h"

#include "ibrflow/data/labels.h"
#include "ibrflow/data/view_inputs.h"
#include "ibrflow/select_bayes/report.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <mutex>
#include <stdexcept>

namespace ibrflow {
namespace select_bayes {

namespace {
constexpr double kTiny = 1e-12, kHuge = 1e12;
}  // namespace

const ParamTable<BayesParams>& param_table() {
  using P = BayesParams;
  static const auto t =
      ParamTable<P>()
          .number("neighbours", &P::neighbours, 0, 10000, "views",
                  "views a superpixel is scored in: the nearest by camera centre that look the same "
                  "way (positive viewing-direction dot); 0 = all of them")
          .number("window", &P::window, 1, 1000000, "views",
                  "views labelled at a time: a window prepares its views and their neighbour views, "
                  "then frees them. Larger windows prepare fewer neighbours twice, smaller ones hold "
                  "less memory (about 21 MB per prepared view at 640x480); the labels are the same")
          .no_invalidate()
          .number("sigma_geom", &P::sigma_geom, kTiny, kHuge, "px",
                  "sigma of the Gaussian on the re-projection error of a real sample (Eq. 3.14)")
          .group("likelihood")
          .number("sigma_photo_planar", &P::sigma_photo_planar, kTiny, kHuge, "MSE (8-bit^2)",
                  "sigma2 of the Gaussian on the colour MSE for FPLAN and PLAN (Eq. 3.15)")
          .group("likelihood")
          .number("sigma_photo_swarp", &P::sigma_photo_swarp, kTiny, kHuge, "MSE (8-bit^2)",
                  "sigma2 for SWARP; larger than the planar one so that planar methods win when "
                  "both render well (3.4.2.4)")
          .group("likelihood")
          .choice("visibility", &P::visibility,
                  {{"occlusion", Visibility::Occlusion}, {"same_surface", Visibility::SameSurface}},
                  "depth test against a view's own reconstructed depth: occlusion = hidden only by "
                  "a surface nearer by more than the tolerance; same_surface = within the "
                  "tolerance on either side")
          .group("visibility")
          .number("visibility_tolerance", &P::visibility_tolerance, 0.0, 100.0, "fraction of depth",
                  "relative depth difference the visibility test allows")
          .group("visibility")
          .number("min_visible", &P::min_visible, 0.0, 1.0, "fraction",
                  "share of a superpixel's real samples (or, without any, of its pixels) that must "
                  "be visible for a view to score it; at least one always")
          .group("visibility")
          .number("pixel_stride", &P::pixel_stride, 1, 1024, "pixels",
                  "every n-th pixel of a superpixel enters the photometric MSE")
          .advanced()
          .number("min_mapped", &P::min_mapped, 0.0, 1.0, "fraction",
                  "share of the pixels a method must map inside a view; below it the method gets "
                  "the worst MSE there")
          .advanced()
          .choice("prior", &P::prior, {{"uniform", Prior::Uniform}, {"beta", Prior::Beta}},
                  "label prior: uniform (Eq. 3.17, as the thesis' experiments) or the Beta "
                  "planarity prior on PLAN (Eq. 3.16, PCA of the real samples)")
          .group("prior")
          .number(
              "beta_alpha1", [](P& p) -> double& { return p.beta.alpha1; }, 1.0, 1000.0, "shape",
              "alpha of the Beta density on w2/w1 (> 1 penalises line-like samples)")
          .group("prior")
          .enabled_if("prior", {"beta"})
          .number(
              "beta_beta1", [](P& p) -> double& { return p.beta.beta1; }, 1.0, 1000.0, "shape",
              "beta of the Beta density on w2/w1")
          .group("prior")
          .enabled_if("prior", {"beta"})
          .number(
              "beta_alpha2", [](P& p) -> double& { return p.beta.alpha2; }, 1.0, 1000.0, "shape",
              "alpha of the Beta density on w3/w2")
          .group("prior")
          .enabled_if("prior", {"beta"})
          .number(
              "beta_beta2", [](P& p) -> double& { return p.beta.beta2; }, 1.0, 1000.0, "shape",
              "beta of the Beta density on w3/w2 (> 1 favours flat samples)")
          .group("prior")
          .enabled_if("prior", {"beta"})
          .choice("solver", &P::solver,
                  {{"prefactored", warp::Solver::Prefactored}, {"per_frame", warp::Solver::PerFrame}},
                  "SWARP least squares: factor once per superpixel, or per target camera as the paper")
          .group("SWARP")
          .number(
              "grid", [](P& p) -> int& { return p.warp.grid; }, 2, warp::kMaxGrid, "vertices per side",
              "SWARP mesh resolution")
          .group("SWARP")
          .number(
              "shape_weight", [](P& p) -> double& { return p.warp.shape_weight; }, 0.0, 1e6, "weight",
              "SWARP shape-preserving term weight lambda_s")
          .group("SWARP")
          .number(
              "synthetic_weight", [](P& p) -> double& { return p.warp.synthetic_weight; }, 0.0, 1.0, "weight",
              "SWARP weight of synthetic depth samples relative to real ones")
          .group("SWARP");
  return t;
}

BayesParams params_from_json(const json& j) {
  try {
    const BayesParams p = param_table().read(j);
    check_params(p);  // what the declared ranges cannot express
    return p;
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
}

}  // namespace select_bayes

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Planes must list the same views, in the same order, as the depth samples.
void check_planes(const data::ViewInputs& in, const std::vector<data::PlaneView>& planes) {
  if (planes.size() != in.size())
    throw NodeError("input 'planes' has " + std::to_string(planes.size()) + " views but 'depth_samples' has " +
                    std::to_string(in.size()) + "; both must come from the same scene");
  for (std::size_t i = 0; i < planes.size(); ++i)
    if (planes[i].name != in.samples[i].name)
      throw NodeError("view " + std::to_string(i) + " is '" + in.samples[i].name + "' in input 'depth_samples' but '" +
                      planes[i].name + "' in 'planes'");
}

const cv::Mat& truth_materials(const select_bayes::MaterialTruth& t, const data::Camera& cam) {
  const auto it = t.by_view.find(cam.name);
  if (it == t.by_view.end())
    throw NodeError("view '" + cam.name + "' of input 'scene' has no material map in input 'truth'");
  if (it->second.cols != cam.width || it->second.rows != cam.height)
    throw NodeError("view '" + cam.name + "': the material map of input 'truth' is " + std::to_string(it->second.cols) +
                    "x" + std::to_string(it->second.rows) + " but the camera is " + std::to_string(cam.width) + "x" +
                    std::to_string(cam.height));
  return it->second;
}

// Every superpixel view's camera, matched by name, for the neighbour search.
std::vector<data::Camera> view_cameras(NodeContext& ctx) {
  const data::Scene scene = data::read_scene(ctx.input("scene"), {.points = false});
  std::map<std::string, const data::Camera*> by_name;
  for (const auto& c : scene.cameras) by_name.emplace(c.name, &c);
  const Artifact& sp = ctx.input("superpixels");
  std::vector<data::Camera> out;
  for (int i = 0, n = data::superpixel_view_count(sp); i < n; ++i) {
    const std::string name = data::superpixel_view_info(sp, i).name;
    const auto it = by_name.find(name);
    if (it == by_name.end())
      throw NodeError("superpixel view '" + name + "' is not a camera of input 'scene' (" +
                      std::to_string(scene.cameras.size()) + " cameras)");
    out.push_back(*it->second);
  }
  return out;
}

void run_bayes(NodeContext& ctx) {
  using namespace select_bayes;
  const auto start = Clock::now();
  const BayesParams p = params_from_json(ctx.params());
  // Views are labelled in windows of p.window: a window's views are scored
  // in their neighbour views, so it prepares [lo, hi), which holds those
  // too, and the other views stay cameras. Holding every view prepared took
  // 21 MB per view (6.5 GB at 300 views). A chunk is its views' windows.
  const std::vector<data::Camera> cams = view_cameras(ctx);
  const int n = static_cast<int>(cams.size());
  const auto own = ctx.item_range(n);
  const int b = own.first, e = own.second;
  // Each window reads its own views' planes: all of them, per chunk, made a
  // chunked run quadratic in views.
  int plane_views = 0;
  data::read_planes(ctx.input("planes"), 0, 0, &plane_views);
  if (plane_views != n)
    throw NodeError("input 'planes' has " + std::to_string(plane_views) + " views but 'superpixels' has " +
                    std::to_string(n) + "; both must come from the same scene");
  std::optional<MaterialTruth> truth;
  if (ctx.has_input("truth")) {
    try {
      truth = read_material_truth(ctx.input("truth"));
    } catch (const std::invalid_argument& err) {
      throw NodeError(err.what());
    }
  }
  const Artifact& scene = ctx.input("scene");
  std::vector<PreparedView> views(cams.size());
  const auto unprepare = [&](int g) {
    views[static_cast<std::size_t>(g)] = PreparedView{};
    views[static_cast<std::size_t>(g)].source.camera = cams[static_cast<std::size_t>(g)];
  };
  for (int g = 0; g < n; ++g) unprepare(g);
  std::vector<cv::Mat> segmentations(static_cast<std::size_t>(e - b));
  std::vector<std::vector<int>> materials(static_cast<std::size_t>(e - b));
  std::vector<data::LabelView> labels;
  double prepare_s = 0, label_s = 0;
  for (int wb = b; wb < e; wb += p.window) {
    const int we = std::min(e, wb + p.window);
    int lo = wb, hi = we;
    for (int j = wb; j < we; ++j)
      for (int k : neighbour_views(cams, j, p.neighbours)) lo = std::min(lo, k), hi = std::max(hi, k + 1);
    const auto prepare_start = Clock::now();
    const data::ViewInputs in = data::read_view_inputs(ctx, std::pair{lo, hi});
    const std::vector<data::PlaneView> planes = data::read_planes(ctx.input("planes"), lo, hi);
    check_planes(in, planes);
    data::for_each_view(ctx, in, "prepared", [&](int i, const data::SuperpixelView& v) {
      const auto ii = static_cast<std::size_t>(i);
      const int g = lo + i;  // the view's index among all
      const data::Camera& cam = in.scene.cameras[static_cast<std::size_t>(in.camera[ii])];
      const ViewInput vi{cam, v, in.samples[ii], planes[ii], data::read_scene_image(scene, cam)};
      views[static_cast<std::size_t>(g)] = prepare_view(vi, p);
      if (g < wb || g >= we) return;
      const auto o = static_cast<std::size_t>(g - b);
      segmentations[o] = v.labels;
      if (truth)
        materials[o] =
            majority_material(v.labels, static_cast<int>(v.superpixels.size()), truth_materials(*truth, cam));
    });
    prepare_s += seconds_since(prepare_start);
    const auto label_start = Clock::now();
    const double done = static_cast<double>(wb - b), share = static_cast<double>(we - wb), all = e - b;
    try {
      for (auto& l : label_views(views, p,
                                 {[&](double f, const std::string&m) { ctx.progress((done + f * share) / all, m); },
                                  [&] { ctx.check_cancel(); }},
                                 wb, we))
        labels.push_back(std::move(l));
    } catch (const std::invalid_argument& err) {
      throw NodeError(err.what());
    }
    label_s += seconds_since(label_start);
    for (int g = lo; g < hi; ++g) unprepare(g);
  }

  ArtifactWriter& w = ctx.output("labels");
  data::write_labels(w, labels, segmentations);
  const json props = proportions_json(labels);
  w.meta()["proportions"] = props;
  if (truth) {
    MaterialCounts mc;
    for (std::size_t i = 0; i < labels.size(); ++i) add_material_counts(mc, labels[i], materials[i], truth->names);
    w.meta()["materials"] = materials_json(mc);
    w.write_text("materials.csv", materials_csv(mc));
  }
  w.meta()["timings_s"] = {{"prepare", prepare_s}, {"label", label_s}, {"total", seconds_since(start)}};
  const json& m = props.at("mean");
  ctx.log().info(
      "labels: {} superpixels in {} views, FPLAN {:.1f} %, PLAN {:.1f} %, SWARP {:.1f} %, none {:.1f} %; "
      "{} by fallback; {:.2f} s",
      props.at("counts").at("superpixels").get<long long>(), labels.size(), m.at("FPLAN").get<double>(),
      m.at("PLAN").get<double>(), m.at("SWARP").get<double>(), m.at("none").get<double>(),
      props.at("counts").at("fallback").get<long long>(), seconds_since(start));
}

// The chunks' labels written again as one run over every view writes them:
// write_labels derives its index summary and proportions.csv from all
// views, and the per-material counts come from the segmentation and truth.
void merge_bayes(NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
  using namespace select_bayes;
  const auto start = Clock::now();
  std::vector<data::LabelView> labels;
  for (const auto& c : chunks)
    for (auto& v : data::read_labels(c.at("labels"))) labels.push_back(std::move(v));
  const Artifact& sp = ctx.input("superpixels");
  if (static_cast<int>(labels.size()) != data::superpixel_view_count(sp))
    throw NodeError("the chunks hold " + std::to_string(labels.size()) + " label views, input 'superpixels' " +
                    std::to_string(data::superpixel_view_count(sp)));
  std::vector<cv::Mat> segmentations;
  for (int i = 0; i < static_cast<int>(labels.size()); ++i)
    segmentations.push_back(data::read_superpixel_labels(sp, i));
  ArtifactWriter& w = ctx.output("labels");
  data::write_labels(w, labels, segmentations);
  const json props = proportions_json(labels);
  w.meta()["proportions"] = props;
  if (ctx.has_input("truth")) {
    MaterialTruth truth;
    try {
      truth = read_material_truth(ctx.input("truth"));
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
    const std::vector<data::Camera> cams = view_cameras(ctx);
    MaterialCounts mc;
    for (std::size_t i = 0; i < labels.size(); ++i)
      add_material_counts(mc, labels[i],
                          majority_material(segmentations[i], static_cast<int>(labels[i].labels.size()),
                                            truth_materials(truth, cams[i])),
                          truth.names);
    w.meta()["materials"] = materials_json(mc);
    w.write_text("materials.csv", materials_csv(mc));
  }
  // The chunks' own stage times, summed; the merge's is its own.
  json timings = {{"prepare", 0.0}, {"label", 0.0}, {"total", 0.0}};
  for (const auto& c : chunks)
    for (auto& [k, v] : timings.items())
      v = v.get<double>() + c.at("labels").meta().at("timings_s").at(k).get<double>();
  timings["merge"] = seconds_since(start);
  w.meta()["timings_s"] = timings;
}

NodeType bayes_node() {
  return NodeTypeBuilder("ibr.select.bayes", 1)
      .label("Bayesian labelling")
      .category("selection")
      .doc(
          "MAP choice of the rendering method per superpixel (thesis 3.4, Eq. 3.12-3.18): each "
          "superpixel is mapped into its neighbour views with FPLAN, PLAN and SWARP and scored, "
          "where a depth test says it is visible, by a geometric term (Gaussian on the "
          "re-projection error of its real samples, geometric mean) and a photometric term "
          "(Gaussian on the colour MSE, with a smaller sigma for the planar methods so they win "
          "ties); log domain throughout. Output: label, posterior probability and per-label log "
          "posteriors; meta: proportions per view (Table 3.1 form) and, with ground truth, per "
          "material.")
      .input("scene", DataType::Scene, "the calibrated scene (cameras and images)")
      .input("superpixels", DataType::Superpixels, "per-view segmentation")
      .input("depth_samples", DataType::DepthSamples,
             "depth samples per superpixel; real ones drive the geometric term, all feed SWARP")
      .input("planes", DataType::Planes, "plane and median depth per superpixel")
      .input("truth", DataType::DepthMaps,
             "optional ground truth of a synthetic scene: its material maps give per-material "
             "proportions",
             false)
      .output("labels", DataType::Labels,
              "per superpixel: label, probability, log posteriors, views scored, flags; label images")
      .params(select_bayes::param_table())
      .run(run_bayes)
      .chunked({.items = [](const InputMap& in, const json&) { return data::superpixel_views_of(in); },
                .block = 8,
                .merge = merge_bayes,
                .doc = "views; a chunk also prepares its views' neighbour views, in which they are scored",
                .same_items_as = "superpixels"})
      .build();
}

}  // namespace

void register_select_bayes_nodes(Registry& registry) { registry.add(bayes_node()); }

}  // namespace ibrflow
