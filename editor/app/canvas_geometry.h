// Canvas geometry shared by the canvas's interaction (canvas.cpp) and its
// drawing (canvas_draw.cpp): node sizes in canvas units, pins, levels of detail.
#pragma once

#include "app.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::editor {

inline constexpr float kNodeW = 220, kTitleH = 22, kRowH = 20, kStateH = 20, kPinR = 5.5f;
inline constexpr float kThumbH = 100;  // canvas units between the pin rows and the state line
// Below this zoom pin names and rounded corners are too small to read or see:
// they are left out, which also keeps the triangle count (llvmpipe's cost) down.
inline constexpr float kDetailZoom = 0.6f;
// Level of detail: titles are drawn at no less than the UI font's size (13 px
// is the size ProggyClean is drawn crisp at), pin names at no less than
// kMinPinPx while a row has room for them, and below kBlockZoom a node is a
// title block only.
inline constexpr float kMinTitlePx = 13, kMinPinPx = 10, kBlockZoom = 0.35f;

struct Geometry {
  const App& app;
  const CanvasView& v;
  ImVec2 to_screen(Vec2 p) const {
    return {v.origin.x + (static_cast<float>(p.x) + v.pan.x) * v.zoom,
            v.origin.y + (static_cast<float>(p.y) + v.pan.y) * v.zoom};
  }
  Vec2 to_canvas(ImVec2 s) const {
    return {(s.x - v.origin.x) / v.zoom - v.pan.x, (s.y - v.origin.y) / v.zoom - v.pan.y};
  }
};

inline int rows_of(const NodeType* t) {
  if (!t) return 1;
  return std::max<int>({1, static_cast<int>(t->inputs.size()), static_cast<int>(t->outputs.size())});
}

inline ImVec2 pin_pos(const Geometry& g, Vec2 node, int index, bool output) {
  const ImVec2 o = g.to_screen(node);
  return {o.x + (output ? kNodeW : 0) * g.v.zoom,
          o.y + (kTitleH + (static_cast<float>(index) + 0.5f) * kRowH) * g.v.zoom};
}

inline int port_index(const std::vector<PortSpec>& ports, const std::string& name) {
  for (std::size_t i = 0; i < ports.size(); ++i)
    if (ports[i].name == name) return static_cast<int>(i);
  return -1;
}

inline std::optional<ImVec2> pin_screen(const App& app, const Geometry& g, const std::string& node,
                                        const std::string& port, bool output) {
  const GraphNode* n = app.doc().graph().find_node(node);
  const NodeType* t = n ? app.registry().find(n->type) : nullptr;
  if (!t) return std::nullopt;
  const int i = port_index(output ? t->outputs : t->inputs, port);
  if (i < 0) return std::nullopt;
  return pin_pos(g, app.node_pos(node), i, output);
}

inline float dist2(ImVec2 a, ImVec2 b) { return (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y); }

// The title's font size on screen, and how far (screen px) the title bar
// grows above the node so that it holds that font: upwards, so that pins and
// links stay where the canvas's scale puts them.
float title_px(const CanvasView& v);
float title_extra(const CanvasView& v);
bool block_mode(const CanvasView& v);

// The artifact folder the node's thumbnail shows, when thumbnails are on for
// it and its result has an image-like output whose thumbnail is not known to
// be empty (which starts its decoding).
std::optional<std::filesystem::path> thumbnail_source(App& app, const GraphNode& n);
float node_height(App& app, const GraphNode& n);

// Returns the segments drawn. llvmpipe's cost grows with triangles, not
// pixels (about 2 us each on two cores), so curves get as many segments as
// their length on screen needs.
int draw_link_curve(ImDrawList* dl, ImVec2 a, ImVec2 b, ImU32 col, float zoom, float thick = 2.0f);
void draw_links(App& app, const Geometry& g, ImDrawList* dl);
// The node's rectangles on screen this frame (drawn or cached alike).
CanvasView::NodeRect measure_node(App& app, const Geometry& g, const GraphNode& n);
void draw_node(App& app, const Geometry& g, ImDrawList* dl, const GraphNode& n, bool hovered);
std::string state_text(const NodeRunState& s);

}  // namespace ibrflow::editor
