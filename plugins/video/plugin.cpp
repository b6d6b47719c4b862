// The camera-path video plugin (video.so): ibr.render.path renders any
// selective-IBR method along a path into frames and an MP4. Apart from
// selective.so because MP4 writing links OpenCV's video I/O (FFmpeg,
// GStreamer), which a renderer or a benchmark has no use for.
#include "ibrflow/plugin.h"
#include "ibrflow/render_path/nodes.h"

IBRFLOW_PLUGIN("video") { ibrflow::register_render_path_nodes(registry); }
