#include "ibrflow/select_bayes/nodes.h"

#include "ibrflow/data/labels.h"
#include "ibrflow/depth_synthesis/view_inputs.h"
#include "ibrflow/select_bayes/report.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <mutex>
#include <stdexcept>

namespace ibrflow {
namespace select_bayes {

BayesParams params_from_json(const json& j) {
  BayesParams p;
  p.neighbours = j.at("neighbours").get<int>();
  p.sigma_geom = j.at("sigma_geom").get<double>();
  p.sigma_photo_planar = j.at("sigma_photo_planar").get<double>();
  p.sigma_photo_swarp = j.at("sigma_photo_swarp").get<double>();
  p.visibility = j.at("visibility").get<std::string>() == "same_surface" ? Visibility::SameSurface
                                                                         : Visibility::Occlusion;
  p.visibility_tolerance = j.at("visibility_tolerance").get<double>();
  p.min_visible = j.at("min_visible").get<double>();
  p.pixel_stride = j.at("pixel_stride").get<int>();
  p.min_mapped = j.at("min_mapped").get<double>();
  p.prior = j.at("prior").get<std::string>() == "beta" ? Prior::Beta : Prior::Uniform;
  p.beta = {j.at("beta_alpha1").get<double>(), j.at("beta_beta1").get<double>(),
            j.at("beta_alpha2").get<double>(), j.at("beta_beta2").get<double>()};
  const std::string solver = j.at("solver").get<std::string>();
  const auto s = warp::solver_from_string(solver);
  if (!s) throw NodeError("param 'solver': unknown solver '" + solver + "'");
  p.solver = *s;
  p.warp.grid = j.at("grid").get<int>();
  p.warp.shape_weight = j.at("shape_weight").get<double>();
  p.warp.synthetic_weight = j.at("synthetic_weight").get<double>();
  try {
    check_params(p);
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  return p;
}

}  // namespace select_bayes

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Planes must list the same views, in the same order, as the depth samples.
void check_planes(const preprocess::ViewInputs& in, const std::vector<data::PlaneView>& planes) {
  if (planes.size() != in.size())
    throw NodeError("input 'planes' has " + std::to_string(planes.size()) + " views but 'depth_samples' has " +
                    std::to_string(in.size()) + "; both must come from the same scene");
  for (std::size_t i = 0; i < planes.size(); ++i)
    if (planes[i].name != in.samples[i].name)
      throw NodeError("view " + std::to_string(i) + " is '" + in.samples[i].name +
                      "' in input 'depth_samples' but '" + planes[i].name + "' in 'planes'");
}

const cv::Mat& truth_materials(const select_bayes::MaterialTruth& t, const data::Camera& cam) {
  const auto it = t.by_view.find(cam.name);
  if (it == t.by_view.end())
    throw NodeError("view '" + cam.name + "' of input 'scene' has no material map in input 'truth'");
  if (it->second.cols != cam.width || it->second.rows != cam.height)
    throw NodeError("view '" + cam.name + "': the material map of input 'truth' is " +
                    std::to_string(it->second.cols) + "x" + std::to_string(it->second.rows) +
                    " but the camera is " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  return it->second;
}

void run_bayes(NodeContext& ctx) {
  using namespace select_bayes;
  const auto start = Clock::now();
  const BayesParams p = params_from_json(ctx.params());
  const preprocess::ViewInputs in = preprocess::read_view_inputs(ctx);
  const std::vector<data::PlaneView> planes = data::read_planes(ctx.input("planes"));
  check_planes(in, planes);
  std::optional<MaterialTruth> truth;
  if (ctx.has_input("truth")) {
    try {
      truth = read_material_truth(ctx.input("truth"));
    } catch (const std::invalid_argument& e) {
      throw NodeError(e.what());
    }
  }

  const Artifact& scene = ctx.input("scene");
  std::vector<PreparedView> views(in.size());
  std::vector<cv::Mat> segmentations(in.size());
  std::vector<std::vector<int>> materials(in.size());
  preprocess::for_each_view(ctx, in, "prepared", [&](int i, const data::SuperpixelView& v) {
    const auto ii = static_cast<std::size_t>(i);
    const data::Camera& cam = in.scene.cameras[static_cast<std::size_t>(in.camera[ii])];
    const ViewInput vi{cam, v, in.samples[ii], planes[ii], data::read_scene_image(scene, cam)};
    views[ii] = prepare_view(vi, p);
    segmentations[ii] = v.labels;
    if (truth)
      materials[ii] = majority_material(v.labels, static_cast<int>(v.superpixels.size()),
                                        truth_materials(*truth, cam));
  });
  const double prepare_s = seconds_since(start);

  const auto label_start = Clock::now();
  std::vector<data::LabelView> labels;
  try {
    labels = label_views(views, p,
                         {[&](double f, const std::string& m) { ctx.progress(f, m); },
                          [&] { ctx.check_cancel(); }});
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  const double label_s = seconds_since(label_start);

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
  ctx.log().info("labels: {} superpixels in {} views, FPLAN {:.1f} %, PLAN {:.1f} %, SWARP {:.1f} %, none {:.1f} %; "
                 "{} by fallback; {:.2f} s",
                 props.at("counts").at("superpixels").get<long long>(), labels.size(),
                 m.at("FPLAN").get<double>(), m.at("PLAN").get<double>(), m.at("SWARP").get<double>(),
                 m.at("none").get<double>(), props.at("counts").at("fallback").get<long long>(),
                 seconds_since(start));
}

constexpr double kTiny = 1e-12, kHuge = 1e12;

NodeType bayes_node() {
  const select_bayes::BayesParams d;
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
      .param_int("neighbours", d.neighbours, 0, 10000, "views",
                 "views a superpixel is scored in: the nearest by camera centre that look the same "
                 "way (positive viewing-direction dot); 0 = all of them")
      .param_float("sigma_geom", d.sigma_geom, kTiny, kHuge, "px",
                   "sigma of the Gaussian on the re-projection error of a real sample (Eq. 3.14)")
      .param_float("sigma_photo_planar", d.sigma_photo_planar, kTiny, kHuge, "MSE (8-bit^2)",
                   "sigma2 of the Gaussian on the colour MSE for FPLAN and PLAN (Eq. 3.15)")
      .param_float("sigma_photo_swarp", d.sigma_photo_swarp, kTiny, kHuge, "MSE (8-bit^2)",
                   "sigma2 for SWARP; larger than the planar one so that planar methods win when "
                   "both render well (3.4.2.4)")
      .param_enum("visibility", "occlusion", {"occlusion", "same_surface"},
                  "depth test against a view's own reconstructed depth: occlusion = hidden only by "
                  "a surface nearer by more than the tolerance; same_surface = within the "
                  "tolerance on either side")
      .param_float("visibility_tolerance", d.visibility_tolerance, 0.0, 100.0, "fraction of depth",
                   "relative depth difference the visibility test allows")
      .param_float("min_visible", d.min_visible, 0.0, 1.0, "fraction",
                   "share of a superpixel's real samples (or, without any, of its pixels) that must "
                   "be visible for a view to score it; at least one always")
      .param_int("pixel_stride", d.pixel_stride, 1, 1024, "pixels",
                 "every n-th pixel of a superpixel enters the photometric MSE")
      .param_float("min_mapped", d.min_mapped, 0.0, 1.0, "fraction",
                   "share of the pixels a method must map inside a view; below it the method gets "
                   "the worst MSE there")
      .param_enum("prior", "uniform", {"uniform", "beta"},
                  "label prior: uniform (Eq. 3.17, as the thesis' experiments) or the Beta "
                  "planarity prior on PLAN (Eq. 3.16, PCA of the real samples)")
      .param_float("beta_alpha1", d.beta.alpha1, 1.0, 1000.0, "shape",
                   "alpha of the Beta density on w2/w1 (> 1 penalises line-like samples)")
      .param_float("beta_beta1", d.beta.beta1, 1.0, 1000.0, "shape", "beta of the Beta density on w2/w1")
      .param_float("beta_alpha2", d.beta.alpha2, 1.0, 1000.0, "shape", "alpha of the Beta density on w3/w2")
      .param_float("beta_beta2", d.beta.beta2, 1.0, 1000.0, "shape",
                   "beta of the Beta density on w3/w2 (> 1 favours flat samples)")
      .param_enum("solver", "prefactored", {"prefactored", "per_frame"},
                  "SWARP least squares: factor once per superpixel, or per target camera as the paper")
      .param_int("grid", d.warp.grid, 2, 64, "vertices per side", "SWARP mesh resolution")
      .param_float("shape_weight", d.warp.shape_weight, 0.0, 1e6, "weight",
                   "SWARP shape-preserving term weight lambda_s")
      .param_float("synthetic_weight", d.warp.synthetic_weight, 0.0, 1.0, "weight",
                   "SWARP weight of synthetic depth samples relative to real ones")
      .run(run_bayes)
      .build();
}

}  // namespace

void register_select_bayes_nodes(Registry& registry) { registry.add(bayes_node()); }

}  // namespace ibrflow
