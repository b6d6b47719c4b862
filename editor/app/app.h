// The editor's UI state and the actions the menus, the canvas, the keyboard
// and the script runner share: one code path for every edit.
#pragma once

#include "ibrflow/editor/document.h"
#include "ibrflow/editor/files.h"
#include "ibrflow/editor/run_controller.h"

#include <imgui.h>

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace ibrflow::editor {

class Preview;
class ViewPanel;
class CanvasCache;
class Thumbnails;

struct AppOptions {
  fs::path cache_dir;
  int jobs = 0;
  bool interactive = true;   // prompts, recent files, autosave recovery
  bool canvas_cache = true;  // draw the canvas into a texture, redraw on change
};

// Pan/zoom and the per-frame geometry the canvas computed (screen pixels).
struct CanvasView {
  ImVec2 pan{40, 40};  // canvas units
  float zoom = 1.0f;
  ImVec2 origin{0, 0};  // screen position of the canvas child window
  ImVec2 size{0, 0};
  std::map<std::string, Vec2> auto_pos;  // nodes the file gives no position
  struct NodeRect {
    ImVec2 min, max, title_max;
    float title_px = 0;           // the title's font size
    std::optional<ImVec4> thumb;  // the thumbnail drawn (x0, y0, x1, y1)
  };
  std::map<std::string, NodeRect> rects;  // drawn this frame
  bool fit_request = true;                // frame every node on the next draw
  bool lod = true;                        // titles stay readable when zoomed out
  bool thumbnails = false;                // every node's; node_thumbnails overrides
  std::map<std::string, bool> node_thumbnails;
  std::set<DataType> hidden_links;  // drawn as stubs at their pins
  bool bundle = false;              // links from one output share a trunk
  struct LinkStats {
    int curves = 0, stubs = 0, segments = 0, hidden = 0;
  } link_stats;  // of the last canvas redraw
};

// A pin under interaction: node, port, is it an output.
struct PinRef {
  std::string node, port;
  bool output = false;
  bool operator==(const PinRef&) const = default;
};

class App {
 public:
  App(const Registry& reg, AppOptions opt);
  ~App();

  // Draws the whole UI for one frame (between ImGui::NewFrame and Render).
  void frame();
  bool quit_requested() const { return quit_; }
  // True while something changes without input (a run): the loop polls then.
  bool animating() const;

  // Actions (also used by scripts). Failures are notified, not thrown,
  // except where the script needs the error (the *_or_throw variants).
  void new_graph();
  void open(const fs::path& file);
  void open_or_throw(const fs::path& file);
  bool save();  // false: no file yet (asks for one) or failed
  void save_as_or_throw(const fs::path& file);
  // `retime`: re-time the renderers cached by other runs (Run > Re-time renders).
  void run(std::vector<std::string> targets = {}, bool retime = false);
  // Runs `g` (the document's graph, or a variant of it) without validating
  // it first; the run's states stand for the document's current revision.
  bool start_run(const Graph& g, std::vector<std::string> targets, std::string* why, bool retime = false);
  void cancel_run() { runs_->cancel(); }
  void request_quit();  // asks first when there are unsaved changes
  void force_quit() { quit_ = true; }
  // Frees GL objects; call before the context goes. The app draws no more frames.
  void release_gl();
  void delete_selection();
  void copy_selection();
  void paste(Vec2 offset = {30, 30});
  void duplicate_selection();
  void undo();
  void redo();
  void select_all();
  void preview(const PinRef& pin);
  // Opens the preview on the images of the input a path param draws strokes
  // over (ParamSpec::strokes_over), to draw them. An empty param is first
  // set to GRAPH.NODE.PARAM.json beside the graph. The _or_throw variant is
  // for scripts.
  void draw_strokes(const std::string& node, const std::string& param);
  void draw_strokes_or_throw(const std::string& node, const std::string& param);
  Preview& preview_panel() { return *preview_; }
  // Opens the view panel on a node whose type has a view (registered with
  // its descriptor) and whose inputs have results; `mode`: one of the view's
  // modes, empty for its own. The _or_throw variant is for scripts.
  void open_view(const std::string& node, const std::string& mode = "");
  void open_view_or_throw(const std::string& node, const std::string& mode = "");
  ViewPanel& view_panel() { return *view_panel_; }
  bool has_view(const std::string& node) const;
  void open_palette(Vec2 canvas_pos);
  void notify(std::string text, bool error = false);
  // Runs an edit; its error becomes a notice.
  void guarded(const std::function<void()>& fn);

  Document& doc() { return doc_; }
  const Document& doc() const { return doc_; }
  RunController& runs() { return *runs_; }
  const Registry& registry() const { return reg_; }
  CanvasView& view() { return view_; }
  const CanvasView& view() const { return view_; }
  Thumbnails& thumbnails() { return *thumbnails_; }
  std::map<std::string, NodeRunState>& node_states() { return states_; }
  // Changes whenever node_states() does.
  std::uint64_t states_generation() const { return states_gen_; }
  // nullptr when the canvas is drawn directly every frame.
  CanvasCache* canvas_cache() { return canvas_cache_.get(); }
  long canvas_redraws() const;
  // Where a node is drawn: its saved position, else an automatic one.
  Vec2 node_pos(const std::string& id) const;
  // Title-bar rectangles in framebuffer pixels, for screenshot checks.
  std::map<std::string, std::array<float, 4>> title_rects() const;
  // The canvas and the open panels (IBR view and its image) in framebuffer pixels.
  std::map<std::string, std::array<float, 4>> panel_rects() const;

  // Canvas interaction state (canvas.cpp).
  struct Drag {
    enum class Kind { None, Nodes, Link, Box, Pan } kind = Kind::None;
    ImVec2 start;
    PinRef from;
    std::map<std::string, Vec2> start_pos;
    bool moved = false;
  } drag;
  std::optional<PinRef> hovered_pin;
  std::optional<LinkCheck> hover_check;  // for the link being dragged over hovered_pin
  std::string clipboard;

  // Palette state (palette.cpp).
  bool palette_open = false;
  bool palette_focus = false;
  Vec2 palette_pos;
  std::string palette_filter;

  // Inspector state (inspector.cpp): advanced params shown for every node.
  bool& show_advanced_params() { return show_advanced_params_; }

 private:
  bool show_advanced_params_ = false;
  void draw_menu();
  void draw_prompts();
  void draw_status();
  void after_edit_checks();
  void guard_unsaved(std::function<void()> then);
  void run_pending();
  void cancel_button();
  void apply_load(const fs::path& file, const fs::path& source);

  const Registry& reg_;
  AppOptions opt_;
  Document doc_;
  std::unique_ptr<RunController> runs_;
  std::unique_ptr<Preview> preview_;
  std::unique_ptr<ViewPanel> view_panel_;
  std::unique_ptr<CanvasCache> canvas_cache_;
  std::unique_ptr<Thumbnails> thumbnails_;
  std::unique_ptr<RecentFiles> recent_;
  AutosaveTimer autosave_;
  CanvasView view_;
  std::map<std::string, NodeRunState> states_;
  std::uint64_t states_gen_ = ~0ull, probed_rev_ = ~0ull;
  double last_edit_time_ = 0;
  bool quit_ = false;

  std::string notice_;
  bool notice_error_ = false;
  double notice_until_ = 0;

  // Modal prompts.
  std::function<void()> pending_;  // runs after "discard" or a successful save
  bool ask_unsaved_ = false, ask_path_ = false, ask_recover_ = false;
  bool path_for_open_ = false;
  std::string path_buf_;
  fs::path recover_file_, recover_autosave_;
};

// Panels, each in its own file.
void draw_canvas(App& app);
void draw_palette(App& app);
void draw_inspector(App& app);
// The View menu's canvas items (levels of detail, thumbnails, links by type).
void canvas_view_menu(App& app);

}  // namespace ibrflow::editor
