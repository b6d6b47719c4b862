#include "ibrflow/scene_import/nodes.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/scene.h"
#include "ibrflow/scene_import/import.h"

#include <spdlog/spdlog.h>

namespace ibrflow {
namespace {

NodeType import_node() {
  return NodeTypeBuilder("ibr.scene.import", 1)
      .label("Import scene")
      .category("scene")
      .doc(
          "Reads a calibrated scene made by another tool: COLMAP sparse models (text or binary, "
          "with dense fused.ply / meshed-*.ply when present), Bundler v0.3 (bundle.out + list.txt) "
          "or NeRF/Instant-NGP transforms.json. Distorted cameras are undistorted to pinhole with "
          "their images; the scene is recentred and rescaled, keeping the transform back.")
      .output("scene", DataType::Scene,
              "cameras (pinhole), undistorted images, points with their tracks, optional mesh; "
              "extra holds format, detected_from and warnings")
      .param_path("path", "",
                  "scene folder or file; give the project folder (holding sparse/ and images/) so "
                  "the images are part of the cache key")
      .param_enum("format", "auto", {"auto", "colmap-text", "colmap-bin", "bundler", "nerf"},
                  "input format; auto decides by which files exist")
      .param_path("images", "", "image folder, if not the format's usual place (empty: usual place)")
      .param_bool("normalise", true,
                  "recentre (median camera centre at the origin) and rescale (unit median "
                  "camera-to-point distance) for precision")
      .run([](NodeContext& ctx) {
        const fs::path path = ctx.path_param("path");
        if (path.empty()) throw NodeError("param 'path' is empty: set the scene folder or file");
        scene_import::ImportOptions o;
        o.format =
            scene_import::format_from_string(ctx.param<std::string>("format")).value_or(scene_import::Format::Auto);
        o.normalise = ctx.param<bool>("normalise");
        o.images_dir = ctx.path_param("images");
        // Reading and undistorting is most of the work; writing the PNGs the rest.
        o.progress = [&](double f, const std::string& m) { ctx.progress(0.8 * f, m); };
        o.check_cancel = [&] { ctx.check_cancel(); };
        scene_import::Imported r;
        try {
          r = scene_import::import_scene(path, o);
        } catch (const data::DataError& e) {
          throw NodeError(e.what());
        }
        for (const auto& w : r.warnings) ctx.log().warn("{}", w);
        ctx.log().info("{}: {} from {}, {} views, {} points", r.scene.source, r.scene.format, r.detected_from,
                       r.scene.cameras.size(), r.scene.points.size());
        ctx.progress(0.8, "writing the scene");
        data::write_scene(ctx.output("scene"), std::move(r.scene), r.images);
        ctx.progress(1.0, "done");
      })
      .build();
}

}  // namespace

void register_scene_import_nodes(Registry& registry) { registry.add(import_node()); }

}  // namespace ibrflow
