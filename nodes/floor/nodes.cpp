#include "ibrflow/floor/nodes.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>

namespace ibrflow::floor {

std::vector<int> scribbled_superpixels(const std::vector<Stroke>& strokes, const data::SuperpixelView& view) {
  std::vector<int> out(view.superpixels.size(), -1);
  for (const Stroke& s : strokes) {
    cv::Mat mask = cv::Mat::zeros(view.labels.size(), CV_8U);
    std::vector<cv::Point> pts;
    for (const auto& p : s.points) pts.emplace_back(static_cast<int>(p[0]), static_cast<int>(p[1]));
    if (pts.size() == 1) pts.push_back(pts[0]);
    cv::polylines(mask, pts, false, cv::Scalar(255), 3);
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x)
        if (mask.at<std::uint8_t>(y, x)) {
          const int id = view.labels.at<int>(y, x);
          if (id >= 0 && id < static_cast<int>(out.size())) out[static_cast<std::size_t>(id)] = s.label == "floor";
        }
  }
  return out;
}

std::vector<int> read_scribbles(const json& file, const std::string& where, const data::SuperpixelView& view) {
  try {
    return scribbled_superpixels(parse_strokes(file, where, kScribbleLabels).of(view.name), view);
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
}

namespace {

void run(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const FloorParams p = param_table().read(ctx.params());
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(ctx.input("scene")); });
  std::vector<data::DepthSampleView> samples =
      read_input("depth_samples", [&] { return data::read_depth_samples(ctx.input("depth_samples")); });
  const Artifact& spa = ctx.input("superpixels");
  StrokeFile scribbles;
  if (!p.scribbles.empty()) {
    const std::filesystem::path file = ctx.resolve_path(p.scribbles);
    if (!std::filesystem::is_regular_file(file)) throw NodeError("param 'scribbles': cannot read " + file.string());
    try {
      scribbles = read_strokes(file, kScribbleLabels);
    } catch (const std::invalid_argument& e) {
      throw NodeError(std::string("param 'scribbles': ") + e.what());
    }
  }
  FloorPlane f;
  if (p.enabled) {
    std::vector<Eigen::Vector3d> pts;
    for (const auto& q : scene.points) pts.push_back(q.X);
    try {
      f = find_floor(pts, scene.cameras, p.plane);
    } catch (const std::invalid_argument& e) {
      throw NodeError(std::string("input 'scene': ") + e.what());
    }
  } else {
    f.why = "off (enabled false)";
  }
  if (f.found)
    ctx.log().info(
        "floor: normal ({:.4f}, {:.4f}, {:.4f}), offset {:.4f}, {} inliers, {:.2f} degrees from the "
        "cameras' up",
        f.normal.x(), f.normal.y(), f.normal.z(), f.offset, f.inliers, f.tilt_deg);
  else
    ctx.log().warn("no floor: {}; the samples pass unchanged", f.why);
  std::map<std::string, const data::Camera*> camera_of;
  for (const auto& c : scene.cameras) camera_of[c.name] = &c;
  const std::map<std::string, int> sp_index =
      read_input("superpixels", [&] { return data::superpixel_view_index(spa); });
  // The appearance model, from every view's superpixels whose samples vote.
  std::vector<data::SuperpixelView> views;
  std::vector<const data::Camera*> cams;
  for (const auto& v : samples) {
    const auto c = camera_of.find(v.name);
    const auto s = sp_index.find(v.name);
    if (c == camera_of.end()) throw NodeError("input 'depth_samples' has view '" + v.name + "', which 'scene' lacks");
    if (s == sp_index.end()) throw NodeError("input 'superpixels' has no view '" + v.name + "'");
    views.push_back(read_input("superpixels", [&] { return data::read_superpixel_view(spa, s->second); }));
    cams.push_back(c->second);
  }
  // E_c compares each view with its nearest views: their images, loaded once.
  std::vector<cv::Mat> images;
  if (f.found && p.labels.photo_views > 0 && p.labels.photo_weight > 0) {
    const Artifact& sa = ctx.input("scene");
    for (const data::Camera* c : cams) {
      cv::Mat im = read_input("scene", [&] { return data::read_scene_image(sa, *c); });
      if (im.channels() == 4) cv::cvtColor(im, im, cv::COLOR_BGRA2BGR);
      if (im.depth() != CV_8U || im.channels() != 3)
        throw NodeError("input 'scene': the image of view '" + c->name + "' is not 8-bit colour");
      images.push_back(std::move(im));
    }
  }
  Appearance appearance;
  if (f.found) {
    std::vector<Eigen::Vector3d> on, off;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      std::vector<int> votes;
      try {
        votes = sample_votes(*cams[i], samples[i], static_cast<int>(views[i].superpixels.size()), f, p.labels);
      } catch (const std::invalid_argument& e) {
        throw NodeError(std::string("input 'depth_samples': ") + e.what());
      }
      for (std::size_t s = 0; s < votes.size(); ++s)
        if (votes[s] >= 0) (votes[s] ? on : off).push_back(views[i].superpixels[s].mean_lab);
    }
    appearance = Appearance(on, off, p.components);
    ctx.log().info("appearance: {} floor and {} other superpixels with samples{}", on.size(), off.size(),
                   appearance.empty() ? " (too few: colour not used)" : "");
  }
  data::Metrics m;
  data::MetricsTable& t = m.table("views");
  t.columns = {"view", "superpixels", "floor_superpixels", "share", "samples_added"};
  long total = 0, floor_total = 0, added = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    ctx.check_cancel();
    const int S = static_cast<int>(views[i].superpixels.size());
    std::vector<std::uint8_t> is_floor(static_cast<std::size_t>(S), 0);
    if (f.found) {
      const std::vector<Stroke>& strokes = scribbles.of(views[i].name);
      const Scribbles sc = strokes.empty() ? Scribbles{} : scribbled_superpixels(strokes, views[i]);
      std::vector<double> consistency;
      if (!images.empty()) {
        std::vector<const data::Camera*> near;
        std::vector<const cv::Mat*> near_images;
        for (int j : nearest_views(cams, i, p.labels.photo_views))
          near.push_back(cams[static_cast<std::size_t>(j)]),
              near_images.push_back(&images[static_cast<std::size_t>(j)]);
        try {
          consistency = floor_consistency(*cams[i], images[i], views[i], f, near, near_images, p.labels);
        } catch (const std::invalid_argument& e) {
          throw NodeError(std::string("input 'scene': ") + e.what());
        }
      }
      is_floor = label_floor(*cams[i], views[i], samples[i], f, appearance, sc, p.labels, consistency);
    }
    // Floor superpixels with enough real samples keep them (MVS saw that
    // ground); the others are given the plane's.
    std::vector<int> real(static_cast<std::size_t>(S), 0);
    for (const auto& s : samples[i].samples)
      if (s.superpixel >= 0 && s.superpixel < S && !(s.flags & data::kSampleSynthetic))
        ++real[static_cast<std::size_t>(s.superpixel)];
    for (int s = 0; s < S; ++s)
      if (is_floor[static_cast<std::size_t>(s)] && p.keep_real > 0 && real[static_cast<std::size_t>(s)] >= p.keep_real)
        is_floor[static_cast<std::size_t>(s)] = 2;
    std::vector<data::DepthSample> kept;
    for (const auto& s : samples[i].samples)
      if (!(s.superpixel >= 0 && s.superpixel < S && is_floor[static_cast<std::size_t>(s.superpixel)] == 1))
        kept.push_back(s);
    long n = 0, view_added = 0;
    for (int s = 0; s < S; ++s)
      if (is_floor[static_cast<std::size_t>(s)]) ++n;
    for (int s = 0; s < S; ++s)
      if (is_floor[static_cast<std::size_t>(s)] == 1) {
        auto more = floor_samples(*cams[i], views[i], s, f, p.samples_per_superpixel);
        view_added += static_cast<long>(more.size());
        kept.insert(kept.end(), more.begin(), more.end());
      }
    samples[i].samples = std::move(kept);
    total += S, floor_total += n, added += view_added;
    t.rows.push_back({samples[i].name, S, n, S ? static_cast<double>(n) / S : 0.0, view_added});
  }
  const double share = total ? static_cast<double>(floor_total) / static_cast<double>(total) : 0.0;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m.set("found", f.found ? 1.0 : 0.0);
  m.set("superpixels", share);
  m.set("samples_added", static_cast<double>(added));
  m.set("seconds_per_view", samples.empty() ? 0.0 : seconds / static_cast<double>(samples.size()));
  data::write_depth_samples(ctx.output("depth_samples"), samples);
  ArtifactWriter& w = ctx.output("metrics");
  data::write_metrics(w, m);
  json fj = {{"found", f.found},
             {"superpixels", share},
             {"samples_added", added},
             {"seconds_per_view", samples.empty() ? 0.0 : seconds / static_cast<double>(samples.size())}};
  if (f.found) {
    fj["normal"] = {f.normal.x(), f.normal.y(), f.normal.z()};
    fj["offset"] = f.offset;
    fj["tilt_deg"] = f.tilt_deg;
    fj["inliers"] = f.inliers;
  } else {
    fj["why"] = f.why;
  }
  w.meta()["floor"] = fj;
  ctx.log().info("{:.1f} % of the superpixels are floor; {} samples on the plane", 100 * share, added);
}

}  // namespace

const ParamTable<FloorParams>& param_table() {
  using P = FloorParams;
  static const auto t =
      ParamTable<P>()
          .flag("enabled", &P::enabled, "false: the samples pass unchanged (a graph input can turn the node off)")
          .number(
              "iterations", [](P& p) -> int& { return p.plane.iterations; }, 10, 1000000, "", "RANSAC draws per plane")
          .group("Plane")
          .number(
              "inlier_distance", [](P& p) -> double& { return p.plane.inlier_distance; }, 1e-5, 1.0,
              "fraction of scale",
              "a point within this of a plane is its inlier (scale: median distance from the "
              "points' centroid)")
          .group("Plane")
          .number(
              "max_tilt", [](P& p) -> double& { return p.plane.max_tilt; }, 0.0, 90.0, "degrees",
              "the floor's normal is at most this far from the cameras' up")
          .group("Plane")
          .number(
              "planes", [](P& p) -> int& { return p.plane.planes; }, 1, 100, "",
              "planes extracted in turn before the floor is chosen among them")
          .group("Plane")
          .number(
              "min_inliers", [](P& p) -> double& { return p.plane.min_inliers; }, 0.0, 1.0, "fraction",
              "a plane needs this share of the points")
          .group("Plane")
          .number(
              "max_angle", [](P& p) -> double& { return p.labels.max_angle; }, 0.1, 90.0, "degrees",
              "E_g: a superpixel's local plane this far from the floor's orientation costs the floor label most")
          .group("Labels")
          .number(
              "distance", [](P& p) -> double& { return p.labels.distance; }, 1e-5, 1.0, "fraction of scale",
              "E_g: samples this far from the floor cost the floor label most")
          .group("Labels")
          .number(
              "geometry_weight", [](P& p) -> double& { return p.labels.geometry_weight; }, 0.0, 100.0, "",
              "weight of E_g")
          .group("Labels")
          .number(
              "appearance_weight", [](P& p) -> double& { return p.labels.appearance_weight; }, 0.0, 100.0, "",
              "weight of E_a (colour models of floor and other superpixels)")
          .group("Labels")
          .number(
              "smoothness", [](P& p) -> double& { return p.labels.smoothness; }, 0.0, 100.0, "",
              "Potts weight between neighbouring superpixels")
          .group("Labels")
          .number(
              "gamma_colour", [](P& p) -> double& { return p.labels.gamma_colour; }, 0.0, 10.0, "",
              "per squared Lab difference of neighbours")
          .group("Labels")
          .number(
              "photo_weight", [](P& p) -> double& { return p.labels.photo_weight; }, 0.0, 100.0, "",
              "weight of E_c: a superpixel put on the floor must look the same from the nearest views")
          .group("Labels")
          .number(
              "photo_sigma", [](P& p) -> double& { return p.labels.photo_sigma; }, 0.1, 255.0, "levels",
              "E_c: the mean absolute colour difference at which the floor is 1/e as likely")
          .group("Labels")
          .number(
              "photo_views", [](P& p) -> int& { return p.labels.photo_views; }, 0, 16, "views",
              "E_c: the nearest training views compared (the best of them counts); 0: E_c off")
          .group("Labels")
          .number(
              "unsampled_weight", [](P& p) -> double& { return p.labels.unsampled_weight; }, 0.0, 100.0, "",
              "E_g without samples: against the floor label, times the share of the border of its patch of "
              "unsampled superpixels that MVS sampled on the floor (a car's paint and glass in a sampled road)")
          .group("Labels")
          .number("components", &P::components, 1, 16, "", "Gaussians per appearance model")
          .group("Labels")
          .number("samples_per_superpixel", &P::samples_per_superpixel, 1, 1000, "",
                  "samples on the plane per floor superpixel (its real samples are replaced)")
          .number("keep_real", &P::keep_real, 0, 1000000, "samples",
                  "a floor superpixel with this many real samples keeps them (MVS saw that ground); 0: all are "
                  "replaced")
          .path("scribbles", &P::scribbles,
                "optional JSON of strokes per view ({\"views\": {name: [{\"label\": \"floor\"|\"other\", "
                "\"points\": [[x, y], ...]}]}}), drawn in the editor over the scene's images: superpixels a "
                "stroke crosses are held to its label (E_p)")
          .strokes("scene", kScribbleLabels);
  return t;
}

void register_floor_nodes(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.geometry.floor", 2)
          .label("Floor plane")
          .category("geometry")
          .doc("The ground (thesis App. A): MVS misses it and depth synthesis fills it with billboards. RANSAC "
               "planes in the points, the floor chosen by orientation (within max_tilt of the cameras' up) and "
               "position (below the cameras); then per view a superpixel MRF (Eq. A.1: local-plane orientation and "
               "distance E_g, floor/other colour mixtures E_a, optional scribbles E_p, Potts smoothness; and ours, "
               "E_c: the superpixel put on the floor must look the same from the nearest views) solved by "
               "graph cut. Floor superpixels with fewer than keep_real real samples get samples on the plane in place "
               "of theirs. Link the samples before "
               "synthesis; a scene without a floor passes unchanged (meta floor.found false).")
          .input("scene", DataType::Scene, "the views and their points")
          .input("superpixels", DataType::Superpixels, "the views' superpixels")
          .input("depth_samples", DataType::DepthSamples, "the samples (ibr.depth.samples), before synthesis")
          .output("depth_samples", DataType::DepthSamples, "floor superpixels sampled on the floor plane")
          .output("metrics", DataType::Metrics,
                  "found, superpixels (share on the floor), samples_added; table 'views'; meta floor for "
                  "report.json floor.*")
          .params(param_table())
          .run(run)
          .build());
}

}  // namespace ibrflow::floor
