// ibr.scene.district: the procedural street repeated along X into a district
// of `blocks` blocks, photographed by a camera walking each block in turn;
// for scale tests (hundreds to thousands of views) the street node cannot
// hold (it keeps every view's render and matches every pair of views).
//
// Streaming: one view is rendered, written (image, truth) and handed to the
// windowed MVS (StreamingMvs) at a time, so memory holds a few renders
// whatever the number of views, and time is linear in views. Each block is
// the street of the base seed (its geometry and textures) moved kBlockLength
// further along X; its camera walk is street_path's with seed + block, so
// views of the blocks differ. Only the block a view belongs to is drawn: the
// next one starts kBlockLength away, outside the views' field of view.
#include "ibrflow/scene_synthetic/nodes.h"

#include "ibrflow/data/image_set.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/gl/gl.h"
#include "ibrflow/node.h"
#include "ibrflow/param_table.h"
#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/scene_synthetic/mvs.h"
#include "ibrflow/scene_synthetic/truth.h"

#include <algorithm>
#include <optional>

namespace ibrflow {
namespace {

using namespace ibrflow::scene_synthetic;

constexpr double kBlockLength = 40.0;  // m along X: the street's buildings span 30 m
constexpr int kMaxBlocks = 500;

struct DistrictParams {
  int blocks = 5;
  StreetSpec street;  // views = per block; seed, size, held-out rule
  MvsParams mvs;
  int mvs_window = 4;
};

const ParamTable<DistrictParams>& district_params() {
  using P = DistrictParams;
  static const auto t =
      ParamTable<P>()
          .number("blocks", &P::blocks, 1, kMaxBlocks, "blocks", "street blocks along X, 40 m apart")
          .number(
              "views", [](P& p) -> int& { return p.street.views; }, kMinViews, kMaxViews, "views per block",
              "views along each block's camera walk")
          .number(
              "heldout_every", [](P& p) -> int& { return p.street.heldout_every; }, 2, kMaxViews, "views",
              "within a block, every k-th view is held out (as ibr.scene.synthetic)")
          .number(
              "width", [](P& p) -> int& { return p.street.width; }, kMinSize, kMaxSize, "px", "image width")
          .number(
              "height", [](P& p) -> int& { return p.street.height; }, kMinSize, kMaxSize, "px", "image height")
          .number(
              "seed", [](P& p) -> std::uint32_t& { return p.street.seed; }, 0, 4294967295.0, "",
              "the street's seed; block b's camera walk uses seed + b")
          .number(
              "mvs_samples", [](P& p) -> double& { return p.mvs.sample_density; }, 0.0001, 1.0, "fraction of pixels",
              "candidate surface samples per pixel of each training view")
          .group("MVS")
          .number("mvs_window", &P::mvs_window, 1, 64, "views",
                  "a reference view is matched against this many training views on either side")
          .group("MVS");
  return t;
}

data::Camera moved(data::Camera c, double dx) {
  // X' = X + (dx, 0, 0): t' = t - R (dx, 0, 0).
  c.t -= c.R * Eigen::Vector3d(dx, 0, 0);
  return c;
}

DistrictParams read_params(const json& params) {
  DistrictParams p = district_params().read(params);
  p.mvs.seed = p.street.seed;
  return p;
}

// One view of the district: its place (camera moved into its block, named
// view_NNNN, index NNNN) and the camera the renderer draws it with, in the
// base block.
struct DistrictView {
  PathView view;
  data::Camera drawn;
  int split_index = 0;  // among the training or the held-out views
  int train_id = -1;    // among the training views (-1: held out)
};

// Cameras only: cheap enough to plan every view for every chunk.
std::vector<DistrictView> plan_views(const DistrictParams& p) {
  std::vector<DistrictView> out;
  int train = 0, held = 0;
  for (int b = 0; b < p.blocks; ++b) {
    StreetSpec s = p.street;
    s.seed = p.street.seed + static_cast<std::uint32_t>(b);
    for (PathView v : street_path(s)) {
      DistrictView d;
      d.drawn = v.camera;
      const int k = b * p.street.views + v.index;
      char name[24];
      std::snprintf(name, sizeof name, "view_%04d", k);
      v.camera = moved(v.camera, kBlockLength * b);
      v.camera.name = name;
      v.index = k;
      d.split_index = v.heldout ? held++ : train++;
      d.train_id = v.heldout ? -1 : d.split_index;
      d.view = std::move(v);
      out.push_back(std::move(d));
    }
  }
  return out;
}

// What the outputs are written from: the whole run's, or the chunks' joined.
struct District {
  data::Scene train, heldout;
  std::vector<int> train_views, heldout_views;  // their indices along the walk
  MvsResult mvs;
};

void write_district(NodeContext& ctx, const DistrictParams& p, District d, TruthWriter& truth) {
  const json info = {{"generator", "ibr.scene.district"},
                     {"seed", p.street.seed},
                     {"blocks", p.blocks},
                     {"views_per_block", p.street.views},
                     {"heldout_every", p.street.heldout_every},
                     {"block_length", kBlockLength},
                     {"mvs_window", p.mvs_window},
                     {"units", "m"},
                     {"materials", material_table()}};
  for (auto* s : {&d.train, &d.heldout}) {
    s->format = "synthetic";
    s->source = "ibr.scene.district seed " + std::to_string(p.street.seed);
    s->extra["synthetic"] = info;
  }
  d.train.extra["synthetic"]["split"] = "train";
  d.train.extra["synthetic"]["path_indices"] = d.train_views;
  d.train.extra["synthetic"]["mvs_stats"] = d.mvs.stats_json();
  d.heldout.extra["synthetic"]["split"] = "heldout";
  d.heldout.extra["synthetic"]["path_indices"] = d.heldout_views;
  ArtifactWriter& scene_out = ctx.output("scene");
  write_mvs_labels(scene_out, d.mvs);
  const std::size_t train = d.train.cameras.size(), heldout = d.heldout.cameras.size(), points = d.mvs.points.size();
  d.train.points = std::move(d.mvs.points);  // the labels and stats are written: the scene takes the points
  data::write_scene_files(scene_out, std::move(d.train));
  data::write_scene_files(ctx.output("heldout"), std::move(d.heldout));
  truth.finish("m");
  ctx.log().info("{} blocks: {} training + {} held-out views, {} MVS points", p.blocks, train, heldout, points);
}

// Where write_scene_image puts camera i's image (a merge copies the chunks'
// files there; write_scene_files refuses the scene if one is missing).
std::string image_name(std::size_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "images/%04zu.png", i);
  return b;
}

// A chunk's outputs are parts, not scenes (its points' tracks name training
// views of other chunks): chunk.json lists its cameras, chunk_points.npy
// (float64 [N, 7]: X, Y, Z, r, g, b, error) and chunk_tracks.npy (float64
// [M, 4]: point, view, x, y) its points, beside mvs_points.npy.
void write_chunk(NodeContext& ctx, const District& d, TruthWriter& truth) {
  auto cameras = [](const data::Scene& s, const std::vector<int>& indices) {
    json list = json::array();
    for (std::size_t i = 0; i < s.cameras.size(); ++i) {
      data::Camera c = s.cameras[i];
      c.image = image_name(i);
      list.push_back(data::camera_to_json(c));
    }
    return json{{"cameras", list}, {"path_indices", indices}};
  };
  ArtifactWriter& scene_out = ctx.output("scene");
  scene_out.write_json("chunk.json", cameras(d.train, d.train_views));
  ctx.output("heldout").write_json("chunk.json", cameras(d.heldout, d.heldout_views));
  const MvsResult& m = d.mvs;
  write_mvs_labels(scene_out, m);
  std::vector<double> points, tracks;
  for (std::size_t i = 0; i < m.points.size(); ++i) {
    const auto& q = m.points[i];
    points.insert(points.end(),
                  {q.X.x(), q.X.y(), q.X.z(), double(q.rgb[0]), double(q.rgb[1]), double(q.rgb[2]), q.error});
    for (const auto& o : q.track) tracks.insert(tracks.end(), {double(i), double(o.view), o.xy.x(), o.xy.y()});
  }
  data::write_npy<double>(scene_out.path("chunk_points.npy"), {m.points.size(), 7}, points.data());
  data::write_npy<double>(scene_out.path("chunk_tracks.npy"), {tracks.size() / 4, 4}, tracks.data());
  truth.finish("m");
}

void run(NodeContext& ctx) {
  const DistrictParams p = read_params(ctx.params());
  check_street_spec(p.street);
  const std::vector<DistrictView> views = plan_views(p);
  const int total = static_cast<int>(views.size());
  const int trains =
      static_cast<int>(std::count_if(views.begin(), views.end(), [](const auto& d) { return d.train_id >= 0; }));
  check_views(p.mvs, trains);
  // A chunk's references are its own training views; their MVS neighbours
  // (mvs_window either side) are rendered too, but not written.
  const auto [b, e] = ctx.item_range(total);
  auto first_train_at = [&](int k) {
    for (; k < total; ++k)
      if (views[static_cast<std::size_t>(k)].train_id >= 0) return views[static_cast<std::size_t>(k)].train_id;
    return trains;
  };
  const int tb = first_train_at(b), te = first_train_at(e), w = p.mvs_window;
  const int nb = std::max(0, tb - w), ne = std::min(trains, te + w);
  const bool whole = !ctx.chunk();
  std::optional<Renderer> renderer;
  try {
    renderer.emplace(build_street(p.street));
  } catch (const gl::GlError& err) {
    throw NodeError(std::string("ibr.scene.district renders with headless OpenGL 4.5 (EGL): ") + err.what());
  }
  ctx.log().info("{}", renderer->gl_info().summary());
  ArtifactWriter& scene_out = ctx.output("scene");
  ArtifactWriter& heldout_out = ctx.output("heldout");
  TruthWriter truth(ctx.output("truth"));
  std::optional<StreamingMvs> mvs;
  if (whole)
    mvs.emplace(p.mvs, w);
  else
    mvs.emplace(p.mvs, w, nb, tb, te);
  District d;
  for (int k = 0; k < total; ++k) {
    const DistrictView& v = views[static_cast<std::size_t>(k)];
    const bool mine = k >= b && k < e, neighbour = v.train_id >= nb && v.train_id < ne;
    if (!mine && !neighbour) continue;
    ctx.check_cancel();
    ViewRender r = renderer->render(v.drawn);
    if (mine) {
      const bool held = v.view.heldout;
      data::Scene& split = held ? d.heldout : d.train;
      data::write_scene_image(held ? heldout_out : scene_out, split.cameras.size(), v.view.camera, r.rgb);
      split.cameras.push_back(v.view.camera);
      (held ? d.heldout_views : d.train_views).push_back(k);
      truth.add(v.view, v.split_index, r);
    }
    if (neighbour) mvs->add(v.view.camera, std::move(r));
    ctx.progress(0.98 * (k + 1) / total, "rendered " + v.view.camera.name);
  }
  mvs->finish();
  d.mvs = mvs->take();
  if (whole)
    write_district(ctx, p, std::move(d), truth);
  else
    write_chunk(ctx, d, truth);
  ctx.progress(1.0, "written");
}

data::NpyArray read_table(const Artifact& a, const std::string& file, const char* dtype, std::size_t cols) {
  data::NpyArray t = data::read_npy(a.file(file));
  if (t.dtype != dtype || t.shape.size() != 2 || t.shape[1] != cols)
    throw data::DataError(a.file(file).string() + ": not a " + dtype + " table of " + std::to_string(cols) +
                          " columns");
  return t;
}

// A chunk's cameras of one split, after those joined so far, images copied.
void join_cameras(const Artifact& a, ArtifactWriter& out, data::Scene& into, std::vector<int>& indices) {
  const fs::path file = a.file("chunk.json");
  const json j = json::parse(read_file(file));
  for (const auto& c : j.at("cameras")) {
    data::Camera cam = data::camera_from_json(c, file.string());
    out.link(image_name(into.cameras.size()), a, cam.image);
    into.cameras.push_back(std::move(cam));
  }
  for (const auto& i : j.at("path_indices")) indices.push_back(i.get<int>());
}

void join_points(const Artifact& a, MvsResult& m) {
  const data::NpyArray labels = read_table(a, "mvs_points.npy", "<i4", 3),
                       points = read_table(a, "chunk_points.npy", "<f8", 7),
                       tracks = read_table(a, "chunk_tracks.npy", "<f8", 4);
  const std::size_t n = points.shape[0], base = m.points.size();
  if (labels.shape[0] != n)
    throw data::DataError(a.file("mvs_points.npy").string() + ": " + std::to_string(labels.shape[0]) + " labels for " +
                          std::to_string(n) + " points");
  const double* P = points.as<double>();
  const std::int32_t* L = labels.as<std::int32_t>();
  for (std::size_t i = 0; i < n; ++i, P += 7, L += 3) {
    data::ScenePoint q;
    q.X = {P[0], P[1], P[2]};
    q.rgb = {std::uint8_t(P[3]), std::uint8_t(P[4]), std::uint8_t(P[5])};
    q.error = P[6];
    m.points.push_back(std::move(q));
    m.material.push_back(static_cast<std::uint8_t>(L[0]));
    m.outlier.push_back(static_cast<std::uint8_t>(L[1]));
    m.reference.push_back(L[2]);
  }
  const double* T = tracks.as<double>();
  for (std::size_t i = 0; i < tracks.shape[0]; ++i, T += 4) {
    if (!(T[0] >= 0 && T[0] < double(n)))
      throw data::DataError(a.file("chunk_tracks.npy").string() + ": row " + std::to_string(i) + " names point " +
                            std::to_string(T[0]) + " of " + std::to_string(n));
    m.points[base + static_cast<std::size_t>(T[0])].track.push_back({static_cast<int>(T[1]), {T[2], T[3]}});
  }
  for (const auto& [name, s] : a.meta().at("mvs").at("materials").items()) {
    const int id = s.at("id").get<int>();
    if (id < 0 || id >= kMaterialCount) throw data::DataError(a.dir().string() + ": unknown material " + name);
    auto& t = m.stats[static_cast<std::size_t>(id)];
    t.candidates += s.at("candidates").get<std::size_t>(), t.kept += s.at("kept").get<std::size_t>();
    t.outliers += s.at("outliers").get<std::size_t>();
    t.interior_candidates += s.at("interior_candidates").get<std::size_t>();
    t.interior_kept += s.at("interior_kept").get<std::size_t>();
  }
}

void join_truth(const Artifact& a, ArtifactWriter& out, TruthWriter& truth) {
  const json index = json::parse(read_file(a.file("depth.json")));
  for (const auto& v : index.at("views")) {
    for (const auto& [what, f] : v.at("files").items()) out.link(f.get<std::string>(), a, f.get<std::string>());
    truth.add_written(v, index.at("width").get<int>(), index.at("height").get<int>());
  }
}

void merge(NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
  const DistrictParams p = read_params(ctx.params());
  TruthWriter truth(ctx.output("truth"));
  District d;
  for (const auto& c : chunks) {
    join_cameras(c.at("scene"), ctx.output("scene"), d.train, d.train_views);
    join_cameras(c.at("heldout"), ctx.output("heldout"), d.heldout, d.heldout_views);
    join_points(c.at("scene"), d.mvs);
    join_truth(c.at("truth"), ctx.output("truth"), truth);
  }
  write_district(ctx, p, std::move(d), truth);
}

}  // namespace

void register_district_node(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.scene.district", 1)
          .label("Synthetic district")
          .category("scene")
          .doc("The synthetic street repeated into a district of `blocks` blocks 40 m apart along X, each walked by "
               "its own camera (street_path with seed + block), for scale tests of hundreds to thousands of views. "
               "Streams: each view is rendered, written and matched by a windowed MVS (mvs_window training views on "
               "either side) before the next, so memory stays flat and time grows linearly with views. Chunked over "
               "the views (cluster job arrays): a chunk renders its views, and its training views' MVS neighbours "
               "too, so the merged outputs equal one run's. No mesh; same outputs and material ids as "
               "ibr.scene.synthetic.")
          .output("scene", DataType::Scene,
                  "training views, MVS points with tracks; mvs_points.npy (int32 [N,3]: material, outlier, reference)")
          .output("heldout", DataType::Scene, "held-out views: cameras and images, no points")
          .output("truth", DataType::DepthMaps, "every view's depth, normals and materials (as ibr.scene.synthetic)")
          .params(district_params())
          .run(run)
          .chunked({.items =
                        [](const InputMap&, const json& params) {
                          const DistrictParams p = district_params().read(params);
                          return p.blocks * p.street.views;
                        },
                    .block = 20,
                    .merge = merge,
                    .doc = "views"})
          .build());
}

}  // namespace ibrflow
