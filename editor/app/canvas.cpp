// The node canvas, drawn with ImGui draw lists: nodes with typed, colour-coded
// pins, links as Bezier curves, pan/zoom, box select, drag to move or link.
#include "app.h"
#include "canvas_cache.h"
#include "canvas_geometry.h"
#include "theme.h"
#include "thumbnails.h"

#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace ibrflow::editor {
namespace {

// Nodes the file gives no position: columns by depth from the sources.
void layout_missing(App& app) {
  const Graph& g = app.doc().graph();
  bool missing = false;
  for (const auto& n : g.nodes)
    if (!app.doc().position(n.id) && !app.view().auto_pos.count(n.id)) missing = true;
  if (!missing) return;
  std::map<std::string, int> depth;
  for (std::size_t pass = 0; pass < g.nodes.size(); ++pass)
    for (const auto& l : g.links) depth[l.to.node] = std::max(depth[l.to.node], depth[l.from.node] + 1);
  std::map<int, int> used;
  for (const auto& n : g.nodes) {
    const int d = std::min(depth[n.id], static_cast<int>(g.nodes.size()));
    if (!app.doc().position(n.id) && !app.view().auto_pos.count(n.id))
      app.view().auto_pos[n.id] = {d * 270.0, used[d] * 170.0};
    ++used[d];
  }
}

void fit_view(App& app) {
  CanvasView& v = app.view();
  const Graph& g = app.doc().graph();
  v.fit_request = false;
  if (g.nodes.empty()) {
    v.pan = {40, 40};
    v.zoom = 1;
    return;
  }
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& n : g.nodes) {
    const Vec2 p = app.node_pos(n.id);
    x0 = std::min(x0, p.x);
    y0 = std::min(y0, p.y);
    x1 = std::max(x1, p.x + kNodeW);
    y1 = std::max(y1, p.y + node_height(app, n));
  }
  const double margin = 40;
  const double zx = v.size.x / (x1 - x0 + 2 * margin), zy = v.size.y / (y1 - y0 + 2 * margin);
  v.zoom = static_cast<float>(std::clamp(std::min(zx, zy), 0.25, 1.0));
  v.pan = {static_cast<float>(-x0 + (v.size.x / v.zoom - (x1 - x0)) * 0.5),
           static_cast<float>(-y0 + (v.size.y / v.zoom - (y1 - y0)) * 0.5)};
}

struct Hit {
  std::optional<PinRef> pin;
  std::string node;
};

class CanvasPass {
 public:
  explicit CanvasPass(App& app) : app_(app), g_{app, app.view()} {}

  void draw() {
    ImDrawList* dl = ImGui::GetWindowDrawList();
    CanvasView& v = app_.view();
    v.origin = ImGui::GetCursorScreenPos();
    v.size = ImGui::GetContentRegionAvail();
    layout_missing(app_);
    if (v.fit_request && v.size.x > 50) fit_view(app_);
    ImGui::InvisibleButton(
        "canvas_bg", v.size,
        ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight | ImGuiButtonFlags_MouseButtonMiddle);
    hovered_ = ImGui::IsItemHovered();
    v.rects.clear();
    for (const auto& n : app_.doc().graph().nodes) measure(n);
    const Hit hit = hit_test(ImGui::GetIO().MousePos);
    app_.hovered_pin = hit.pin;
    if (CanvasCache* cache = app_.canvas_cache()) {
      if (ImDrawList* fresh = cache->begin(v.origin, v.size, cache_key(hit))) {
        draw_static(fresh, hit);
        cache->end();
      }
      cache->show(dl);
      dl->PushClipRect(v.origin, ImVec2(v.origin.x + v.size.x, v.origin.y + v.size.y), true);
    } else {
      dl->PushClipRect(v.origin, ImVec2(v.origin.x + v.size.x, v.origin.y + v.size.y), true);
      draw_static(dl, hit);
    }
    state_tooltips();
    interact(dl, hit);
    dl->PopClipRect();
    node_menu();
  }

 private:
  // Grid, links and nodes: everything but what follows the mouse.
  void draw_static(ImDrawList* dl, const Hit& hit) {
    draw_grid(dl);
    draw_links(app_, g_, dl);
    for (const auto& n : app_.doc().graph().nodes) draw_node(app_, g_, dl, n, hit.node == n.id);
  }

  // What the static canvas shows depends on: the graph, the view, the hovered
  // node and pin, the selection, the run states and the automatic layout.
  std::string cache_key(const Hit& hit) const {
    const CanvasView& v = app_.view();
    char nums[256];
    std::snprintf(nums, sizeof nums, "%llu %llu %a %a %a %a %a %a %a %zu|",
                  static_cast<unsigned long long>(app_.doc().revision()),
                  static_cast<unsigned long long>(app_.states_generation()), v.pan.x, v.pan.y, v.zoom, v.origin.x,
                  v.origin.y, v.size.x, v.size.y, v.auto_pos.size());
    std::string key = nums + hit.node + "|";
    if (hit.pin) key += hit.pin->node + "." + hit.pin->port + (hit.pin->output ? ">" : "<");
    for (const auto& id : app_.doc().selection()) key += "|" + id;
    // The canvas switches, and thumbnails that became ready since.
    std::snprintf(nums, sizeof nums, "|%d%d%d %llu|", v.lod, v.thumbnails, v.bundle,
                  static_cast<unsigned long long>(app_.thumbnails().generation()));
    key += nums;
    for (const auto& [id, on] : v.node_thumbnails) key += id + (on ? "+" : "-");
    for (DataType t : v.hidden_links) key += "~" + std::string(to_string(t));
    return key;
  }

  void draw_grid(ImDrawList* dl) {
    const CanvasView& v = app_.view();
    dl->AddRectFilled(v.origin, ImVec2(v.origin.x + v.size.x, v.origin.y + v.size.y), theme::kCanvasBg);
    // Zoomed out, the grid coarsens: a line every few pixels is noise, and
    // each line crossing a tile makes llvmpipe shade that tile the slow way.
    float step = 64.0f * v.zoom;
    while (step < 48.0f) step *= 2;
    for (float x = std::fmod(v.pan.x * v.zoom, step); x < v.size.x; x += step)
      dl->AddLine(ImVec2(v.origin.x + x, v.origin.y), ImVec2(v.origin.x + x, v.origin.y + v.size.y), theme::kGrid);
    for (float y = std::fmod(v.pan.y * v.zoom, step); y < v.size.y; y += step)
      dl->AddLine(ImVec2(v.origin.x, v.origin.y + y), ImVec2(v.origin.x + v.size.x, v.origin.y + y), theme::kGrid);
  }

  void measure(const GraphNode& n) { app_.view().rects[n.id] = measure_node(app_, g_, n); }

  Hit hit_test(ImVec2 m) const {
    Hit h;
    const float r2 = (kPinR + 4) * (kPinR + 4) * std::max(1.0f, app_.view().zoom);
    for (const auto& n : app_.doc().graph().nodes) {
      const NodeType* t = app_.registry().find(n.type);
      const auto& rect = app_.view().rects.at(n.id);
      if (m.x >= rect.min.x && m.x <= rect.max.x && m.y >= rect.min.y && m.y <= rect.max.y) h.node = n.id;
      if (!t) continue;
      const Vec2 p = app_.node_pos(n.id);
      for (std::size_t i = 0; i < t->inputs.size(); ++i)
        if (dist2(m, pin_pos(g_, p, static_cast<int>(i), false)) < r2) h.pin = PinRef{n.id, t->inputs[i].name, false};
      for (std::size_t i = 0; i < t->outputs.size(); ++i)
        if (dist2(m, pin_pos(g_, p, static_cast<int>(i), true)) < r2) h.pin = PinRef{n.id, t->outputs[i].name, true};
    }
    return h;
  }

  std::optional<ImVec2> pin_screen(const std::string& node, const std::string& port, bool output) const {
    return editor::pin_screen(app_, g_, node, port, output);
  }

  const char* pin_hint(const PinRef& p) const {
    if (!p.output) return "";
    return app_.has_view(p.node) ? "\nclick: preview this output and open the node's view"
                                 : "\nclick: preview this output";
  }

  std::optional<DataType> pin_type(const PinRef& p) const {
    const GraphNode* n = app_.doc().graph().find_node(p.node);
    const NodeType* t = n ? app_.registry().find(n->type) : nullptr;
    const PortSpec* s = t ? (p.output ? t->find_output(p.port) : t->find_input(p.port)) : nullptr;
    if (!s) return std::nullopt;
    return s->type;
  }

  // The state line's full text (an error, or the state when zoomed out).
  void state_tooltips() const {
    if (!hovered_) return;
    const float z = app_.view().zoom;
    const ImVec2 m = ImGui::GetIO().MousePos;
    for (const auto& [id, r] : app_.view().rects) {
      const float y = r.max.y - (kStateH + 2) * z;
      if (m.x < r.min.x || m.x > r.max.x || m.y < y || m.y > r.max.y) continue;
      auto it = app_.node_states().find(id);
      const NodeRunState s = it == app_.node_states().end() ? NodeRunState{} : it->second;
      if (!s.message.empty() || z < kDetailZoom) ImGui::SetTooltip("%s", state_text(s).c_str());
    }
  }

  void interact(ImDrawList* dl, const Hit& hit) {
    ImGuiIO& io = ImGui::GetIO();
    CanvasView& v = app_.view();
    App::Drag& d = app_.drag;
    const ImVec2 m = io.MousePos;
    if (hovered_ && io.MouseWheel != 0) zoom_at(m, io.MouseWheel);
    if (hovered_ && ImGui::IsMouseClicked(ImGuiMouseButton_Left)) press_left(hit, m);
    if ((hovered_ || ImGui::IsItemActive()) &&
        (ImGui::IsMouseDragging(ImGuiMouseButton_Right) || ImGui::IsMouseDragging(ImGuiMouseButton_Middle))) {
      v.pan.x += io.MouseDelta.x / v.zoom;
      v.pan.y += io.MouseDelta.y / v.zoom;
      d.moved = true;
    }
    if (hovered_ && ImGui::IsMouseReleased(ImGuiMouseButton_Right)) {
      if (!d.moved) {
        if (!hit.node.empty()) {
          menu_node_ = hit.node;
          if (!app_.doc().selection().count(hit.node)) app_.doc().select({hit.node});
          ImGui::OpenPopup("node_menu");
        } else {
          app_.open_palette(g_.to_canvas(m));
        }
      }
      d.moved = false;
    }
    if (d.kind == App::Drag::Kind::Nodes && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
      const Vec2 delta{(m.x - d.start.x) / v.zoom, (m.y - d.start.y) / v.zoom};
      if (d.moved || std::abs(delta.x) + std::abs(delta.y) > 2 / v.zoom) {
        std::map<std::string, Vec2> pos;
        for (const auto& [id, p] : d.start_pos) pos[id] = {p.x + delta.x, p.y + delta.y};
        app_.doc().set_positions(pos, true);
        d.moved = true;
      }
    }
    if (d.kind == App::Drag::Kind::Link) drag_link(dl, hit, m);
    if (d.kind == App::Drag::Kind::Box) {
      dl->AddRectFilled(d.start, m, theme::kBoxFill);
      dl->AddRect(d.start, m, theme::kSelected);
    }
    if (ImGui::IsMouseReleased(ImGuiMouseButton_Left) && d.kind != App::Drag::Kind::None) release_left(hit, m);
    if (!hit.pin || d.kind != App::Drag::Kind::None) return;
    if (auto ty = pin_type(*hit.pin)) {
      const NodeType* t = app_.registry().find(app_.doc().graph().find_node(hit.pin->node)->type);
      const PortSpec* s = hit.pin->output ? t->find_output(hit.pin->port) : t->find_input(hit.pin->port);
      ImGui::SetTooltip("%s.%s : %s%s\n%s%s", hit.pin->node.c_str(), s->name.c_str(),
                        std::string(to_string(*ty)).c_str(), s->multi ? " (several links)" : "", s->doc.c_str(),
                        pin_hint(*hit.pin));
    }
  }

  void zoom_at(ImVec2 m, float wheel) {
    CanvasView& v = app_.view();
    const Vec2 c = g_.to_canvas(m);
    v.zoom = std::clamp(v.zoom * std::pow(1.12f, wheel), 0.2f, 2.5f);
    v.pan = {(m.x - v.origin.x) / v.zoom - static_cast<float>(c.x),
             (m.y - v.origin.y) / v.zoom - static_cast<float>(c.y)};
  }

  void press_left(const Hit& hit, ImVec2 m) {
    App::Drag& d = app_.drag;
    d = App::Drag{};
    d.start = m;
    Document& doc = app_.doc();
    if (hit.pin) {
      d.kind = App::Drag::Kind::Link;
      d.from = *hit.pin;
      // Dragging from a linked single input picks its link up.
      if (!hit.pin->output) {
        const NodeType* t = app_.registry().find(doc.graph().find_node(hit.pin->node)->type);
        const PortSpec* s = t ? t->find_input(hit.pin->port) : nullptr;
        for (const auto& l : doc.graph().links)
          if (s && !s->multi && l.to == Endpoint{hit.pin->node, hit.pin->port}) {
            d.from = PinRef{l.from.node, l.from.port, true};
            doc.disconnect(l);
            break;
          }
      }
      return;
    }
    if (!hit.node.empty()) {
      const bool ctrl = ImGui::GetIO().KeyCtrl || ImGui::GetIO().KeyShift;
      std::set<std::string> sel = doc.selection();
      if (ctrl) {
        if (sel.count(hit.node))
          sel.erase(hit.node);
        else
          sel.insert(hit.node);
        doc.select(sel);
      } else if (!sel.count(hit.node)) {
        doc.select({hit.node});
      }
      d.kind = App::Drag::Kind::Nodes;
      for (const auto& id : doc.selection()) d.start_pos[id] = app_.node_pos(id);
      return;
    }
    d.kind = App::Drag::Kind::Box;
  }

  std::optional<Link> link_for(const PinRef& a, const PinRef& b) const {
    if (a.output == b.output) return std::nullopt;
    const PinRef& out = a.output ? a : b;
    const PinRef& in = a.output ? b : a;
    return Link{{out.node, out.port}, {in.node, in.port}};
  }

  void drag_link(ImDrawList* dl, const Hit& hit, ImVec2 m) {
    App::Drag& d = app_.drag;
    auto from = pin_screen(d.from.node, d.from.port, d.from.output);
    if (!from) return;
    ImU32 col = theme::kDragLink;
    std::optional<Link> l = hit.pin ? link_for(d.from, *hit.pin) : std::nullopt;
    if (l) {
      if (check_key_ != to_string(*l) + "#" + std::to_string(app_.doc().revision())) {
        check_key_ = to_string(*l) + "#" + std::to_string(app_.doc().revision());
        app_.hover_check = app_.doc().check_link(*l);
      }
      col = app_.hover_check->ok ? theme::kGood : theme::kBad;
      if (!app_.hover_check->ok)
        ImGui::SetTooltip("refused: %s", app_.hover_check->reason.c_str());
      else if (app_.hover_check->replaces)
        ImGui::SetTooltip("replaces %s", to_string(*app_.hover_check->replaces).c_str());
    }
    if (d.from.output)
      draw_link_curve(dl, *from, m, col, app_.view().zoom);
    else
      draw_link_curve(dl, m, *from, col, app_.view().zoom);
  }

  void release_left(const Hit& hit, ImVec2 m) {
    App::Drag d = std::exchange(app_.drag, App::Drag{});
    Document& doc = app_.doc();
    switch (d.kind) {
      case App::Drag::Kind::Nodes:
        doc.close_merge();
        break;
      case App::Drag::Kind::Link: {
        if (hit.pin && *hit.pin == d.from && d.from.output && dist2(m, d.start) < 16) {
          app_.preview(d.from);
          if (app_.has_view(d.from.node)) app_.open_view(d.from.node);
          break;
        }
        if (!hit.pin) break;
        auto l = link_for(d.from, *hit.pin);
        if (!l) {
          app_.notify("a link goes from an output to an input", true);
          break;
        }
        try {
          doc.connect(*l);
        } catch (const std::exception& e) {
          app_.notify(e.what(), true);
        }
        break;
      }
      case App::Drag::Kind::Box: {
        const bool add = ImGui::GetIO().KeyCtrl || ImGui::GetIO().KeyShift;
        const ImVec2 a(std::min(d.start.x, m.x), std::min(d.start.y, m.y));
        const ImVec2 b(std::max(d.start.x, m.x), std::max(d.start.y, m.y));
        std::set<std::string> sel;
        if (dist2(a, b) > 9)
          for (const auto& [id, r] : app_.view().rects)
            if (r.max.x >= a.x && r.min.x <= b.x && r.max.y >= a.y && r.min.y <= b.y) sel.insert(id);
        doc.select(sel, add);
        break;
      }
      default:
        break;
    }
  }

  void node_menu() {
    if (!ImGui::BeginPopup("node_menu")) return;
    ImGui::TextDisabled("%s", menu_node_.c_str());
    if (ImGui::MenuItem("Run to here", "F6", false, !app_.runs().busy())) app_.run({menu_node_});
    if (app_.has_view(menu_node_) && ImGui::MenuItem("View")) app_.open_view(menu_node_);
    {
      CanvasView& v = app_.view();
      auto it = v.node_thumbnails.find(menu_node_);
      bool thumb = it == v.node_thumbnails.end() ? v.thumbnails : it->second;
      if (ImGui::MenuItem("Thumbnail", nullptr, &thumb)) v.node_thumbnails[menu_node_] = thumb;
    }
    if (ImGui::MenuItem("Duplicate", "Ctrl+D")) app_.duplicate_selection();
    if (ImGui::MenuItem("Copy", "Ctrl+C")) app_.copy_selection();
    if (ImGui::MenuItem("Delete", "Del")) app_.delete_selection();
    const GraphNode* n = app_.doc().graph().find_node(menu_node_);
    std::vector<Link> links;
    for (const auto& l : app_.doc().graph().links)
      if (l.from.node == menu_node_ || l.to.node == menu_node_) links.push_back(l);
    if (n && !links.empty() && ImGui::BeginMenu("Disconnect")) {
      for (const auto& l : links)
        if (ImGui::MenuItem(to_string(l).c_str())) app_.doc().disconnect(l);
      ImGui::EndMenu();
    }
    ImGui::EndPopup();
  }

  App& app_;
  Geometry g_;
  bool hovered_ = false;
  static inline std::string menu_node_;
  static inline std::string check_key_;
};

void handle_keys(App& app) {
  ImGuiIO& io = ImGui::GetIO();
  if (io.WantTextInput) return;
  const bool ctrl = io.KeyCtrl;
  auto pressed = [](int key) { return ImGui::IsKeyPressed(key, false); };
  if (ctrl && pressed(GLFW_KEY_Z))
    io.KeyShift ? app.redo() : app.undo();
  else if (ctrl && pressed(GLFW_KEY_Y))
    app.redo();
  else if (ctrl && pressed(GLFW_KEY_C))
    app.copy_selection();
  else if (ctrl && pressed(GLFW_KEY_X)) {
    app.copy_selection();
    app.delete_selection();
  } else if (ctrl && pressed(GLFW_KEY_V))
    app.paste();
  else if (ctrl && pressed(GLFW_KEY_D))
    app.duplicate_selection();
  else if (ctrl && pressed(GLFW_KEY_A))
    app.select_all();
  else if (ctrl && pressed(GLFW_KEY_S))
    app.save();
  else if (ctrl && pressed(GLFW_KEY_N))
    app.new_graph();
  else if (ctrl && pressed(GLFW_KEY_Q))
    app.request_quit();
  else if (pressed(GLFW_KEY_DELETE) || pressed(GLFW_KEY_BACKSPACE))
    app.delete_selection();
  else if (pressed(GLFW_KEY_SPACE)) {
    const CanvasView& v = app.view();
    app.open_palette(
        {(io.MousePos.x - v.origin.x) / v.zoom - v.pan.x, (io.MousePos.y - v.origin.y) / v.zoom - v.pan.y});
  } else if (pressed(GLFW_KEY_F))
    app.view().fit_request = true;
  else if (pressed(GLFW_KEY_L))
    app.view().lod = !app.view().lod;
  else if (pressed(GLFW_KEY_T))
    app.view().thumbnails = !app.view().thumbnails;
  else if (pressed(GLFW_KEY_B))
    app.view().bundle = !app.view().bundle;
  else if (pressed(GLFW_KEY_F5) && !app.runs().busy())
    app.run({}, io.KeyShift);  // Shift+F5: re-time the renderers
  else if (pressed(GLFW_KEY_F6) && !app.runs().busy() && app.doc().selection().size() == 1)
    app.run({*app.doc().selection().begin()});
  else if (pressed(GLFW_KEY_ESCAPE) && app.runs().busy())
    app.cancel_run();
}

}  // namespace

void draw_canvas(App& app) {
  CanvasPass(app).draw();
  if (ImGui::IsWindowFocused(ImGuiFocusedFlags_RootAndChildWindows) && !app.palette_open) handle_keys(app);
}

}  // namespace ibrflow::editor
