// `ibrflow view GRAPH`: an interactive window (GLFW, OpenGL 4.5 core) around
// the selective-IBR renderers of nodes/render_ibr, fed by the graph's render
// node inputs (viewer/graph_sources.h).
//
// Keys: W/S forward/back, A/D left/right, Q/E up/down (Shift: 4x faster;
// mouse wheel: change speed), arrows or left-drag: look; N/P or PageDown/
// PageUp: snap to the next/previous input view, Space: to the nearest;
// 1-5: FPLAN, PLAN, SWARP, Selective, ULR; O: toggle the SWARP solver
// (per_frame / prefactored); L: label colours overlay; H: hole filling;
// Esc: quit. The title shows the method, solver and frame time.
#pragma once

#include "ibrflow/registry.h"
#include "ibrflow/viewer/graph_sources.h"

#include <filesystem>
#include <string>

namespace ibrflow {

void register_viewer_command(Registry& registry);

namespace viewer {

struct ViewOptions {
  std::string method = "Selective";  // FPLAN, PLAN, SWARP, Selective, ULR
  std::string solver = "per_frame";  // per_frame | prefactored
  int start_view = 0;                 // input view the camera starts at
  // > 0: draw this many frames without waiting for input (the camera moves
  // from the start view towards the next one), then exit — for scripts,
  // screenshots and tests. 0: interactive until the window closes.
  int frames = 0;
  std::filesystem::path screenshot;   // PNG of the last frame drawn
  bool labels = false;                // start with the label overlay on
};

// Opens the window and runs; returns the exit code (0 ok, 1 no display or GL
// failure, message printed to stderr).
int run_viewer(const ViewSources& sources, const ViewOptions& options);

}  // namespace viewer
}  // namespace ibrflow
