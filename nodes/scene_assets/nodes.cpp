#include "ibrflow/scene_assets/nodes.h"

#include "ibrflow/scene_assets/assets.h"
#include "ibrflow/data/mesh_refs.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/scene_synthetic/truth.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <sstream>

namespace ibrflow {

const ParamTable<scene_assets::AssetsParams>& scene_assets::param_table() {
  using P = AssetsParams;
  using scene_synthetic::kMaxSize, scene_synthetic::kMaxViews, scene_synthetic::kMinSize, scene_synthetic::kMinViews;
  static const auto t =
      ParamTable<P>()
          .path("scene_mesh", &P::scene_mesh,
                "the scene mesh file (OBJ + MTL, PLY, glTF); the materials and textures it names are part of the "
                "cache key")
          .references(data::mesh_references)
          .choice("up_axis", &P::y_up, {{"y", true}, {"z", false}}, "the files' up axis (TORCS/OBJ exports: y)")
          .path_list(
              "cars", &P::cars,
              "';'-separated car mesh files, absolute or relative to the graph file like other paths; may be empty")
          .references(data::mesh_references)
          .group("Cars")
          .number("car_spacing", &P::car_spacing, 0.0, 1000.0, "scene units",
                  "distance between car centres along the path")
          .group("Cars")
          .number("car_gap", &P::car_gap, 0.0, 1000.0, "scene units",
                  "free space kept between neighbouring cars: long cars are spaced further than car_spacing")
          .group("Cars")
          .number("car_offset", &P::car_offset, -1000.0, 1000.0, "scene units",
                  "distance of the row of cars from the path, towards look_dir")
          .group("Cars")
          .number("car_scale", &P::car_scale, 0.001, 1000.0, "factor", "scale of the car meshes")
          .group("Cars")
          .flag(
              "ground_raycast", [](P& p) -> bool& { return p.path.raycast_ground; },
              "find the ground under cameras and cars by casting a vertical ray on the scene mesh "
              "(highest up-facing triangle); otherwise use ground_height")
          .group("Ground")
          .number(
              "ground_height", [](P& p) -> double& { return p.path.ground; }, -1e6, 1e6, "scene units",
              "ground z when ground_raycast is off")
          .group("Ground")
          .enabled_if("ground_raycast", {false})
          .vec(
              "path_start", [](P& p) -> Eigen::Vector3d& { return p.path.start; }, -1e7, 1e7, "scene units",
              "first camera position; z is ignored when camera_height > 0")
          .group("Camera path")
          .vec(
              "path_end", [](P& p) -> Eigen::Vector3d& { return p.path.end; }, -1e7, 1e7, "scene units",
              "last camera position")
          .group("Camera path")
          .vec(
              "look_dir", [](P& p) -> Eigen::Vector3d& { return p.path.look_dir; }, -1e3, 1e3, "direction",
              "where every camera looks (world)")
          .group("Camera path")
          .number(
              "camera_height", [](P& p) -> double& { return p.path.height; }, 0.0, 1000.0, "scene units",
              "camera height above the ground; 0: use the path z as given")
          .group("Camera path")
          .number(
              "fov_deg", [](P& p) -> double& { return p.path.fov_deg; }, 5.0, 170.0, "deg", "diagonal field of view")
          .group("Camera path")
          .number(
              "views", [](P& p) -> int& { return p.path.views; }, kMinViews, kMaxViews, "views",
              "number of views along the camera path")
          .number(
              "heldout_every", [](P& p) -> int& { return p.path.heldout_every; }, 2, kMaxViews, "views",
              "every k-th view is held out: view i when i % k == min(k / 2, (views - 1) / 2)")
          .number(
              "width", [](P& p) -> int& { return p.path.width; }, kMinSize, kMaxSize, "px", "image width")
          .number(
              "height", [](P& p) -> int& { return p.path.height_px; }, kMinSize, kMaxSize, "px", "image height")
          .number(
              "seed", [](P& p) -> std::uint32_t& { return p.path.seed; }, 0, 4294967295.0, "",
              "random seed of camera jitter and MVS")
          .number(
              "mvs_ncc_threshold", [](P& p) -> double& { return p.mvs.ncc_threshold; }, -1.0, 1.0, "NCC",
              "a view is photo-consistent when the warped 7x7 patch NCC is at least this")
          .group("MVS")
          .number(
              "mvs_noise", [](P& p) -> double& { return p.mvs.noise; }, 0.0, 1.0, "scene units",
              "std of the Gaussian noise per MVS point, per axis")
          .group("MVS")
          .number(
              "mvs_outliers", [](P& p) -> double& { return p.mvs.outlier_fraction; }, 0.0, 0.5, "fraction",
              "share of kept points moved to a wrong depth")
          .group("MVS")
          .number(
              "mvs_samples", [](P& p) -> double& { return p.mvs.sample_density; }, 0.0001, 1.0, "fraction of pixels",
              "candidate samples per pixel per view")
          .group("MVS")
          .number(
              "mvs_min_views", [](P& p) -> int& { return p.mvs.min_views; }, 2, kMaxViews, "views",
              "views a point must be photo-consistent in")
          .group("MVS")
          .flag("mesh", &P::mesh, "store the ground-truth triangle mesh in the scene (Scene::mesh)")
          .embed(scene_synthetic::exposure_param_table(), &P::exposure, "", "Exposure");
  return t;
}

namespace {

using namespace ibrflow::scene_synthetic;
using Eigen::Vector3d;

// Cars in a row beside the path: centred on its middle, car_offset metres
// towards where the cameras look, car_spacing apart along it (further where
// long cars need car_gap free between them), length along the path, wheels
// (lowest vertex) on the ground found under each centre.
// Returns the cars as ground-truth objects (TruthWriter::set_objects): car
// i is instance i + 1.
json place_cars(SceneModel& model, const std::vector<std::filesystem::path>& cars,
                const scene_assets::AssetsParams& o) {
  const scene_assets::PathSpec& p = o.path;
  const SceneModel scene_only = model;  // cars stand on the scene, not on each other
  Vector3d along = p.end - p.start, side = p.look_dir;
  along.z() = side.z() = 0;
  if (along.norm() == 0) along = Vector3d::UnitX();
  along.normalize();
  side = side.norm() > 0 ? side.normalized() : Vector3d(-along.y(), along.x(), 0);
  const Vector3d mid = 0.5 * (p.start + p.end);
  std::vector<SceneModel> meshes;
  std::vector<double> lengths;
  for (const auto& c : cars) {
    meshes.push_back(scene_assets::load_mesh(c, scene_assets::Role::kCar, o.y_up));
    lengths.push_back(o.car_scale * scene_assets::bounds(meshes.back()).sizes().x());  // x is laid along the path
  }
  const std::vector<double> at_k = scene_assets::row_offsets(lengths, o.car_spacing, o.car_gap);
  json objects = json::array();
  for (std::size_t i = 0; i < cars.size(); ++i) {
    SceneModel& car = meshes[i];
    for (auto& part : car.parts) part.instance = static_cast<std::uint16_t>(i + 1);
    const auto b = scene_assets::bounds(car);
    const Vector3d at = mid + o.car_offset * side + at_k[i] * along;
    const double z = scene_assets::ground_at(p, scene_only, at.x(), at.y());
    Eigen::Affine3d xf = Eigen::Affine3d::Identity();
    xf.translate(Vector3d(at.x(), at.y(), z));
    xf.rotate(Eigen::AngleAxisd(std::atan2(along.y(), along.x()), Vector3d::UnitZ()));
    xf.scale(o.car_scale);
    // The database's model frame: ground contact centred at the origin.
    const Eigen::Matrix4d model_to_world = xf.matrix();
    xf.translate(Vector3d(-b.center().x(), -b.center().y(), -b.min().z()));
    scene_assets::append(model, car, xf);
    const Vector3d dims = o.car_scale * b.sizes();
    const std::string name =
        cars[i].stem() == "model" ? cars[i].parent_path().filename().string() : cars[i].stem().string();
    objects.push_back({{"id", i + 1},
                       {"model", cars[i].string()},
                       {"name", name},
                       {"dimensions", {dims.x(), dims.y(), dims.z()}},
                       {"model_to_world", data::matrix_to_json(model_to_world)},
                       {"scale", o.car_scale}});
  }
  return objects;
}

NodeType assets_node() {
  // 2: cars longer than car_spacing are spaced by their lengths (car_gap) instead of interpenetrating.
  // 3: the truth names each car: NNNN.instance.png, boxes per view, model file and pose.
  return NodeTypeBuilder("ibr.scene.assets", 3)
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
              "NNNN.material.png; depth.json as for ibr.scene.synthetic; with cars also NNNN.instance.png "
              "(16-bit car id) and depth.json 'objects' (model file, dimensions, model_to_world) and per "
              "view each car's visible and amodal box")
      .params(scene_assets::param_table())
      .run([](NodeContext& ctx) {
        scene_assets::AssetsParams o = scene_assets::param_table().read(ctx.params());
        const std::filesystem::path mesh = ctx.resolve_path(o.scene_mesh);
        if (mesh.empty()) throw NodeError("param 'scene_mesh' is empty: set the scene mesh file");
        StreetSpec limits;  // the synthetic node's limits on views and pixels
        limits.views = o.path.views;
        limits.heldout_every = o.path.heldout_every;
        limits.width = o.path.width;
        limits.height = o.path.height_px;
        check_street_spec(limits);
        if (o.path.look_dir.norm() == 0) throw NodeError("param 'look_dir' is zero");
        ctx.progress(0.0, "loading " + mesh.filename().string());
        SceneModel model = scene_assets::load_mesh(mesh, scene_assets::Role::kScene, o.y_up);
        std::vector<std::filesystem::path> cars;
        for (const auto& c : split_path_list(o.cars)) cars.push_back(ctx.resolve_path(c));
        const auto path = scene_assets::camera_path(o.path, model);
        json objects = place_cars(model, cars, o);
        o.mvs.seed = o.path.seed;  // one seed for the camera jitter and its simulated MVS
        json info = {{"generator", "ibr.scene.assets"},
                     {"scene_mesh", mesh.string()},
                     {"cars", o.cars},
                     {"seed", o.path.seed},
                     {"views", o.path.views},
                     {"heldout_every", o.path.heldout_every},
                     {"frame", "Z up (files rotated from up_axis)"},
                     {"materials", material_table()}};
        Generated g = generate_from_model(std::move(model), path, o.mvs, o.mesh, "ibr.scene.assets",
                                          "ibr.scene.assets " + mesh.filename().string(), info,
                                          [&](double f, const std::string& msg) {
                                            ctx.check_cancel();
                                            ctx.progress(f, msg);
                                          });
        g.objects = std::move(objects);
        scene_synthetic::ExposureJitter jitter = o.exposure;
        jitter.seed = o.path.seed;
        jitter_exposure(g, jitter);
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
