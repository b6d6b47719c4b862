#include "ibrflow/scene_assets/nodes.h"

#include "ibrflow/scene_assets/assets.h"
#include "ibrflow/data/mesh_refs.h"
#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/scene_synthetic/truth.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

namespace ibrflow {
namespace {

using namespace ibrflow::scene_synthetic;
using Eigen::Vector3d;

Vector3d vec3(const NodeContext& ctx, const std::string& name) {
  const auto v = ctx.param<std::vector<double>>(name);
  if (v.size() != 3) throw NodeError("param '" + name + "' needs 3 values");
  return {v[0], v[1], v[2]};
}

// Cars in a row beside the path: centred on its middle, car_offset metres
// towards where the cameras look, car_spacing apart along it, length along
// the path, wheels (lowest vertex) on the ground found under each centre.
void place_cars(SceneModel& model, const std::vector<std::filesystem::path>& cars, const scene_assets::PathSpec& p,
                double spacing, double offset, double scale, bool y_up) {
  const SceneModel scene_only = model;  // cars stand on the scene, not on each other
  Vector3d along = p.end - p.start, side = p.look_dir;
  along.z() = side.z() = 0;
  if (along.norm() == 0) along = Vector3d::UnitX();
  along.normalize();
  side = side.norm() > 0 ? side.normalized() : Vector3d(-along.y(), along.x(), 0);
  const Vector3d mid = 0.5 * (p.start + p.end);
  for (std::size_t i = 0; i < cars.size(); ++i) {
    const SceneModel car = scene_assets::load_mesh(cars[i], scene_assets::Role::kCar, y_up);
    const auto b = scene_assets::bounds(car);
    const double k = static_cast<double>(i) - 0.5 * static_cast<double>(cars.size() - 1);
    const Vector3d at = mid + offset * side + k * spacing * along;
    const double z = scene_assets::ground_at(p, scene_only, at.x(), at.y());
    Eigen::Affine3d xf = Eigen::Affine3d::Identity();
    xf.translate(Vector3d(at.x(), at.y(), z));
    xf.rotate(Eigen::AngleAxisd(std::atan2(along.y(), along.x()), Vector3d::UnitZ()));
    xf.scale(scale);
    xf.translate(Vector3d(-b.center().x(), -b.center().y(), -b.min().z()));
    scene_assets::append(model, car, xf);
  }
}

NodeType assets_node() {
  return NodeTypeBuilder("ibr.scene.assets", 1)
      .label("Scene from assets")
      .category("scene")
      .doc(
          "Ground-truth scene from asset files: a textured scene mesh (OBJ/PLY/glTF, via Assimp; "
          "textures from its MTL, relative to the model) with car meshes placed on its ground, "
          "photographed along a straight camera path. Rendered and MVS-simulated exactly as "
          "ibr.scene.synthetic (same outputs and MVS knobs). Material ids: scene faces facing up "
          "(within 45 deg) 2 ground, other scene faces 1 facade; car faces of materials named "
          "glass/window or dark in their texture (luma at the face < min(0.25, half the mesh's median)) 5 car window, "
          "other car "
          "faces 4 car paint. "
          "Positions are in the Z-up world frame (up_axis y rotates files (x,y,z) -> (x,-z,y)). "
          "Defaults frame a stretch of ../shared/data/street-1 with houses on one side.")
      .output("scene", DataType::Scene,
              "training views, MVS points with tracks, the ground-truth mesh when 'mesh' is set; "
              "mvs_points.npy (int32 [N,3]: material, outlier, reference view), mesh_materials.npy")
      .output("heldout", DataType::Scene, "held-out views: cameras and images, no points")
      .output("truth", DataType::DepthMaps,
              "every view: NNNN.depth.npy (float32 camera Z, 0 = none), NNNN.normal.npy, "
              "NNNN.material.png; depth.json as for ibr.scene.synthetic")
      .param_path(
          "scene_mesh", "",
          "the scene mesh file (OBJ + MTL, PLY, glTF); the materials and textures it names are part of the cache key")
      .references(data::mesh_references)
      .param_enum("up_axis", "y", {"y", "z"}, "the files' up axis (TORCS/OBJ exports: y)")
      .param_path_list(
          "cars", "",
          "';'-separated car mesh files, absolute or relative to the graph file like other paths; may be empty")
      .references(data::mesh_references)
      .param_float("car_spacing", 6.0, 0.0, 1000.0, "scene units", "distance between car centres along the path")
      .param_float("car_offset", 7.0, -1000.0, 1000.0, "scene units",
                   "distance of the row of cars from the path, towards look_dir")
      .param_float("car_scale", 1.0, 0.001, 1000.0, "factor", "scale of the car meshes")
      .param_bool("ground_raycast", true,
                  "find the ground under cameras and cars by casting a vertical ray on the scene mesh "
                  "(highest up-facing triangle); otherwise use ground_height")
      .param_float("ground_height", 0.0, -1e6, 1e6, "scene units", "ground z when ground_raycast is off")
      .param_vec("path_start", {575, 41.5, 0}, -1e7, 1e7, "scene units",
                 "first camera position; z is ignored when camera_height > 0")
      .param_vec("path_end", {603, 47.9, 0}, -1e7, 1e7, "scene units", "last camera position")
      .param_vec("look_dir", {0.22, -0.97, 0.0}, -1e3, 1e3, "direction", "where every camera looks (world)")
      .param_float("camera_height", 1.7, 0.0, 1000.0, "scene units",
                   "camera height above the ground; 0: use the path z as given")
      .param_float("fov_deg", 75.0, 5.0, 170.0, "deg", "diagonal field of view")
      .param_int("views", 16, kMinViews, kMaxViews, "views", "number of views along the camera path")
      .param_int("heldout_every", 8, 2, kMaxViews, "views",
                 "every k-th view is held out: view i when i % k == min(k / 2, (views - 1) / 2)")
      .param_int("width", 512, kMinSize, kMaxSize, "px", "image width")
      .param_int("height", 384, kMinSize, kMaxSize, "px", "image height")
      .param_int("seed", 1, 0, 4294967295.0, "", "random seed of camera jitter and MVS")
      .param_float("mvs_ncc_threshold", 0.7, -1.0, 1.0, "NCC",
                   "a view is photo-consistent when the warped 7x7 patch NCC is at least this")
      .param_float("mvs_noise", 0.005, 0.0, 1.0, "scene units", "std of the Gaussian noise per MVS point, per axis")
      .param_float("mvs_outliers", 0.02, 0.0, 0.5, "fraction", "share of kept points moved to a wrong depth")
      .param_float("mvs_samples", 0.01, 0.0001, 1.0, "fraction of pixels", "candidate samples per pixel per view")
      .param_int("mvs_min_views", 2, 2, kMaxViews, "views", "views a point must be photo-consistent in")
      .param_bool("mesh", true, "store the ground-truth triangle mesh in the scene (Scene::mesh)")
      .run([](NodeContext& ctx) {
        const std::filesystem::path mesh = ctx.path_param("scene_mesh");
        if (mesh.empty()) throw NodeError("param 'scene_mesh' is empty: set the scene mesh file");
        StreetSpec limits;  // the synthetic node's limits on views and pixels
        limits.views = ctx.param<int>("views");
        limits.heldout_every = ctx.param<int>("heldout_every");
        limits.width = ctx.param<int>("width");
        limits.height = ctx.param<int>("height");
        check_street_spec(limits);
        scene_assets::PathSpec p;
        p.start = vec3(ctx, "path_start");
        p.end = vec3(ctx, "path_end");
        p.look_dir = vec3(ctx, "look_dir");
        if (p.look_dir.norm() == 0) throw NodeError("param 'look_dir' is zero");
        p.height = ctx.param<double>("camera_height");
        p.fov_deg = ctx.param<double>("fov_deg");
        p.views = limits.views;
        p.heldout_every = limits.heldout_every;
        p.width = limits.width;
        p.height_px = limits.height;
        p.seed = static_cast<std::uint32_t>(ctx.param<long long>("seed"));
        p.raycast_ground = ctx.param<bool>("ground_raycast");
        p.ground = ctx.param<double>("ground_height");
        const bool y_up = ctx.param<std::string>("up_axis") == "y";
        ctx.progress(0.0, "loading " + mesh.filename().string());
        SceneModel model = scene_assets::load_mesh(mesh, scene_assets::Role::kScene, y_up);
        std::vector<std::filesystem::path> cars;
        for (const auto& c : ctx.path_list_param("cars")) cars.push_back(c);
        const auto path = scene_assets::camera_path(p, model);
        place_cars(model, cars, p, ctx.param<double>("car_spacing"), ctx.param<double>("car_offset"),
                   ctx.param<double>("car_scale"), y_up);
        MvsParams m;
        m.seed = p.seed;
        m.ncc_threshold = ctx.param<double>("mvs_ncc_threshold");
        m.noise = ctx.param<double>("mvs_noise");
        m.outlier_fraction = ctx.param<double>("mvs_outliers");
        m.sample_density = ctx.param<double>("mvs_samples");
        m.min_views = ctx.param<int>("mvs_min_views");
        json info = {{"generator", "ibr.scene.assets"},
                     {"scene_mesh", mesh.string()},
                     {"cars", ctx.param<std::string>("cars")},
                     {"seed", p.seed},
                     {"views", p.views},
                     {"heldout_every", p.heldout_every},
                     {"frame", "Z up (files rotated from up_axis)"},
                     {"materials", material_table()}};
        const Generated g = generate_from_model(std::move(model), path, m, ctx.param<bool>("mesh"), "ibr.scene.assets",
                                                "ibr.scene.assets " + mesh.filename().string(), info,
                                                [&](double f, const std::string& msg) {
                                                  ctx.check_cancel();
                                                  ctx.progress(f, msg);
                                                });
        ctx.log().info("{}", g.gl_summary);
        ctx.log().info("{} triangles, {} cars, {} training + {} held-out views, {} MVS points",
                       g.model.triangle_count(), cars.size(), g.train.cameras.size(), g.heldout.cameras.size(),
                       g.mvs.points.size());
        for (int id = 1; id < kMaterialCount; ++id) {
          const auto& st = g.mvs.stats[static_cast<std::size_t>(id)];
          if (st.candidates)
            ctx.log().info("MVS coverage {}: {}/{} = {:.3f}", material_name(id), st.kept, st.candidates, st.coverage());
        }
        write_generated(g, ctx.output("scene"), ctx.output("heldout"), ctx.output("truth"));
        ctx.progress(1.0, "written");
      })
      .build();
}

}  // namespace

void register_scene_assets_nodes(Registry& registry) { registry.add(assets_node()); }

}  // namespace ibrflow
