// Rendered frames (DataType::Renders): an ImageSet (images.json + PNGs, see
// image_set.h) plus renders.json:
//   {"method": "Selective", "solver": "prefactored", "width", "height",
//    "frames": [{"name", "camera": {camera_to_json}, "frame_ms", "coverage",
//                "source_views": [names], "cpu_ms", "gpu_ms", "warp_ms", "upload_ms",
//                "submit_ms" (medians over the frame's timed renders)}],
//    "timing": {"frames", "warmup", "synced", "gpu_clock", "frame_ms_median",
//               "frame_ms_p95", "frame_ms_mean", "cpu_ms_median", "cpu_ms_p95",
//               "gpu_ms_median", "gpu_ms_p95", "warp_ms_median", "upload_ms_median",
//               "submit_ms_median", "prepare_ms", "prepare_ms_per_view", "prepared_views"},
//    "renderer": "GL renderer string", "options": {...}}
// Frame times: synced, each timed render's wall time up to the GL's
// completion; unsynced, the wall time of a camera's timed renders queued back
// to back, to the last one's completion, per render (throughput). cpu_ms is the
// CPU's part (warp = patches and SWARP solves, upload, submit = issuing the
// draws); gpu_ms the GL's own time (gpu_clock "GL_TIME_ELAPSED"; -1: not
// measured). prepare_ms: building the SWARP systems once before the first
// frame (prefactored: the factorisations), per view the median.
//   NNNN.coverage.png  optional 8-bit mask: 255 where a source view gave data
//                      (before hole filling)
//   NNNN.depth.npy     optional float32 [H, W]: camera-space Z of the rendered
//                      surface in the frame's camera, 0 = none
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace ibrflow::data {

struct RenderedFrame {
  std::string name;
  Camera camera;
  cv::Mat image;     // BGR 8-bit
  cv::Mat coverage;  // CV_8U mask or empty
  cv::Mat depth;     // CV_32F camera Z (0 = none) or empty
  double frame_ms = 0;
  std::vector<std::string> source_views;
  // Medians over the frame's timed renders; 0 (gpu -1) when not measured.
  double cpu_ms = 0, gpu_ms = -1, warp_ms = 0, upload_ms = 0, submit_ms = 0;
};

struct RenderTiming {
  int frames = 0, warmup = 0;
  bool synced = true;
  std::string gpu_clock;  // "GL_TIME_ELAPSED", or empty: gpu_ms not measured
  double frame_ms_median = 0, frame_ms_p95 = 0, frame_ms_mean = 0;
  double cpu_ms_median = 0, cpu_ms_p95 = 0, gpu_ms_median = -1, gpu_ms_p95 = -1;
  double warp_ms_median = 0, upload_ms_median = 0, submit_ms_median = 0;
  double prepare_ms = 0, prepare_ms_per_view = 0;
  int prepared_views = 0;
};

void write_renders(ArtifactWriter& out, const std::string& method, const std::string& solver,
                   const std::vector<RenderedFrame>& frames, const RenderTiming& timing,
                   const json& extra = json::object());
struct RendersInfo {
  std::string method, solver;
  RenderTiming timing;
  std::vector<RenderedFrame> frames;  // images and coverage loaded
  json extra;
};
// Throws DataError naming the folder and file.
RendersInfo read_renders(const Artifact& a);

}  // namespace ibrflow::data
