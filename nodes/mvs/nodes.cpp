#include "ibrflow/mvs/nodes.h"

#include "maps.h"

#include "ibrflow/data/features.h"  // camera_at_size
#include "ibrflow/data/npy.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/mvs/fuse.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace ibrflow {

const ParamTable<mvs::PatchMatchParams>& mvs::patchmatch_param_table() {
  using P = PatchMatchParams;
  const auto m = [](auto member) {
    return [member](P & p) -> auto& { return p.match.*member; };
  };
  static const auto t =
      ParamTable<P>()
          .number("scale", &P::scale, 0.05, 1.0, "fraction", "views are matched at this fraction of their size")
          .number("sources", &P::sources, 1, 16, "views",
                  "neighbour views per reference, by shared sparse points and triangulation angle")
          .number("min_angle_deg", &P::min_angle_deg, 0.0, 45.0, "deg",
                  "a shared point seen at a smaller triangulation angle does not make a view a neighbour")
          .number("window_radius", m(&PatchMatchOptions::window_radius), 1, 15, "px", "half the NCC window (scaled px)")
          .number("window_step", m(&PatchMatchOptions::window_step), 1, 4, "px", "sampling step inside the window")
          .number("sigma_colour", m(&PatchMatchOptions::sigma_colour), 0.01, 10.0, "grey",
                  "bilateral weight of the grey difference to the window's centre (grey in [0, 1])")
          .number("sigma_spatial", m(&PatchMatchOptions::sigma_spatial), 0.1, 100.0, "px",
                  "bilateral weight of the distance to the window's centre")
          .number("iterations", m(&PatchMatchOptions::iterations), 1, 50, "sweeps",
                  "red-black propagation + refinement sweeps of the photometric pass")
          .number("perturbations", m(&PatchMatchOptions::perturbations), 0, 10, "",
                  "refinement draws per pixel and sweep (each tries depth, normal and both)")
          .number("best_sources", m(&PatchMatchOptions::best_sources), 0, 16, "views",
                  "sources averaged per hypothesis (occlusion robustness); 0: half of them")
          .number("geometric_iterations", &P::geometric_iterations, 0, 50, "sweeps",
                  "sweeps of the second pass, whose cost adds the forward-backward reprojection error through the "
                  "sources' first-pass depth maps; 0 skips it")
          .number("geometric_weight", m(&PatchMatchOptions::geometric_weight), 0.0, 10.0, "per px",
                  "weight of that error (clamped at geometric_max_px) against 1 - NCC")
          .number("geometric_max_px", m(&PatchMatchOptions::geometric_max_px), 0.1, 100.0, "px",
                  "the reprojection error is clamped here")
          .number("min_depth", &P::min_depth, 0.0, 1e9, "scene units",
                  "with max_depth: the depth range of every view (0: from each view's sparse points)")
          .number("max_depth", &P::max_depth, 0.0, 1e9, "scene units", "see min_depth")
          .number("seed", m(&PatchMatchOptions::seed), 0, 4294967295.0, "", "random planes' seed");
  return t;
}

const ParamTable<mvs::FuseOptions>& mvs::fuse_param_table() {
  using P = FuseOptions;
  static const auto t =
      ParamTable<P>()
          .number("max_cost", &P::max_cost, 0.0, 10.0, "1 - NCC", "costlier pixels take no part")
          .number("min_views", &P::min_views, 1, 64, "views", "views a point must agree in, its own included")
          .number("depth_tolerance", &P::depth_tolerance, 0.0, 1.0, "fraction", "relative depth difference allowed")
          .number("reprojection_px", &P::reprojection_px, 0.0, 100.0, "px",
                  "largest reprojection error of an agreeing pixel (at the maps' scale)")
          .number("normal_deg", &P::normal_deg, 0.0, 180.0, "deg", "largest angle between agreeing normals")
          .number("step", &P::step, 1, 64, "px", "every step-th pixel of a map starts a point");
  return t;
}

namespace {

using namespace mvs;

std::string file_name(std::size_t i, const char* what) {
  char b[48];
  std::snprintf(b, sizeof b, "%04zu.%s", i, what);
  return b;
}

// The view resized by `scale`: the camera scaled by the size actually
// reached, per axis (pixel edges at integers scale with the image).
StereoView stereo_view(const cv::Mat& bgr, const data::Camera& c, double scale) {
  const int w = std::max(2, static_cast<int>(std::lround(c.width * scale)));
  const int h = std::max(2, static_cast<int>(std::lround(c.height * scale)));
  StereoView v;
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::resize(grey, grey, {w, h}, 0, 0, cv::INTER_AREA);
  grey.convertTo(v.grey, CV_32F, 1.0 / 255);
  v.camera = data::camera_at_size(c, w, h);
  return v;
}

void write_view(ArtifactWriter& out, std::size_t i, const StereoView& v, const DepthNormal& m, double lo, double hi,
                json& views) {
  const auto H = static_cast<std::size_t>(m.depth.rows), W = static_cast<std::size_t>(m.depth.cols);
  cv::Mat world(m.normal.size(), CV_32FC3);
  const Eigen::Matrix3d Rt = v.camera.R.transpose();
  for (int y = 0; y < m.normal.rows; ++y)
    for (int x = 0; x < m.normal.cols; ++x) {
      const cv::Vec3f& n = m.normal.at<cv::Vec3f>(y, x);
      const Eigen::Vector3d nw = Rt * Eigen::Vector3d(n[0], n[1], n[2]);
      world.at<cv::Vec3f>(y, x) =
          cv::Vec3f(static_cast<float>(nw.x()), static_cast<float>(nw.y()), static_cast<float>(nw.z()));
    }
  const std::string depth = file_name(i, "depth.npy"), normal = file_name(i, "normal.npy"),
                    cost = file_name(i, "cost.npy"), png = file_name(i, "depth.png");
  data::write_npy<float>(out.path(depth), {H, W}, m.depth.ptr<float>());
  data::write_npy<float>(out.path(normal), {H, W, 3}, world.ptr<float>());
  data::write_npy<float>(out.path(cost), {H, W}, m.cost.ptr<float>());
  // Inverse depth coloured over the view's range: near is warm.
  cv::Mat inv, colour;
  cv::Mat d = m.depth.clone();
  cv::max(d, lo, d);
  inv = (1.0 / d - 1.0 / hi) * (255.0 / (1.0 / lo - 1.0 / hi));
  inv.convertTo(inv, CV_8U);
  cv::applyColorMap(inv, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), m.cost > 0.5);  // what fusion would most likely drop
  if (!cv::imwrite(out.path(png).string(), colour)) throw NodeError("cannot write " + png);
  views.push_back({{"name", v.camera.name},
                   {"split", "train"},
                   {"index", i},
                   {"split_index", i},
                   {"camera", data::camera_to_json(v.camera)},
                   {"depth_range", {lo, hi}},
                   {"files", {{"depth", depth}, {"normal", normal}, {"cost", cost}, {"preview", png}}}});
}

void run(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  PatchMatchParams p = patchmatch_param_table().read(ctx.params());
  if ((p.min_depth > 0) != (p.max_depth > 0) || (p.max_depth > 0 && p.max_depth <= p.min_depth))
    throw NodeError("params 'min_depth' and 'max_depth' must both be 0 (from the points) or 0 < min_depth < max_depth");
  const Artifact& sa = ctx.input("scene");
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  const std::size_t n = scene.cameras.size();
  if (n < 2) throw NodeError("input 'scene' has " + std::to_string(n) + " view(s): multi-view stereo needs 2 or more");
  std::vector<std::pair<double, double>> range(n);
  for (std::size_t i = 0; i < n; ++i) {
    range[i] = p.max_depth > 0 ? std::pair{p.min_depth, p.max_depth} : depth_range(scene, static_cast<int>(i));
    if (!(range[i].second > range[i].first) || !(range[i].first > 0))
      throw NodeError("view '" + scene.cameras[i].name +
                      "' of input 'scene' sees fewer than 10 sparse points: set "
                      "min_depth and max_depth, or give the scene points (a COLMAP model, or triangulate them)");
  }
  std::vector<StereoView> views(n);
  for (std::size_t i = 0; i < n; ++i) {
    ctx.check_cancel();
    const cv::Mat bgr = read_input("scene", [&] { return data::read_scene_image(sa, scene.cameras[i]); });
    views[i] = stereo_view(bgr, scene.cameras[i], p.scale);
  }
  std::vector<std::vector<int>> sources(n);
  for (std::size_t i = 0; i < n; ++i) {
    sources[i] = choose_sources(scene, static_cast<int>(i), p.sources, p.min_angle_deg);
    if (sources[i].empty())
      throw NodeError("view '" + scene.cameras[i].name +
                      "' has no neighbour view (no shared points, none facing "
                      "its way): nothing to match it with");
  }
  const auto sources_of = [&](std::size_t i) {
    std::vector<StereoView> s;
    for (int k : sources[i]) s.push_back(views[static_cast<std::size_t>(k)]);
    return s;
  };
  const int passes = p.geometric_iterations > 0 ? 2 : 1;
  std::vector<DepthNormal> maps(n);
  std::vector<double> seconds(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto tv = std::chrono::steady_clock::now();
    try {
      maps[i] = patchmatch(views[i], sources_of(i), range[i].first, range[i].second, p.match, nullptr, {},
                           [&] { ctx.check_cancel(); });
    } catch (const std::invalid_argument& e) {
      throw NodeError("view '" + scene.cameras[i].name + "': " + e.what());
    }
    seconds[i] += std::chrono::duration<double>(std::chrono::steady_clock::now() - tv).count();
    ctx.progress(static_cast<double>(i + 1) / static_cast<double>(n * passes), "matched " + scene.cameras[i].name);
  }
  if (passes == 2) {
    PatchMatchOptions g = p.match;
    g.iterations = p.geometric_iterations;
    std::vector<DepthNormal> second(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto tv = std::chrono::steady_clock::now();
      std::vector<const DepthNormal*> theirs;
      for (int k : sources[i]) theirs.push_back(&maps[static_cast<std::size_t>(k)]);
      second[i] = patchmatch(views[i], sources_of(i), range[i].first, range[i].second, g, &maps[i], theirs,
                             [&] { ctx.check_cancel(); });
      seconds[i] += std::chrono::duration<double>(std::chrono::steady_clock::now() - tv).count();
      ctx.progress(static_cast<double>(n + i + 1) / static_cast<double>(2 * n),
                   "geometric pass " + scene.cameras[i].name);
    }
    maps = std::move(second);
  }
  ArtifactWriter& out = ctx.output("depth_maps");
  json list = json::array();
  for (std::size_t i = 0; i < n; ++i) write_view(out, i, views[i], maps[i], range[i].first, range[i].second, list);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json per_view = json::array();
  for (std::size_t i = 0; i < n; ++i)
    per_view.push_back({{"view", scene.cameras[i].name}, {"seconds", seconds[i]}, {"sources", sources[i]}});
  const json index = {{"ibrflow_depth", 1},
                      {"count", n},
                      {"width", views[0].camera.width},
                      {"height", views[0].camera.height},
                      {"units", "scene units"},
                      {"depth", "camera-space Z in scene units, float32 [H, W] at the matching scale; 0 = no surface"},
                      {"normal_frame", "world"},
                      {"normal", "unit normal turned towards the camera, float32 [H, W, 3] (x, y, z)"},
                      {"cost", "aggregated 1 - NCC (+ geometric term), float32 [H, W]; lower is more confident"},
                      {"source", "ibr.mvs.patchmatch"},
                      {"scale", p.scale},
                      {"materials", json::array()},
                      {"views", list}};
  out.write_json("depth.json", index);
  out.meta()["views"] = n;
  out.meta()["seconds"] = total;
  out.meta()["seconds_per_view"] = total / static_cast<double>(n);
  out.meta()["per_view"] = per_view;
  ctx.log().info("{} views at {}x{} in {:.1f} s ({:.2f} s per view)", n, views[0].camera.width, views[0].camera.height,
                 total, total / static_cast<double>(n));
}

void run_fuse(NodeContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const FuseOptions o = fuse_param_table().read(ctx.params());
  const Artifact& sa = ctx.input("scene");
  data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  const std::vector<MapView> maps = read_maps(ctx.input("depth_maps"), scene.cameras);
  std::vector<cv::Mat> images;
  for (const auto& c : scene.cameras) {
    ctx.check_cancel();
    images.push_back(read_input("scene", [&] { return data::read_scene_image(sa, c); }));
  }
  ctx.progress(0.3, "read " + std::to_string(maps.size()) + " depth maps");
  FuseStats st;
  std::vector<data::ScenePoint> points = fuse(maps, scene.cameras, images, o, &st);
  const std::size_t sparse = scene.points.size();
  scene.points = std::move(points);
  scene.extra["points_source"] = "ibr.mvs.fuse";
  scene.extra["sparse_points"] = sparse;
  ArtifactWriter& out = ctx.output("scene");
  const std::size_t n = scene.points.size();
  const double mean_track = st.mean_track;
  write_points_ply(out.path("points.ply").string(), scene.points);
  data::write_scene(out, std::move(scene), images);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.meta()["points"] = n;
  out.meta()["sparse_points"] = sparse;
  out.meta()["mean_track_length"] = mean_track;
  out.meta()["kept_per_view"] = st.kept;
  out.meta()["seconds"] = seconds;
  ctx.log().info("{} points (from {} sparse), mean track {:.2f} views, {:.1f} s", n, sparse, mean_track, seconds);
}

NodeType fuse_node() {
  return NodeTypeBuilder("ibr.mvs.fuse", 1)
      .label("Depth-map fusion")
      .category("geometry")
      .doc(
          "Fuses ibr.mvs.patchmatch's depth maps into the scene's points (as COLMAP's stereo fusion, simplified): "
          "each pixel with cost <= max_cost starts a point, kept when at least min_views views (its own included) "
          "agree: depth within depth_tolerance, back-projection within reprojection_px, normals within normal_deg; "
          "the agreeing pixels are consumed, the point is their mean and its track their views. The output scene "
          "is the input's cameras and images with these points instead of the sparse ones (extra.points_source), "
          "so ibr.depth.samples and the selective chain use them as they use any MVS points; points.ply in it.")
      .input("scene", DataType::Scene, "the calibrated scene the maps were computed from")
      .input("depth_maps", DataType::DepthMaps, "ibr.mvs.patchmatch's depth, normal and cost maps")
      .output("scene", DataType::Scene, "the scene with the fused points (tracks, colours) and points.ply")
      .params(fuse_param_table())
      .run(run_fuse)
      .build();
}

NodeType patchmatch_node() {
  return NodeTypeBuilder("ibr.mvs.patchmatch", 1)
      .label("PatchMatch stereo (CPU)")
      .category("geometry")
      .doc(
          "Dense multi-view stereo on the CPU, no CUDA (Schönberger et al. 2016 as COLMAP's, Galliani et al. 2015's "
          "red-black propagation): every view at `scale` gets a plane per pixel (depth along the camera z, a normal "
          "facing it) from random planes spread by checkerboard propagation and refined by shrinking random "
          "perturbations, scored by the bilateral-weighted NCC of the plane-induced homography into its `sources` "
          "neighbours (by shared sparse points and triangulation angle), averaged over the best half; then a "
          "geometric pass adds the forward-backward reprojection error through the neighbours' depth maps. "
          "Depth ranges from each view's sparse points (or min_depth/max_depth). Output per view: NNNN.depth.npy, "
          "NNNN.normal.npy (world frame), NNNN.cost.npy (lower is more confident) and NNNN.depth.png (inverse depth "
          "colour-mapped, black where cost > 0.5); "
          "depth.json as the truth's (cameras at the matching scale). Unfiltered: ibr.mvs.fuse keeps what the "
          "views agree on.")
      .input("scene", DataType::Scene, "calibrated cameras, images and sparse points")
      .output("depth_maps", DataType::DepthMaps, "per view depth, normal and cost maps at the matching scale")
      .params(patchmatch_param_table())
      .run(run)
      .build();
}

}  // namespace

void register_mvs_nodes(Registry& registry) {
  registry.add(patchmatch_node());
  registry.add(fuse_node());
  mvs::register_depth_eval_node(registry);
}

}  // namespace ibrflow
