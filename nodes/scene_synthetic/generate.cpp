#include "ibrflow/scene_synthetic/generate.h"

#include "ibrflow/data/npy.h"
#include "ibrflow/gl/gl.h"
#include "ibrflow/node.h"
#include "ibrflow/scene_synthetic/truth.h"

#include <optional>

namespace ibrflow::scene_synthetic {
namespace {

json spec_json(const StreetSpec& s, const MvsParams& m) {
  return {{"generator", "ibr.scene.synthetic"},
          {"seed", s.seed},
          {"views", s.views},
          {"heldout_every", s.heldout_every},
          {"heldout_distance", s.heldout_distance},
          {"units", "m"},
          {"frame", "Z up, X along the street, +Y towards the facades"},
          {"mvs",
           {{"ncc_threshold", m.ncc_threshold},
            {"noise", m.noise},
            {"outlier_fraction", m.outlier_fraction},
            {"sample_density", m.sample_density},
            {"min_views", m.min_views},
            {"patch", 2 * kPatchRadius + 1},
            {"min_patch_std", kMinPatchStd},
            {"image_noise", m.image_noise},
            {"colour_sigma", m.colour_sigma}}},
          {"materials", material_table()}};
}

void report(const std::function<void(double, const std::string&)>& p, double f, const std::string& m) {
  if (p) p(f, m);
}

}  // namespace

Generated generate(const StreetSpec& spec, const MvsParams& mp, bool with_mesh,
                   const std::function<void(double, const std::string&)>& progress) {
  check_street_spec(spec);
  report(progress, 0.0, "building the street");
  return generate_from_model(build_street(spec), street_path(spec), mp, with_mesh, "ibr.scene.synthetic",
                             "ibr.scene.synthetic seed " + std::to_string(spec.seed), spec_json(spec, mp), progress);
}

std::optional<StreetSpec> street_spec_of(const data::Scene& scene) {
  const json& info = scene.extra.contains("synthetic") ? scene.extra.at("synthetic") : json();
  if (!info.is_object() || info.value("generator", "") != "ibr.scene.synthetic" || scene.cameras.empty())
    return std::nullopt;
  StreetSpec s;  // texture_scale stays 0, as the node has it: picked from the size
  s.seed = info.at("seed").get<std::uint32_t>();
  s.views = info.at("views").get<int>();
  s.heldout_every = info.at("heldout_every").get<int>();
  s.heldout_distance = info.value("heldout_distance", 1.0);
  s.width = scene.cameras.front().width;
  s.height = scene.cameras.front().height;
  return s;
}

Generated generate_from_model(SceneModel model, std::vector<PathView> path, const MvsParams& mp, bool with_mesh,
                              const std::string& node, const std::string& source, const json& info,
                              const std::function<void(double, const std::string&)>& progress) {
  Generated g;
  g.model = std::move(model);
  g.path = std::move(path);
  // Rendering takes about a third of the time, MVS the rest.
  {
    std::optional<Renderer> renderer;
    try {
      renderer.emplace(g.model);
    } catch (const gl::GlError& e) {
      throw NodeError(node + " renders with headless OpenGL 4.5 (EGL): " + e.what());
    }
    g.gl_summary = renderer->gl_info().summary();
    for (const auto& v : g.path) {
      g.renders.push_back(renderer->render(v.camera));
      report(progress, 0.05 + 0.3 * static_cast<double>(v.index + 1) / static_cast<double>(g.path.size()),
             "rendered " + v.camera.name);
    }
  }
  std::vector<ViewRender> train_renders;
  for (auto* s : {&g.train, &g.heldout}) {
    s->format = "synthetic";
    s->source = source;
  }
  for (const auto& v : g.path) {
    data::Scene& s = v.heldout ? g.heldout : g.train;
    s.cameras.push_back(v.camera);
    (v.heldout ? g.heldout_views : g.train_views).push_back(v.index);
    if (!v.heldout) train_renders.push_back(g.renders[static_cast<std::size_t>(v.index)]);
  }
  g.mvs = simulate_mvs(g.train.cameras, train_renders, mp, [&](int done, int total) {
    report(progress, 0.35 + 0.6 * done / total,
           "MVS: reference view " + std::to_string(done) + "/" + std::to_string(total));
  });
  g.train.points = g.mvs.points;
  if (with_mesh) g.train.mesh = g.model.to_trimesh(&g.face_materials);
  g.train.extra["synthetic"] = info;
  g.train.extra["synthetic"]["split"] = "train";
  g.train.extra["synthetic"]["path_indices"] = g.train_views;
  g.train.extra["synthetic"]["mvs_stats"] = g.mvs.stats_json();
  g.heldout.extra["synthetic"] = info;
  g.heldout.extra["synthetic"]["split"] = "heldout";
  g.heldout.extra["synthetic"]["path_indices"] = g.heldout_views;
  return g;
}

void write_generated(const Generated& g, ArtifactWriter& scene, ArtifactWriter& heldout, ArtifactWriter& truth) {
  auto images = [&](const std::vector<int>& idx) {
    std::vector<cv::Mat> out;
    for (int i : idx) out.push_back(g.renders[static_cast<std::size_t>(i)].rgb);
    return out;
  };
  data::write_scene(scene, g.train, images(g.train_views));
  write_mvs_labels(scene, g.mvs);
  if (g.train.mesh)
    data::write_npy<std::uint8_t>(scene.path("mesh_materials.npy"), {g.face_materials.size()}, g.face_materials.data());
  data::write_scene(heldout, g.heldout, images(g.heldout_views));

  TruthWriter tw(truth);
  if (!g.objects.is_null()) tw.set_objects(g.model, g.objects);
  int train_i = 0, held_i = 0;
  for (const auto& v : g.path)
    tw.add(v, v.heldout ? held_i++ : train_i++, g.renders[static_cast<std::size_t>(v.index)]);
  tw.finish("m");
}

}  // namespace ibrflow::scene_synthetic
