// Rendered frames (DataType::Renders): an ImageSet (images.json + PNGs, see
// image_set.h) plus renders.json:
//   {"method": "Selective", "solver": "prefactored", "width", "height",
//    "frames": [{"name", "camera": {camera_to_json}, "frame_ms", "coverage",
//                "source_views": [names]}],
//    "timing": {"frames", "warmup", "frame_ms_median", "frame_ms_p95", "frame_ms_mean",
//               "cpu_ms_median" (warp solves), "gpu_ms_median" (draw + finish)},
//    "renderer": "GL renderer string", "options": {...}}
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
};

struct RenderTiming {
  int frames = 0, warmup = 0;
  double frame_ms_median = 0, frame_ms_p95 = 0, frame_ms_mean = 0;
  double cpu_ms_median = 0, gpu_ms_median = 0;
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
