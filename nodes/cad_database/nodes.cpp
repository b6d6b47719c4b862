#include "ibrflow/cad_database/nodes.h"

#include "ibrflow/cad_database/hog.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/gl/context.h"

#include <spdlog/spdlog.h>

#include <set>
#include <sstream>

namespace ibrflow {

const ParamTable<cad_database::BuildOptions>& cad_database::param_table() {
  using P = BuildOptions;
  static const auto t =
      ParamTable<P>()
          .path("models", &P::models,
                "a folder of car models (one per subfolder, its model.obj or first mesh file; or mesh files in "
                "the folder: OBJ + MTL, PLY, glTF, ... through Assimp) or one mesh file; its content is the cache "
                "key")
          .text("exclude", &P::exclude,
                "';'-separated model names (folder or file names) left out: leave-one-model-out benchmarks")
          .choice("up_axis", &P::y_up, {{"y", true}, {"z", false}}, "the files' up axis (TORCS, ShapeNet: y)")
          .choice("length_axis", &P::length_axis, {{"auto", "auto"}, {"x", "x"}, {"y", "y"}},
                  "the horizontal axis (after up_axis) the model's length runs along; auto: the longer")
          .number("scale", &P::scale, 1e-6, 1e6, "m per file unit", "file units to metres (kept and recorded)")
          .number("size", &P::size, 32, 1024, "px", "side of the square renders")
          .group("Renders")
          .number("distance", &P::distance, 0.5, 1000.0, "m", "camera distance from the model's centre")
          .group("Renders")
          .number("azimuth_step_deg", &P::azimuth_step_deg, 1.0, 360.0, "deg",
                  "azimuths 0, step, ... below 360 (thesis: 10, 36 azimuths)")
          .group("Renders")
          .number("elevation_min_deg", &P::elevation_min_deg, -80.0, 80.0, "deg", "lowest camera elevation")
          .group("Renders")
          .number("elevation_max_deg", &P::elevation_max_deg, -80.0, 80.0, "deg", "highest camera elevation")
          .group("Renders")
          .number("elevation_step_deg", &P::elevation_step_deg, 0.1, 90.0, "deg", "elevation step (thesis: 0, 10, 20)")
          .group("Renders")
          .flag("strict", &P::strict,
                "a model that cannot be read or is degenerate fails the node; otherwise it is skipped with a "
                "warning and listed in database.json 'skipped'");
  return t;
}

namespace {

using namespace cad_database;

std::set<std::string> excluded(const std::string& list) {
  std::set<std::string> out;
  std::stringstream ss(list);
  for (std::string s; std::getline(ss, s, ';');) {
    while (!s.empty() && s.back() == ' ') s.pop_back();
    while (!s.empty() && s.front() == ' ') s.erase(s.begin());
    if (!s.empty()) out.insert(s);
  }
  return out;
}

NodeType database_node() {
  return NodeTypeBuilder("ibr.cad.database", 1)
      .label("CAD model database")
      .category("objects")
      .doc(
          "A database of car models for retrieval and detector training (thesis §4.3): each mesh read "
          "through Assimp, normalised (Z up, length along X, origin at the centre of its ground contact, "
          "scale kept in metres), checked (open borders, non-manifold edges, textures: warnings), and "
          "rendered from a grid of viewpoints (default: the thesis' 108, azimuth 0-350 deg by 10, "
          "elevation 0/10/20) with colour, mask and depth, plus a HOG shape descriptor per render. "
          "Unreadable or degenerate meshes are skipped and named (or fail the node when strict).")
      .output("database", DataType::ModelDatabase,
              "database.json (models, dimensions, viewpoints, skipped), MMM/VVV.png, .mask.png, .depth.npy, "
              "MMM/mesh.ply, descriptors.npy")
      .params(param_table())
      .run([](NodeContext& ctx) {
        const BuildOptions o = param_table().read(ctx.params());
        if (o.models.empty()) throw NodeError("param 'models' is empty: set a folder of car models or a mesh file");
        const std::filesystem::path root = ctx.resolve_path(o.models);
        if (!std::filesystem::exists(root)) throw NodeError("param 'models': " + root.string() + " does not exist");
        std::vector<Viewpoint> views;
        try {
          views = viewpoints(view_grid(o));
        } catch (const std::invalid_argument& e) {
          throw NodeError(std::string("viewpoints: ") + e.what());
        }
        const std::set<std::string> skip_names = excluded(o.exclude);
        std::vector<std::filesystem::path> files;
        for (const auto& f : model_files(root)) {
          const std::string name = f.stem() == "model" ? f.parent_path().filename().string() : f.stem().string();
          if (!skip_names.count(name)) files.push_back(f);
        }
        if (files.empty())
          throw NodeError("param 'models': no mesh file in " + root.string() +
                          (skip_names.empty() ? std::string() : " (after 'exclude')"));
        ArtifactWriter& out = ctx.output("database");
        json models = json::array(), skipped = json::array();
        std::vector<float> descriptors;
        std::size_t done = 0;
        const double total = static_cast<double>(files.size() * views.size());
        for (const auto& f : files) {
          ctx.check_cancel();
          NormalisedModel m;
          try {
            m = normalise_model(f, o);
            m.info.index = static_cast<int>(models.size());
            render_model(m, m.info.index, views, o.size, o.distance, out, descriptors, [&] {
              ctx.check_cancel();
              ctx.progress(static_cast<double>(++done) / total, "rendering " + m.info.name);
            });
          } catch (const NodeError& e) {
            if (o.strict) throw;
            ctx.log().warn("skipped {}: {}", f.string(), e.what());
            skipped.push_back({{"file", f.string()}, {"reason", e.what()}});
            continue;
          } catch (const gl::GlError& e) {
            throw NodeError(std::string("ibr.cad.database renders with headless OpenGL 4.5 (EGL): ") + e.what());
          }
          for (const auto& w : m.info.warnings) ctx.log().warn("{}: {}", m.info.name, w);
          ctx.log().info("{}: {:.2f} x {:.2f} x {:.2f} m, {} triangles", m.info.name, m.info.dimensions.x(),
                         m.info.dimensions.y(), m.info.dimensions.z(), m.info.triangles);
          models.push_back(model_to_json(m.info));
        }
        if (models.empty()) {
          std::string why;
          for (const auto& s : skipped)
            why += "\n  " + s.at("file").get<std::string>() + ": " + s.at("reason").get<std::string>();
          throw NodeError("no usable model in " + root.string() + ":" + why);
        }
        json vps = json::array();
        for (const auto& v : views)
          vps.push_back({{"index", v.index}, {"azimuth_deg", v.azimuth_deg}, {"elevation_deg", v.elevation_deg}});
        data::write_npy<float>(out.path("descriptors.npy"),
                               {models.size() * views.size(), static_cast<std::size_t>(descriptor_dims())},
                               descriptors.data());
        out.write_json(
            "database.json",
            {{"ibrflow_cad_database", 1},
             {"size", o.size},
             {"distance", o.distance},
             {"descriptor",
              {{"kind", "hog"}, {"crop_px", kDescriptorPx}, {"cell_px", kDescriptorCell}, {"dims", descriptor_dims()}}},
             {"viewpoints", vps},
             {"models", models},
             {"skipped", skipped}});
        out.meta()["models"] = models.size();
        out.meta()["viewpoints"] = views.size();
        out.meta()["skipped"] = skipped.size();
        ctx.progress(1.0, std::to_string(models.size()) + " models");
      })
      .build();
}

}  // namespace

void register_cad_database_nodes(Registry& registry) { registry.add(database_node()); }

}  // namespace ibrflow
