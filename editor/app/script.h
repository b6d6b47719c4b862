// Scripted mode (`--script FILE`): one action per line, run through the same
// App actions as the UI, with frames drawn in between, so CI can build, run,
// save and screenshot a graph under Xvfb.
//
//   # comment                           ${VAR} is replaced by the environment variable
//   new | open FILE | save [FILE] | quit
//   header ID DOC                       graph id and doc
//   input NAME KIND DEFAULT_JSON [DOC]  add a graph input
//   add TYPE ID X Y                     add a node at canvas position X, Y
//   delete ID... | select ID... | move ID DX DY
//   link FROM.OUT [->] TO.IN | unlink FROM.OUT [->] TO.IN
//   expect_refused FROM.OUT [->] TO.IN [TEXT]   the link is refused (reason contains TEXT)
//   set NODE.PARAM JSON | reset NODE.PARAM | bind NODE.PARAM INPUT
//   export NODE... | unexport NODE...   the graph's "exports" list
//   copy | paste DX DY | duplicate | undo | redo
//   run [--retime] [--set NODE.PARAM=V | INPUT=V]... [NODE]...   --set: this run only, not the document;
//                                                     --retime: re-time cached renderers of other runs
//   wait [SECONDS] | cancel             wait fails if a node failed
//   expect_state NODE STATE             stale, cached, running, done, failed, ...
//   expect_nodes N                      the graph has N nodes
//   preview NODE.PORT | frames N | fit | screenshot FILE.png
//   strokes NODE.PARAM                  draw the param's strokes over its input's images (the preview)
//   stroke VIEW LABEL X,Y [X,Y]...      one stroke, in the view image's pixels, saved as a drag saves it
//   undo_stroke VIEW
//   view NODE [MODE]                    the view panel of a node with a view; waits for its frame
//   view_save FILE.png                  the view's last frame at its own size (not the panel's)
//   lod on|off                          titles at a readable size when zoomed out (default on)
//   zoom Z                              the canvas's zoom, about its centre
//   thumbnails on|off [NODE]...         every node's thumbnail of its last output, or these nodes'
//   wait_thumbnails [SECONDS]           until the thumbnails asked for are decoded and uploaded
//   hide_links TYPE | show_links TYPE   links of a data type (e.g. scene) as stubs at their pins
//   bundle on|off                       links from one output share a trunk to each column of targets
//   The screenshot's OUT.png.layout.json has each node's title rectangle, its title_px and its
//   thumbnail rectangle when one is drawn, and the links drawn (curves, stubs, segments, hidden).
// A failing action stops the script: "FILE:LINE: message", exit code 1.
#pragma once

#include "app.h"

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::editor {

struct ScriptLine {
  int line = 0;
  std::vector<std::string> words;
};

// Splits lines into words (double quotes group, backslash escapes inside
// them) and expands ${VAR}; throws std::runtime_error naming the line.
std::vector<ScriptLine> parse_script(const std::string& text, const std::string& source);

class ScriptRunner {
 public:
  ScriptRunner(App& app, std::vector<ScriptLine> lines, std::string source);
  // Runs actions until one needs frames drawn (wait, screenshot, frames);
  // call once per frame before drawing. False once the script has ended.
  bool step();
  bool failed() const { return !error_.empty(); }
  const std::string& error() const { return error_; }
  // A screenshot to take after this frame is drawn (then cleared).
  std::optional<std::filesystem::path> take_screenshot();

 private:
  // Returns false when the action must be resumed on the next frame.
  bool exec(const ScriptLine& l);
  bool exec_run(const ScriptLine& l, const std::string& cmd);
  bool wait_run(const ScriptLine& l);
  bool view_frame(const std::vector<std::string>& w);
  bool exec_canvas(const ScriptLine& l, const std::string& cmd);
  void fail(const ScriptLine& l, const std::string& message);

  App& app_;
  std::vector<ScriptLine> lines_;
  std::string source_;
  std::size_t pc_ = 0;
  int frames_left_ = -1;  // for frames / screenshot
  int view_frames_ = 0;   // IBR view frames before a view action
  std::optional<std::chrono::steady_clock::time_point> deadline_;
  std::optional<std::filesystem::path> screenshot_;
  std::string error_;
  bool done_ = false;
  bool shot_requested_ = false;
};

}  // namespace ibrflow::editor
