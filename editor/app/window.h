// The GLFW window and the frame loop: interactive, scripted, screenshot and
// frame-time modes share it.
#pragma once

#include "app.h"
#include "script.h"

#include <filesystem>
#include <optional>

namespace ibrflow::editor {

struct LoopOptions {
  int width = 1600, height = 900;
  int frames = 0;                                   // stop after this many frames (0: until quit)
  bool report_frame_time = false;                   // print the median frame time at the end
  std::optional<std::filesystem::path> screenshot;  // after the last frame
  ScriptRunner* script = nullptr;
  bool interactive = true;  // wait for events when idle; vsync
};

// Returns the process exit code (1: no window could be opened, a script
// failed, or a screenshot could not be written).
int run_window(App& app, const LoopOptions& o);

// Writes the framebuffer just rendered as PNG, plus "<file>.layout.json" with
// every node's title-bar rectangle, the canvas and the open panels (IBR view
// and its image) in the image's pixels (for tests).
void write_screenshot(const App& app, const std::filesystem::path& file, int fb_width, int fb_height);

}  // namespace ibrflow::editor
