#include "ibrflow/depth_errors/nodes.h"

#include "ibrflow/depth_errors/proxy_depth.h"

#include "ibrflow/data/features.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/feature_daisy/nodes.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <chrono>
#include <map>

namespace ibrflow::depth_errors {
namespace {

// Label colours of the previews (BGR): reconstructed keeps the photo,
// missing occluder green and no geometry red as the thesis' Fig. 5.4,
// extra occluder blue.
const std::array<cv::Vec3b, kErrorLabels> kColours = {cv::Vec3b(0, 0, 0), cv::Vec3b(60, 220, 60),
                                                      cv::Vec3b(230, 120, 40), cv::Vec3b(40, 40, 230)};

// Superpixel mean colours (Lab to [0, 1]) at the label pixels: Eq. 5.7's
// guide, so label borders follow the segmentation.
cv::Mat guide(const data::Camera& full, const data::Camera& small, const data::SuperpixelView& sp) {
  cv::Mat g(small.height, small.width, CV_32FC3, cv::Scalar(0, 0, 0));
  for (int y = 0; y < small.height; ++y)
    for (int x = 0; x < small.width; ++x) {
      const int px = std::min(static_cast<int>((x + 0.5) * full.width / small.width), full.width - 1);
      const int py = std::min(static_cast<int>((y + 0.5) * full.height / small.height), full.height - 1);
      const int id = sp.labels.at<int>(py, px);
      if (id < 0 || id >= static_cast<int>(sp.superpixels.size())) continue;
      const Eigen::Vector3d& lab = sp.superpixels[static_cast<std::size_t>(id)].mean_lab;
      g.at<cv::Vec3f>(y, x) = cv::Vec3f(static_cast<float>(lab.x() / 100), static_cast<float>((lab.y() + 128) / 255),
                                        static_cast<float>((lab.z() + 128) / 255));
    }
  return g;
}

void run(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const ErrorParams p = param_table().read(ctx.params());
  const Artifact& sa = ctx.input("scene");
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  const data::FeatureSet features = read_input("features", [&] { return data::read_features(ctx.input("features")); });
  const std::vector<feature_daisy::DaisyLayers> daisy =
      read_input("features", [&] { return feature_daisy::layers_of(features); });
  const Artifact& spa = ctx.input("superpixels");
  const std::vector<data::PlaneView> planes =
      read_input("planes", [&] { return data::read_planes(ctx.input("planes")); });
  const std::map<std::string, int> sp_index =
      read_input("superpixels", [&] { return data::superpixel_view_index(spa); });
  std::map<std::string, std::size_t> plane_index, feature_index;
  for (std::size_t i = 0; i < planes.size(); ++i) plane_index[planes[i].name] = i;
  for (std::size_t i = 0; i < features.views.size(); ++i) feature_index[features.views[i].name] = i;
  std::vector<ErrorView> views;
  std::vector<std::string> names;
  std::vector<cv::Mat> photos;
  for (const auto& c : scene.cameras) {
    ctx.check_cancel();
    const auto f = feature_index.find(c.name), pl = plane_index.find(c.name);
    const auto s = sp_index.find(c.name);
    if (f == feature_index.end()) throw NodeError("input 'features' has no view '" + c.name + "' of input 'scene'");
    if (s == sp_index.end()) throw NodeError("input 'superpixels' has no view '" + c.name + "' of input 'scene'");
    if (pl == plane_index.end()) throw NodeError("input 'planes' has no view '" + c.name + "' of input 'scene'");
    const data::SuperpixelView sp =
        read_input("superpixels", [&] { return data::read_superpixel_view(spa, s->second); });
    if (sp.labels.cols != c.width || sp.labels.rows != c.height)
      throw NodeError("input 'superpixels': view '" + c.name + "' is " + std::to_string(sp.labels.cols) + "x" +
                      std::to_string(sp.labels.rows) + ", its camera " + std::to_string(c.width) + "x" +
                      std::to_string(c.height));
    const data::FeatureView& fv = features.views[f->second];
    ErrorView e;
    e.camera = data::camera_at_size(c, std::max(2, static_cast<int>(std::lround(fv.camera.width * p.downscale))),
                                    std::max(2, static_cast<int>(std::lround(fv.camera.height * p.downscale))));
    e.depth = plane_depth(c, e.camera, sp.labels, planes[pl->second]);
    e.guide = guide(c, e.camera, sp);
    e.daisy = &daisy[f->second];
    e.daisy_camera = fv.camera;
    views.push_back(std::move(e));
    names.push_back(c.name);
    cv::Mat photo = read_input("scene", [&] { return data::read_scene_image(sa, c); });
    cv::resize(photo, photo, {views.back().camera.width, views.back().camera.height}, 0, 0, cv::INTER_AREA);
    photos.push_back(photo);
  }
  ctx.progress(0.2, "photo-consistency and labels of " + std::to_string(views.size()) + " views");
  ErrorResult r;
  try {
    r = label_depth_errors(views, p.errors, [&] { ctx.check_cancel(); });
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  data::FeatureSet out;
  out.kind = "depth_errors";
  out.channels = 9;
  out.options = {{"channels", {"label", "d", "d_star", "seen_by", "depth", "front", "front_z", "back", "back_z"}},
                 {"labels", {label_name(0), label_name(1), label_name(2), label_name(3)}}};
  ArtifactWriter& w = ctx.output("errors");
  std::array<long, kErrorLabels> total{};
  json per_view = json::array();
  for (std::size_t i = 0; i < views.size(); ++i) {
    const ErrorViewResult& v = r.views[i];
    data::FeatureView fv;
    fv.name = names[i];
    fv.camera = views[i].camera;
    cv::Mat seen;
    v.seen_by.convertTo(seen, CV_32F);
    cv::Mat labels;
    v.labels.convertTo(labels, CV_32F);
    cv::merge(std::vector<cv::Mat>{labels, v.d, v.d_star, seen, views[i].depth, v.front, v.front_z, v.back, v.back_z},
              fv.map);
    out.views.push_back(std::move(fv));
    std::array<long, kErrorLabels> count{};
    cv::Mat preview = photos[i].clone();
    for (int y = 0; y < v.labels.rows; ++y)
      for (int x = 0; x < v.labels.cols; ++x) {
        const int l = v.labels.at<std::uint8_t>(y, x);
        ++count[static_cast<std::size_t>(l)];
        if (l != kReconstructed) {
          cv::Vec3b& px = preview.at<cv::Vec3b>(y, x);
          px = px / 2 + kColours[static_cast<std::size_t>(l)] / 2;
        }
      }
    char file[48];
    std::snprintf(file, sizeof file, "%04zu.errors.png", i);
    if (!cv::imwrite(w.path(file).string(), preview)) throw NodeError(std::string("cannot write ") + file);
    json shares = json::object();
    const double n = static_cast<double>(v.labels.total());
    for (int l = 0; l < kErrorLabels; ++l) {
      shares[label_name(l)] = n > 0 ? count[static_cast<std::size_t>(l)] / n : 0.0;
      total[static_cast<std::size_t>(l)] += count[static_cast<std::size_t>(l)];
    }
    per_view.push_back({{"view", names[i]}, {"shares", shares}, {"preview", file}});
  }
  data::write_features(w, out);
  json shares = json::object();
  long all = 0;
  for (long c : total) all += c;
  for (int l = 0; l < kErrorLabels; ++l)
    shares[label_name(l)] = all > 0 ? static_cast<double>(total[static_cast<std::size_t>(l)]) / all : 0.0;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json& m = w.meta();
  m["shares"] = shares;
  m["per_view"] = per_view;
  m["legend"] = {
      {"reconstructed", "photo"}, {"missing_occluder", "green"}, {"extra_occluder", "blue"}, {"no_geometry", "red"}};
  m["energy_initial"] = r.energy_initial;
  m["energy_final"] = r.energy_final;
  m["cycles"] = r.cycles;
  m["nodes"] = r.nodes;
  m["edges"] = r.edges;
  m["median_d"] = r.median_d;
  m["seconds_per_view"] = views.empty() ? 0.0 : seconds / static_cast<double>(views.size());
  ctx.log().info(
      "labels of {} views: {:.1f} % reconstructed, {:.1f} % missing occluder, {:.1f} % extra occluder, "
      "{:.1f} % no geometry; energy {:.1f} -> {:.1f}; {:.2f} s per view",
      views.size(), 100 * shares["reconstructed"].get<double>(), 100 * shares["missing_occluder"].get<double>(),
      100 * shares["extra_occluder"].get<double>(), 100 * shares["no_geometry"].get<double>(), r.energy_initial,
      r.energy_final, m["seconds_per_view"].get<double>());
}

}  // namespace

const ParamTable<ErrorParams>& param_table() {
  using P = ErrorParams;
  const auto e = [](auto member) {
    return [member](P & p) -> auto& { return p.errors.*member; };
  };
  using O = ErrorOptions;
  static const auto t =
      ParamTable<P>()
          .number("downscale", &P::downscale, 0.05, 1.0, "fraction",
                  "label maps at this fraction of the DAISY maps (thesis: a quarter of the photos)")
          .number("sigma", e(&O::sigma), 0.01, 0.99, "",
                  "Eq. 5.5: photo-consistency threshold; a pixel is 'extra occluder' when neither d nor d* is under it")
          .number("consistency_tau", e(&O::consistency_tau), 1e-4, 10.0, "chi2",
                  "rho = 1 - exp(-d / tau): the DAISY chi-square distance read as a mismatch in [0, 1)")
          .group("Smoothness")
          .number("lambda_single", e(&O::lambda_single), 0.0, 100.0, "", "lambda_1: Potts weight within a view")
          .group("Smoothness")
          .number("lambda_multi", e(&O::lambda_multi), 0.0, 100.0, "",
                  "lambda_2: Potts weight between a pixel and its point in the nearest views (0: off; it pulls "
                  "missing occluders towards the background the other views see)")
          .group("Smoothness")
          .number("gamma_colour", e(&O::gamma_colour), 0.0, 1000.0, "", "gamma_1, per squared guide-colour difference")
          .group("Smoothness")
          .number("gamma_depth", e(&O::gamma_depth), 0.0, 1e6, "", "gamma_2, per squared relative depth difference")
          .group("Smoothness")
          .number("multi_links", e(&O::multi_links), 0, 8, "views", "nearest views each pixel is linked to")
          .number("depth_tolerance", e(&O::depth_tolerance), 1e-4, 1.0, "fraction",
                  "a view sees a point when its depth there agrees within this fraction")
          .number("max_cycles", e(&O::max_cycles), 1, 50, "", "alpha-expansion cycles over the 4 labels")
          .group("Search along the ray")
          .number("search_steps", e(&O::search_steps), 0, 64, "",
                  "depths tried in front of and behind the checked one where this view disagrees (0: off, as the "
                  "thesis)")
          .group("Search along the ray")
          .number("search_front", e(&O::search_front), 0.01, 10.0, "fraction",
                  "in front: inverse depth up to (1 + this) times the checked one")
          .group("Search along the ray")
          .number("search_back", e(&O::search_back), 0.01, 0.99, "fraction",
                  "behind: inverse depth down to (1 - this) times the checked one")
          .group("Search along the ray")
          .number("search_views", e(&O::search_views), 1, 32, "views",
                  "nearest views the searched depths are scored against")
          .group("Search along the ray")
          .number("search_gate", e(&O::search_gate), 0.0, 1.0, "",
                  "search where rho(d) is at least this (or where no view sees the point)");
  return t;
}

void register_depth_errors_nodes(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.depth.errors", 2)
          .label("Depth errors (photo-consistency labels)")
          .category("depth")
          .doc("Where each view's depth is wrong (thesis 5.2): the depth the renderers use (superpixel planes; "
               "synthesized superpixels count as none) is checked per pixel at `downscale` of the DAISY maps. "
               "d (Eq. 5.2): cosine-weighted mean DAISY chi-square distance between this view and the views that "
               "see the pixel's point; d* (Eq. 5.3): the same among the other views. A 4-label MRF (Eq. 5.4-5.7: "
               "reconstructed / missing occluder / extra occluder / no geometry, Potts smoothness guided by "
               "superpixel colours and depth) is solved by alpha-expansion on libmaxflow. Output: per view "
               "label, d, d*, the count of views seeing the point and the checked depth (features, kind "
               "'depth_errors'), a preview "
               "(NNNN.errors.png: missing occluder green, extra occluder blue, no geometry red), class shares and "
               "the energy before and after smoothing.")
          .input("scene", DataType::Scene, "calibrated views and their images")
          .input("features", DataType::Features, "DAISY of the same views (ibr.feature.daisy)")
          .input("superpixels", DataType::Superpixels, "the views' superpixels (ibr.segment.slic)")
          .input("planes", DataType::Planes, "their planes (ibr.geometry.planes): the depth checked")
          .output("errors", DataType::Features,
                  "per view: label, d, d*, views seeing the point, and the depth that was checked")
          .params(param_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::depth_errors
