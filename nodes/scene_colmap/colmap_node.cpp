// ibr.scene.colmap: a calibrated scene from a folder of photos, by running
// the installed COLMAP (feature extraction -> matching -> mapping ->
// undistortion) and importing its undistorted model.
#include "ibrflow/scene_colmap/nodes.h"

#include "ibrflow/data/scene.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/scene_import/import.h"
#include "subprocess.h"

#include <spdlog/spdlog.h>

#include <cstdint>
#include <fstream>

namespace ibrflow::scene_colmap {
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kImageExt{".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp"};

std::size_t count_images(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (e.is_regular_file() && std::find(kImageExt.begin(), kImageExt.end(), ext) != kImageExt.end()) ++n;
  }
  return n;
}

// images.bin starts with the number of registered images (uint64, LE).
std::uint64_t registered_images(const fs::path& model) {
  std::ifstream in(model / "images.bin", std::ios::binary);
  std::uint64_t n = 0;
  if (!in.read(reinterpret_cast<char*>(&n), sizeof n)) return 0;
  return n;
}

// The mapper may split the photos into several models: take the largest.
fs::path largest_model(const fs::path& sparse) {
  fs::path best;
  std::uint64_t most = 0;
  if (!fs::is_directory(sparse)) return best;
  for (const auto& e : fs::directory_iterator(sparse))
    if (e.is_directory() && fs::exists(e.path() / "images.bin"))
      if (const auto n = registered_images(e.path()); n > most) most = n, best = e.path();
  return best;
}

bool colmap_has_cuda(const std::string& colmap, const fs::path& log) {
  const fs::path out = log.parent_path() / "colmap-help.txt";
  try {
    run_process({colmap, "-h"}, out, {});
    return read_file(out).find("with CUDA") != std::string::npos &&
           read_file(out).find("without CUDA") == std::string::npos;
  } catch (const std::exception&) {
    return false;
  }
}

// Choices whose words are the values COLMAP takes.
std::vector<std::pair<std::string, std::string>> verbatim(const std::vector<std::string>& words) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& w : words) out.emplace_back(w, w);
  return out;
}

void run(NodeContext& ctx) {
  const ColmapParams o = param_table().read(ctx.params());
  const fs::path photos = ctx.resolve_path(o.images);
  if (photos.empty() || !fs::is_directory(photos))
    throw NodeError("param 'images': '" + photos.string() + "' is not a folder of photos");
  const std::size_t n_photos = count_images(photos);
  if (n_photos < 2)
    throw NodeError("param 'images': '" + photos.string() + "' holds " + std::to_string(n_photos) +
                    " photos (.jpg/.png/.tif); COLMAP needs at least 2");
  const std::string& colmap = o.colmap;
  if (find_executable(colmap).empty())
    throw NodeError("COLMAP executable '" + colmap +
                    "' not found: install Debian's 'colmap' package (tools/setup.sh does) or set "
                    "param 'colmap' to its path");

  const fs::path work = ctx.scratch() / "colmap";
  fs::create_directories(work / "sparse");
  const fs::path log = work / "log.txt";
  const std::string db = (work / "database.db").string();
  const std::string threads = std::to_string(o.threads);
  std::string matcher = o.matcher;
  if (matcher == "auto") matcher = n_photos <= 50 ? "exhaustive" : "sequential";

  struct Step {
    std::string what;
    std::vector<std::string> argv;
  };
  const std::vector<Step> steps{
      {"feature extraction",
       {colmap, "feature_extractor", "--database_path", db, "--image_path", photos.string(),
        "--ImageReader.camera_model", o.camera_model, "--ImageReader.single_camera", o.single_camera ? "1" : "0",
        "--SiftExtraction.use_gpu", "0", "--SiftExtraction.num_threads", threads, "--SiftExtraction.max_image_size",
        std::to_string(o.max_image_size), "--SiftExtraction.max_num_features", std::to_string(o.max_features)}},
      {matcher + " matching",
       {colmap, matcher + "_matcher", "--database_path", db, "--SiftMatching.use_gpu", "0",
        "--SiftMatching.num_threads", threads}},
      {"mapping",
       {colmap, "mapper", "--database_path", db, "--image_path", photos.string(), "--output_path",
        (work / "sparse").string(), "--Mapper.num_threads", threads}},
  };
  auto run_step = [&](const Step& s, double at, bool may_fail = false) {
    ctx.progress(at, s.what);
    ctx.log().info("colmap: {}", s.what);
    { std::ofstream(log, std::ios::app) << "\n==== " << s.what << " ====\n"; }
    const StepResult r = run_process(s.argv, log, [&] { return ctx.cancelled(); });
    ctx.check_cancel();
    if (r.exit_code != 0 && !may_fail)
      throw NodeError("COLMAP " + s.what + " failed with exit code " + std::to_string(r.exit_code) +
                      "; its log: " + log.string());
  };
  // The mapper exits non-zero when it finds no initial pair: that is
  // reported below as too few registered photos, which says more.
  for (std::size_t i = 0; i < steps.size(); ++i)
    run_step(steps[i], 0.8 * double(i) / double(steps.size()), i + 1 == steps.size());

  const fs::path model = largest_model(work / "sparse");
  const std::uint64_t reg = model.empty() ? 0 : registered_images(model);
  if (2 * reg < n_photos)
    throw NodeError("COLMAP registered only " + std::to_string(reg) + " of " + std::to_string(n_photos) +
                    " photos in '" + photos.string() +
                    "' (fewer than half): the photos may overlap too "
                    "little or lack texture; try matcher=exhaustive or more photos");

  // Undistort to pinhole so every renderer can use the plain camera model.
  run_step({"undistortion",
            {colmap, "image_undistorter", "--image_path", photos.string(), "--input_path", model.string(),
             "--output_path", (work / "undistorted").string(), "--output_type", "COLMAP"}},
           0.8);
  if (colmap_has_cuda(colmap, log))
    ctx.log().warn("this COLMAP has CUDA, but dense stereo is not run by this node version");

  scene_import::ImportOptions opt;
  opt.format = scene_import::Format::ColmapBinary;
  opt.images_dir = work / "undistorted" / "images";
  opt.normalise = true;
  scene_import::Imported in = scene_import::import_scene(work / "undistorted" / "sparse", opt);
  ctx.check_cancel();
  in.scene.format = "colmap";
  in.scene.source = "colmap on " + photos.filename().string();
  in.scene.extra["colmap"] = {{"photos", n_photos}, {"registered", reg}, {"matcher", matcher}};
  ArtifactWriter& out = ctx.output("scene");
  data::write_scene(out, in.scene, in.images);
  // Keep COLMAP's own model and log beside the scene, for inspection.
  for (const char* f : {"cameras.bin", "images.bin", "points3D.bin"})
    fs::copy_file(model / f, out.path(std::string("colmap/sparse/") + f));
  fs::copy_file(log, out.path("colmap/log.txt"));
  ctx.progress(1.0, std::to_string(reg) + " of " + std::to_string(n_photos) + " photos registered");
}

}  // namespace

const ParamTable<ColmapParams>& param_table() {
  using P = ColmapParams;
  static const auto t =
      ParamTable<P>()
          .path("images", &P::images, "folder of photos (.jpg, .png, .tif)")
          .choice("camera_model", &P::camera_model,
                  verbatim({"SIMPLE_PINHOLE", "PINHOLE", "SIMPLE_RADIAL", "RADIAL", "OPENCV"}),
                  "COLMAP camera model estimated for the photos")
          .flag("single_camera", &P::single_camera, "all photos share one camera (same lens and zoom)")
          .choice("matcher", &P::matcher, verbatim({"auto", "exhaustive", "sequential"}),
                  "auto: exhaustive up to 50 photos, sequential (video-like order) above")
          .number("max_image_size", &P::max_image_size, 100, 10000, "px",
                  "photos are downscaled to this size for features")
          .group("Features")
          .number("max_features", &P::max_features, 256, 65536, "", "SIFT features per photo")
          .group("Features")
          .text("colmap", &P::colmap, "COLMAP executable (name in PATH or a path)")
          .no_invalidate()
          .advanced()
          .number("threads", &P::threads, -1, 256, "", "threads for COLMAP; -1 = all cores")
          .no_invalidate()
          .advanced();
  return t;
}

void register_scene_colmap_nodes(Registry& r) {
  r.add(NodeTypeBuilder("ibr.scene.colmap", 1)
            .label("COLMAP reconstruction")
            .category("scene")
            .doc("Calibrates a folder of photos with the installed COLMAP (CPU): feature extraction, "
                 "matching, incremental mapping, undistortion to pinhole; outputs the scene with "
                 "COLMAP's sparse points and its log.")
            .output("scene", DataType::Scene, "undistorted, normalised scene with sparse points")
            .params(param_table())
            .run(run)
            .build());
}

}  // namespace ibrflow::scene_colmap
