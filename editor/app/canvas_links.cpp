// Links on the canvas: Bezier curves coloured by type, hidden by type (a stub
// at each pin says it is linked) or bundled by source; and the View menu's
// canvas switches.
#include "canvas_geometry.h"
#include "theme.h"

#include <cmath>
#include <map>
#include <set>

namespace ibrflow::editor {
namespace {

struct LinkEnds {
  ImVec2 a, b;
  ImU32 col;
};

// A short line out of the pin, the way its link would leave it.
void draw_stub(ImDrawList* dl, ImVec2 p, float dir, ImU32 col, float zoom, CanvasView::LinkStats& s) {
  const float len = std::max(9.0f, 16.0f * zoom);
  dl->AddLine(p, ImVec2(p.x + dir * len, p.y), col, std::max(1.5f, 2.5f * zoom));
  ++s.stubs;
  ++s.segments;
}

// One trunk from the output to each column of its targets, then a short fan
// into that column: a scene feeding a column of six renderers is one curve
// across the canvas instead of six.
void draw_bundle(ImDrawList* dl, ImVec2 a, std::vector<LinkEnds> ends, float zoom, CanvasView::LinkStats& s) {
  std::sort(ends.begin(), ends.end(), [](const LinkEnds& x, const LinkEnds& y) { return x.b.x < y.b.x; });
  const float column = 60.0f * std::max(zoom, 0.5f), lead = std::max(24.0f, 50.0f * zoom);
  for (std::size_t i = 0; i < ends.size();) {
    std::size_t j = i;
    float min_x = ends[i].b.x, sum_y = 0;
    for (; j < ends.size() && ends[j].b.x - ends[i].b.x < column; ++j) {
      min_x = std::min(min_x, ends[j].b.x);
      sum_y += ends[j].b.y;
    }
    const ImVec2 join(min_x - lead, sum_y / static_cast<float>(j - i));
    if (j - i < 2 || join.x < a.x + lead) {
      for (; i < j; ++i, ++s.curves) s.segments += draw_link_curve(dl, a, ends[i].b, ends[i].col, zoom);
      continue;
    }
    s.segments += draw_link_curve(dl, a, join, ends[i].col, zoom, 3.0f);
    ++s.curves;
    for (; i < j; ++i, ++s.curves) s.segments += draw_link_curve(dl, join, ends[i].b, ends[i].col, zoom * 0.5f);
  }
}

}  // namespace

int draw_link_curve(ImDrawList* dl, ImVec2 a, ImVec2 b, ImU32 col, float zoom, float thick) {
  const float dx = std::max(40.0f * zoom, std::abs(b.x - a.x) * 0.5f);
  const float len = std::abs(b.x - a.x) + std::abs(b.y - a.y) + dx;
  const int segments = std::clamp(static_cast<int>(len / 24.0f), 4, 32);
  dl->AddBezierCubic(a, ImVec2(a.x + dx, a.y), ImVec2(b.x - dx, b.y), b, col, std::max(1.0f, thick * zoom), segments);
  return segments;
}

void draw_links(App& app, const Geometry& g, ImDrawList* dl) {
  CanvasView& v = app.view();
  CanvasView::LinkStats& s = v.link_stats;
  s = {};
  std::set<std::pair<std::string, std::string>> stubbed;  // an output's stub, once
  std::map<std::pair<std::string, std::string>, std::vector<LinkEnds>> by_source;
  for (const auto& l : app.doc().graph().links) {
    auto a = pin_screen(app, g, l.from.node, l.from.port, true);
    auto b = pin_screen(app, g, l.to.node, l.to.port, false);
    if (!a || !b) continue;
    const GraphNode* n = app.doc().graph().find_node(l.from.node);
    const PortSpec* p =
        n && app.registry().find(n->type) ? app.registry().find(n->type)->find_output(l.from.port) : nullptr;
    const ImU32 col = p ? theme::type_colour(p->type) : theme::kBad;
    if (p && v.hidden_links.count(p->type)) {
      ++s.hidden;
      if (stubbed.insert({l.from.node, l.from.port}).second) draw_stub(dl, *a, 1, col, v.zoom, s);
      draw_stub(dl, *b, -1, col, v.zoom, s);
      continue;
    }
    by_source[{l.from.node, l.from.port}].push_back({*a, *b, col});
  }
  for (auto& [src, ends] : by_source) {
    if (v.bundle && ends.size() >= 3) {
      draw_bundle(dl, ends.front().a, ends, v.zoom, s);
      continue;
    }
    for (const auto& e : ends) s.segments += draw_link_curve(dl, e.a, e.b, e.col, v.zoom);
    s.curves += static_cast<int>(ends.size());
  }
}

void canvas_view_menu(App& app) {
  CanvasView& v = app.view();
  ImGui::Separator();
  ImGui::MenuItem("Readable titles when zoomed out", "L", &v.lod);
  ImGui::MenuItem("Thumbnails", "T", &v.thumbnails);
  ImGui::MenuItem("Bundle links by source", "B", &v.bundle);
  std::set<DataType> linked;
  for (const auto& l : app.doc().graph().links) {
    const GraphNode* n = app.doc().graph().find_node(l.from.node);
    const NodeType* t = n ? app.registry().find(n->type) : nullptr;
    if (const PortSpec* p = t ? t->find_output(l.from.port) : nullptr) linked.insert(p->type);
  }
  if (ImGui::BeginMenu("Hide links", !linked.empty())) {
    for (DataType t : linked) {
      bool hidden = v.hidden_links.count(t) != 0;
      ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(theme::type_colour(t)));
      if (ImGui::MenuItem(std::string(to_string(t)).c_str(), nullptr, &hidden)) {
        if (hidden)
          v.hidden_links.insert(t);
        else
          v.hidden_links.erase(t);
      }
      ImGui::PopStyleColor();
    }
    ImGui::EndMenu();
  }
}

}  // namespace ibrflow::editor
