#include "ibrflow/scene_synthetic/nodes.h"

#include "ibrflow/param_table.h"
#include "ibrflow/scene_synthetic/generate.h"

#include <spdlog/spdlog.h>

namespace ibrflow {
namespace {

using namespace ibrflow::scene_synthetic;

struct SyntheticParams {
  StreetSpec street;
  MvsParams mvs;
  bool mesh = true;
  ExposureJitter exposure;
};

// Params named once: each bound to its StreetSpec / MvsParams field.
const ParamTable<SyntheticParams>& synthetic_params() {
  using P = SyntheticParams;
  static const auto t =
      ParamTable<P>()
          .number(
              "views", [](P& p) -> int& { return p.street.views; }, kMinViews, kMaxViews, "views",
              "number of views along the camera path")
          .number(
              "heldout_every", [](P& p) -> int& { return p.street.heldout_every; }, 2, kMaxViews, "views",
              "every k-th view is held out: view i when i % k == min(k / 2, (views - 1) / 2)")
          .number(
              "heldout_distance", [](P& p) -> double& { return p.street.heldout_distance; }, 1.0, kMaxHeldoutDistance,
              "x path distance",
              "held-out cameras back away from the point they look at to this multiple of their distance on the "
              "path (novel views off the capture; 1: on the path)")
          .number(
              "width", [](P& p) -> int& { return p.street.width; }, kMinSize, kMaxSize, "px", "image width")
          .number(
              "height", [](P& p) -> int& { return p.street.height; }, kMinSize, kMaxSize, "px",
              "image height; the field of view is 75 deg on the diagonal at any size")
          .number(
              "seed", [](P& p) -> std::uint32_t& { return p.street.seed; }, 0, 4294967295.0, "",
              "random seed of textures, leaves, car colour and camera jitter")
          .number(
              "mvs_ncc_threshold", [](P& p) -> double& { return p.mvs.ncc_threshold; }, -1.0, 1.0, "NCC",
              "a view is photo-consistent when the warped 7x7 patch NCC is at least this")
          .group("MVS")
          .number(
              "mvs_noise", [](P& p) -> double& { return p.mvs.noise; }, 0.0, 1.0, "scene units (m)",
              "standard deviation of the Gaussian noise added to each MVS point, per axis")
          .group("MVS")
          .number(
              "mvs_outliers", [](P& p) -> double& { return p.mvs.outlier_fraction; }, 0.0, 0.5, "fraction",
              "share of kept points moved along the reference ray to a wrong depth (x0.5-0.9 or x1.1-1.6)")
          .group("MVS")
          .number(
              "mvs_samples", [](P& p) -> double& { return p.mvs.sample_density; }, 0.0001, 1.0, "fraction of pixels",
              "candidate surface samples per pixel of each training view (jittered grid)")
          .group("MVS")
          .number(
              "mvs_min_views", [](P& p) -> int& { return p.mvs.min_views; }, 2, kMaxViews, "views",
              "training views (reference included) a point must be photo-consistent in")
          .group("MVS")
          .flag("mesh", &P::mesh, "store the ground-truth triangle mesh in the scene (Scene::mesh)")
          .embed(exposure_param_table(), &P::exposure, "", "Exposure");
  return t;
}

NodeType synthetic_node() {
  return NodeTypeBuilder("ibr.scene.synthetic", 1)
      .label("Synthetic street")
      .category("scene")
      .doc(
          "Procedural street with ground truth, from a seed and no input files (the embedded "
          "default sample). A brick facade facing the camera, a slanted stone facade, a fluted "
          "pillar, road and pavement, a bush of random leaves, and a car with view-dependent "
          "reflective paint and dark reflective windows, photographed by a camera walking along "
          "the street. Rendered with OpenGL (headless EGL). MVS is simulated on the training "
          "views: 7x7 patches warped by the ground-truth tangent plane must match (NCC) in other "
          "views, so paint, glass and leaves come out sparse; then noise and outliers are added. "
          "Scene units are metres, Z up. Material ids: 0 none/sky, 1 facade, 2 ground, 3 "
          "vegetation, 4 car paint, 5 car window, 6 pillar, 7 car tyre.")
      .output("scene", DataType::Scene,
              "training views (8-bit sRGB images), MVS points with tracks (observations at the "
              "true projections), the ground-truth mesh when 'mesh' is set; mvs_points.npy "
              "(int32 [N,3]: material, outlier, reference view), mesh_materials.npy (uint8 per face)")
      .output("heldout", DataType::Scene, "held-out views: cameras and images, no points")
      .output("truth", DataType::DepthMaps,
              "every view (training and held-out, NNNN = index along the path): NNNN.depth.npy "
              "(float32 camera Z, 0 = none), NNNN.normal.npy (float32 HxWx3, world frame, towards "
              "the camera), NNNN.material.png (8-bit ids); depth.json lists views, splits, "
              "cameras and the material table")
      .params(synthetic_params())
      .run([](NodeContext& ctx) {
        SyntheticParams p = synthetic_params().read(ctx.params());
        p.mvs.seed = p.street.seed;  // one seed for the street and its simulated MVS
        const StreetSpec& s = p.street;
        Generated g = generate(s, p.mvs, p.mesh, [&](double f, const std::string& msg) {
          ctx.check_cancel();
          ctx.progress(f, msg);
        });
        p.exposure.seed = s.seed;
        jitter_exposure(g, p.exposure);
        ctx.log().info("{}", g.gl_summary);
        ctx.log().info("{} triangles, {} training + {} held-out views, {} MVS points", g.model.triangle_count(),
                       g.train.cameras.size(), g.heldout.cameras.size(), g.mvs.points.size());
        for (int id = 1; id < kMaterialCount; ++id) {
          const auto& st = g.mvs.stats[static_cast<std::size_t>(id)];
          ctx.log().info("MVS coverage {}: {}/{} = {:.3f}", material_name(id), st.kept, st.candidates, st.coverage());
        }
        write_generated(g, ctx.output("scene"), ctx.output("heldout"), ctx.output("truth"));
        ctx.progress(1.0, "written");
      })
      .build();
}

}  // namespace

void register_scene_synthetic_nodes(Registry& registry) {
  registry.add(synthetic_node());
  register_district_node(registry);
}

}  // namespace ibrflow
