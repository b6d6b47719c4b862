// ibr.render.path: a render method of nodes/render_ibr along a camera path,
//   scene, superpixels, depth_samples, planes [, labels] -> frames, video (MP4), report
// Its own family and plugin (video.so) because writing MP4 pulls in
// OpenCV's video I/O (FFmpeg, GStreamer): the renderers and the benchmark
// load without it.
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_render_path_nodes(Registry& registry);

}  // namespace ibrflow
