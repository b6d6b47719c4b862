// `ibrflow view`'s window: GLFW events -> CameraController -> NodeView ->
// blit. The only part of ibrflow besides the editor that needs a window
// system, so it is a module of its own (view.so) that batch runs never load.
#pragma once

#include "ibrflow/view.h"
#include "ibrflow/view/sources.h"

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow::view {

struct WindowOptions {
  std::string mode;                   // empty: the view's own
  std::vector<std::string> switches;  // "labels" (on) or "labels=off"
  int start_view = 0;                 // anchor the camera starts at
  // > 0: draw this many frames without waiting for input (gliding from the
  // start view towards the next), then exit: for scripts and tests.
  int frames = 0;
  std::filesystem::path screenshot;   // PNG of the last frame drawn (row 0 on top)
  std::filesystem::path record_path;  // where K's keyframes are saved on exit
};

// Opens the window and runs; returns the exit code (0 ok, 1 no display, a GL
// failure or a bad option, the message printed to stderr).
// The view's GL objects are made and destroyed in the window's context, so
// the window takes the view.
int run_window(const ViewSources& sources, std::unique_ptr<NodeView> view, const WindowOptions& options);

}  // namespace ibrflow::view
