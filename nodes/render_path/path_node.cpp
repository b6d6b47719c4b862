// ibr.render.path: a render method along a camera path, as frames, an MP4
// and per-frame figures; the fly-through videos IBR results are shown with
// (thesis ch. 3 accompanying videos, Chaurasia 2013's supplementary video).
#include "ibrflow/render_path/nodes.h"

#include "ibrflow/render_ibr/node_session.h"
#include "ibrflow/render_ibr/view.h"

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/view_camera.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/view/camera_path.h"

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <optional>

namespace ibrflow::render_ibr {
namespace {

using namespace detail;
namespace fs = std::filesystem;

// Unmeasured renders of the first frame (shader and buffer set-up on first
// use), as the render nodes' default warmup; every later frame follows its
// neighbour, as in a viewer, and is rendered and timed once.
constexpr int kWarmup = 3;

RenderMethod method_param(const NodeContext& ctx) {
  const auto name = ctx.param<std::string>("method");
  const auto m = render_method_from_string(name);
  if (!m) throw NodeError("param 'method': '" + name + "' is no render method");
  return *m;
}

// Without a path file: the training cameras in their order, one second apart.
view::CameraPath training_path(const data::Scene& scene) {
  view::CameraPath p;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i)
    p.keys.push_back({static_cast<double>(i), data::to_view_camera(scene.cameras[i])});
  return p;
}

struct PathFrames {
  std::string source;  // the file, or "training cameras"
  view::CameraPath path;
  std::vector<double> times;
  std::vector<data::Camera> cameras;
};

PathFrames path_frames(const NodeContext& ctx, const data::Scene& scene, double fps) {
  PathFrames out;
  const bool from_file = !ctx.param<std::string>("path").empty();
  out.source = from_file ? ctx.path_param("path").string() : std::string("training cameras");
  try {
    out.path = from_file ? view::read_camera_path(ctx.path_param("path")) : training_path(scene);
    view::check_camera_path(out.path, out.source);
    const ViewCamera& first = out.path.keys.front().camera;
    for (std::size_t k = 1; k < out.path.keys.size(); ++k) {
      const ViewCamera& c = out.path.keys[k].camera;
      if (c.width != first.width || c.height != first.height)
        throw std::invalid_argument(out.source + ": keyframes[" + std::to_string(k) +
                                    "].width: " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                                    " differs from " + std::to_string(first.width) + "x" +
                                    std::to_string(first.height) + " of keyframes[0] (a video has one frame size)");
    }
    out.times = view::frame_times(out.path, fps);
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  for (std::size_t i = 0; i < out.times.size(); ++i) {
    data::Camera c = data::from_view_camera(view::sample_path(out.path, out.times[i]));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04zu", i);
    c.name = name;
    out.cameras.push_back(std::move(c));
  }
  return out;
}

// path.mp4 through OpenCV's FFmpeg backend: H.264 (avc1) where FFmpeg has
// an encoder for it (browsers play it), else MPEG-4 part 2 (mp4v). Written
// under a temporary name and renamed, so no half-written path.mp4 is seen.
json write_video(ArtifactWriter& out, const std::vector<data::RenderedFrame>& frames, double fps) {
  const fs::path final_path = out.path("path.mp4");
  const fs::path temp = out.dir() / ("." + unique_name("path") + ".mp4");  // the extension picks MP4
  struct Remove {
    fs::path p;
    ~Remove() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } remove_temp{temp};
  const cv::Size size = frames.front().image.size();
  cv::VideoWriter writer;
  std::string codec;
  for (const char* c : {"avc1", "mp4v"})
    if (writer.open(temp.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc(c[0], c[1], c[2], c[3]), fps, size)) {
      codec = c;
      break;
    }
  if (!writer.isOpened())
    throw NodeError("cannot write " + final_path.string() +
                    ": OpenCV's FFmpeg backend opens no MP4 writer (avc1 or mp4v) for " + std::to_string(size.width) +
                    "x" + std::to_string(size.height) + " at " + std::to_string(fps) + " fps");
  for (const auto& f : frames) writer.write(f.image);
  writer.release();
  fs::rename(temp, final_path);
  json info = {{"file", "path.mp4"},
               {"frames", frames.size()},
               {"fps", fps},
               {"codec", codec},
               {"width", size.width},
               {"height", size.height},
               {"duration_s", static_cast<double>(frames.size()) / fps}};
  out.write_json("report.json", info);
  out.meta()["video"] = info;
  return info;
}

// A camera of the scene's internal frame in the frame its generator built the
// street in (x_int = s R_s x_user + t_s): R' = R R_s, t' = (R t_s + t) / s,
// the same pixels.
data::Camera in_user_frame(data::Camera c, const data::Similarity& to_internal) {
  c.t = (c.R * to_internal.t + c.t) / to_internal.scale;
  c.R = c.R * to_internal.R;
  return c;
}

// PSNR against the ground truth along the path on synthetic street scenes:
// the street rebuilt from the scene's spec and drawn at each frame's camera
// by the generator's own renderer, i.e. the photo ibr.scene.synthetic would
// have taken there. nullopt for scenes without a known generator.
std::optional<std::vector<double>> truth_psnr(NodeContext& ctx, const data::Scene& scene,
                                              const std::vector<data::RenderedFrame>& frames) {
  const auto spec = scene_synthetic::street_spec_of(scene);
  if (!spec) return std::nullopt;
  std::vector<double> psnr;
  try {
    const scene_synthetic::SceneModel street = scene_synthetic::build_street(*spec);
    scene_synthetic::Renderer truth(street);
    for (std::size_t i = 0; i < frames.size(); ++i) {
      ctx.check_cancel();
      const scene_synthetic::ViewRender v = truth.render(in_user_frame(frames[i].camera, scene.to_internal));
      psnr.push_back(cv::PSNR(frames[i].image, v.rgb));
      ctx.progress(0.85 + 0.15 * static_cast<double>(i + 1) / static_cast<double>(frames.size()), "ground truth");
    }
  } catch (const gl::GlError& e) {
    throw NodeError(std::string("OpenGL (ground truth): ") + e.what());
  }
  return psnr;
}

void run_path(NodeContext& ctx) {
  const RenderMethod method = method_param(ctx);
  const NodeParams np = params_of(ctx, path_param_table());
  const double fps = ctx.param<double>("fps");
  const data::Scene scene = data::read_scene(ctx.input("scene"));
  const PathFrames pf = path_frames(ctx, scene, fps);
  const std::string solver = uses_solver(method) ? std::string(warp::to_string(np.solver)) : std::string("none");

  std::vector<data::RenderedFrame> frames;
  RenderTally tally;
  json extra;
  {
    NodeRenderer nr(ctx, method, np, scene);
    record_gl(ctx, nr.thread());
    tally.prepared = nr.prepared();
    const std::lock_guard<std::mutex> alone(NodeRenderer::timing_alone());
    for (std::size_t i = 0; i < pf.cameras.size(); ++i) {
      ctx.check_cancel();
      TimedFrame f = render_timed(nr, pf.cameras[i], method, np.solver, i == 0 ? kWarmup : 0, 1);
      tally.add(f);
      frames.push_back(std::move(f.frame));
      ctx.progress(0.05 + 0.75 * static_cast<double>(i + 1) / static_cast<double>(pf.cameras.size()),
                   "rendered " + pf.cameras[i].name);
    }
    extra = tally.extra(nr, np.options, method);
  }  // the IBR renderer is gone before the truth renderer draws on the same thread
  extra["path"] = {{"source", pf.source},
                   {"keyframes", pf.path.keys.size()},
                   {"duration_s", pf.path.duration()},
                   {"fps", fps},
                   {"times", pf.times}};
  const data::RenderTiming timing = tally.timing(kWarmup);
  data::write_renders(ctx.output("frames"), std::string(to_string(method)), solver, frames, timing, extra);
  const json video = write_video(ctx.output("video"), frames, fps);
  ctx.progress(0.85, "wrote path.mp4");
  const auto psnr = truth_psnr(ctx, scene, frames);

  data::Metrics m;
  m.set("frames", static_cast<double>(frames.size()));
  m.set("fps", fps);
  m.set("duration_s", pf.path.duration());
  m.set("frame_ms_median", timing.frame_ms_median);
  m.set("frame_ms_mean", timing.frame_ms_mean);
  m.set("frame_ms_p95", timing.frame_ms_p95);
  if (psnr) m.set("psnr_mean", mean(*psnr));
  data::MetricsTable& t = m.table("frames");
  t.columns = {"frame", "time_s", "frame_ms", "psnr_db"};
  for (std::size_t i = 0; i < frames.size(); ++i)
    t.rows.push_back({frames[i].name, pf.times[i], frames[i].frame_ms, psnr ? json((*psnr)[i]) : json()});
  ctx.output("report").meta()["truth"] = psnr ? "synthetic street rebuilt from the scene's spec" : "none";
  data::write_metrics(ctx.output("report"), m);
  ctx.log().info("{} along {} ({} keys, {:.2f} s): {} frames at {} fps, median {:.2f} ms, {} {}x{}{}", type_id(method),
                 pf.source, pf.path.keys.size(), pf.path.duration(), frames.size(), fps, timing.frame_ms_median,
                 video.at("codec").get<std::string>(), video.at("width").get<int>(), video.at("height").get<int>(),
                 psnr ? fmt::format(", PSNR {:.2f} dB", mean(*psnr)) : "");
}

NodeType path_node() {
  std::vector<std::string> methods;
  for (RenderMethod m : kRenderMethods) methods.emplace_back(to_string(m));
  // 2: per-stage times and GPU timer queries in renders.json; the producer record names the GL.
  return NodeTypeBuilder("ibr.render.path", 2)
      .label("Camera path video")
      .category("render")
      .resources({.cpus = 2, .memory_gb = 4, .gpus = 1, .minutes = 60})  // as ibr.render.*: a GPU where there is one
      .exclusive()
      .timed()
      .doc(
          "Renders a method along a camera path (ibrflow/view/camera_path.h: keyframes in time; "
          "centres on a centripetal Catmull-Rom spline, rotations by slerp) at a frame rate, and "
          "writes the frames, an MP4 (H.264, else MPEG-4) and per-frame render times. Without a path "
          "file the path visits the training cameras in order, one second apart. On synthetic street "
          "scenes each frame is also scored (PSNR) against the ground truth drawn at its camera by the "
          "street's own renderer. Frames are rendered once each (after 3 unmeasured renders of the "
          "first), timed as the render nodes time them (whole render with glFinish, readback excluded).")
      .input("scene", DataType::Scene, "the training scene: source cameras, images, optional mesh")
      .input("superpixels", DataType::Superpixels, "segmentation of the training views")
      .input("depth_samples", DataType::DepthSamples, "real and synthesized depth samples")
      .input("planes", DataType::Planes, "per-superpixel planes and median depths")
      .input("labels", DataType::Labels, "per-superpixel method labels and probabilities (method Selective)", false)
      .output("frames", DataType::Renders, "the path's frames (frame_NNNN), their cameras and frame times")
      .output("video", DataType::Report, "path.mp4 and report.json (codec, frames, fps, size)")
      .output("report", DataType::Metrics,
              "frame time median/mean/p95, psnr_mean on synthetic scenes; table 'frames': frame, "
              "time_s, frame_ms, psnr_db (null without ground truth)")
      .param_path("path", "",
                  "camera path JSON ({\"ibrflow_camera_path\": 1, \"keyframes\": [{time, width, height, fx, "
                  "fy, cx, cy, R, t}]}); empty: the training cameras, one second apart")
      .param_enum("method", "Selective", methods, "the render method, with its node's params below")
      .param_float("fps", 24.0, 0.01, 1000.0, "frames/s", "frames per second of path time")
      .params(path_param_table())
      // The same view, in the method the node's params name.
      .view([](const ViewRequest& r) {
        const auto m = r.params.contains("method") && r.params["method"].is_string()
                           ? render_method_from_string(r.params["method"].get<std::string>())
                           : std::nullopt;
        if (!m) throw std::runtime_error("node '" + r.node + "': param 'method' names no render method");
        return make_render_view(r, *m, path_param_table());
      })
      .run(run_path)
      .build();
}

}  // namespace
}  // namespace ibrflow::render_ibr

namespace ibrflow {

void register_render_path_nodes(Registry& registry) { registry.add(render_ibr::path_node()); }

}  // namespace ibrflow
