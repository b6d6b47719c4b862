#include "ibrflow/scene_import/nodes.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/scene.h"
#include "ibrflow/scene_import/import.h"

#include <spdlog/spdlog.h>

namespace ibrflow {

const ParamTable<scene_import::ImportParams>& scene_import::param_table() {
  using P = ImportParams;
  static const auto t = ParamTable<P>()
                            .path("path", &P::path,
                                  "scene folder or file; give the project folder (holding sparse/ and images/) so "
                                  "the images are part of the cache key")
                            .choice(
                                "format", [](P& p) -> Format& { return p.options.format; }, format_names(),
                                "input format; auto decides by which files exist")
                            .path(
                                "images", [](P& p) -> std::filesystem::path& { return p.options.images_dir; },
                                "image folder, if not the format's usual place (empty: usual place)")
                            .advanced()
                            .flag(
                                "normalise", [](P& p) -> bool& { return p.options.normalise; },
                                "recentre (median camera centre at the origin) and rescale (unit median "
                                "camera-to-point distance) for precision");
  return t;
}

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
      .params(scene_import::param_table())
      .run([](NodeContext& ctx) {
        scene_import::ImportParams p = scene_import::param_table().read(ctx.params());
        const fs::path path = ctx.resolve_path(p.path.string());
        if (path.empty()) throw NodeError("param 'path' is empty: set the scene folder or file");
        scene_import::ImportOptions& o = p.options;
        o.images_dir = ctx.resolve_path(o.images_dir.string());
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
