// Nodes on the canvas at three levels of detail: full (title with the type's
// label, pin names, state text), compact (titles at a readable minimum size,
// pin names while a row has room) and, far out, a title block; plus the
// node's thumbnail of its last output.
#include "canvas_geometry.h"
#include "theme.h"
#include "thumbnails.h"

#include <cfloat>
#include <cstdint>
#include <cstdio>

namespace ibrflow::editor {
namespace {

constexpr ImU32 kThumbBg = IM_COL32(24, 26, 30, 255);

// The longest prefix of `s` that fits `max_w`, with ".." when cut.
std::string elide(ImFont* font, float px, const std::string& s, float max_w) {
  if (font->CalcTextSizeA(px, FLT_MAX, 0, s.c_str()).x <= max_w) return s;
  std::string t = s;
  while (!t.empty() && font->CalcTextSizeA(px, FLT_MAX, 0, (t + "..").c_str()).x > max_w) t.pop_back();
  return t.empty() ? t : t + "..";
}

bool thumbnails_on(const CanvasView& v, const std::string& id) {
  auto it = v.node_thumbnails.find(id);
  return it == v.node_thumbnails.end() ? v.thumbnails : it->second;
}

// Where the thumbnail goes: between the pin rows and the state line.
std::pair<ImVec2, ImVec2> thumbnail_frame(const Geometry& g, const App& app, const GraphNode& n,
                                          const CanvasView::NodeRect& r) {
  const float z = app.view().zoom, pad = 6 * z;
  const float y = g.to_screen(app.node_pos(n.id)).y +
                  (kTitleH + static_cast<float>(rows_of(app.registry().find(n.type))) * kRowH + 2) * z;
  return {ImVec2(r.min.x + pad, y), ImVec2(r.max.x - pad, y + (kThumbH - 4) * z)};
}

class NodePainter {
 public:
  NodePainter(App& app, const Geometry& g, ImDrawList* dl, const GraphNode& n)
      : app_(app), g_(g), dl_(dl), n_(n), t_(app.registry().find(n.type)), r_(app.view().rects.at(n.id)) {}

  void draw(bool hovered) {
    const bool selected = app_.doc().selection().count(n_.id) != 0;
    const bool block = block_mode(v());
    const float round = z() >= kDetailZoom ? 6 * z() : 0.0f;
    const ImU32 cat = t_ ? theme::category_colour(t_->category) : theme::kBad;
    dl_->AddRectFilled(r_.min, r_.max, block ? cat : theme::kNodeBg, round);
    if (!block) dl_->AddRectFilled(r_.min, r_.title_max, cat, round, ImDrawFlags_RoundCornersTop);
    draw_title(block);
    dl_->AddRect(r_.min, r_.max, selected ? theme::kSelected : (hovered ? theme::kHover : theme::kBorder), round, 0,
                 selected ? 2.5f : 1.0f);
    if (t_ && !block) draw_pins();
    draw_thumbnail();
    draw_state();
  }

 private:
  const CanvasView& v() const { return app_.view(); }
  float z() const { return v().zoom; }
  float fs() const { return ImGui::GetFontSize() * z(); }
  ImFont* font() const { return ImGui::GetFont(); }
  ImVec4 clip() const { return ImVec4(r_.min.x, r_.min.y, r_.max.x - 4 * z(), r_.max.y); }

  void draw_title(bool block) {
    const float px = r_.title_px;
    const std::string label = t_ && !t_->label.empty() ? t_->label : n_.type;
    const float pad = std::max(3.0f, 6 * z()), w = r_.max.x - r_.min.x - 2 * pad;
    const float bar = r_.title_max.y - r_.min.y;
    // Zoomed in the title says the type too; zoomed out the id, which the
    // inspector and the scripts name the node by, is all that fits.
    const std::string text = elide(font(), px, z() >= kDetailZoom ? n_.id + "  " + label : n_.id, w);
    const ImVec4 c = clip();
    dl_->AddText(font(), px, ImVec2(r_.min.x + pad, r_.min.y + (bar - px) * 0.5f), theme::kTitleText, text.c_str(),
                 nullptr, 0, &c);
    // A title block has room for the type under the id when the node is tall enough.
    if (block && r_.max.y - r_.title_max.y > px + 4)
      dl_->AddText(font(), px, ImVec2(r_.min.x + pad, r_.title_max.y + 1), theme::kPortText,
                   elide(font(), px, label, w).c_str(), nullptr, 0, &c);
  }

  // Pin names at the canvas's scale, or at kMinPinPx while a row still
  // holds that much (with levels of detail).
  float pin_px() const {
    if (!v().lod) return z() >= kDetailZoom ? fs() : 0.0f;
    const float px = std::min(ImGui::GetFontSize(), std::max(fs(), kMinPinPx));
    return kRowH * z() + 1 >= px ? px : 0.0f;
  }

  void draw_pins() {
    const Vec2 p = app_.node_pos(n_.id);
    const float px = pin_px(), w = (r_.max.x - r_.min.x);
    const ImVec4 c = clip();
    auto pin = [&](const PortSpec& s, int i, bool out) {
      const ImVec2 ctr = pin_pos(g_, p, i, out);
      const bool hov = app_.hovered_pin && *app_.hovered_pin == PinRef{n_.id, s.name, out};
      const ImU32 col = theme::type_colour(s.type);
      const int seg = z() >= kDetailZoom ? 12 : 6;
      const float pr = kPinR * z();
      if (s.multi)
        dl_->AddRectFilled(ImVec2(ctr.x - pr, ctr.y - pr), ImVec2(ctr.x + pr, ctr.y + pr), col);
      else
        dl_->AddCircleFilled(ctr, pr * (hov ? 1.4f : 1.0f), col, seg);
      if (!out && s.required) dl_->AddCircle(ctr, (kPinR + 2) * z(), theme::kTitleText, seg, 1.0f);
      if (px <= 0) return;
      // An input shares its row with an output: each gets its side of the node.
      const auto& other = out ? t_->inputs : t_->outputs;
      const float room = (static_cast<std::size_t>(i) < other.size() ? w * (out ? 0.45f : 0.55f) : w) - 12 * z();
      const std::string label = elide(font(), px, s.name, room);
      const ImVec2 ts = font()->CalcTextSizeA(px, FLT_MAX, 0, label.c_str());
      const ImVec2 tp =
          out ? ImVec2(ctr.x - ts.x - 8 * z(), ctr.y - px * 0.5f) : ImVec2(ctr.x + 8 * z(), ctr.y - px * 0.5f);
      dl_->AddText(font(), px, tp, theme::kPortText, label.c_str(), nullptr, 0, &c);
    };
    for (std::size_t i = 0; i < t_->inputs.size(); ++i) pin(t_->inputs[i], static_cast<int>(i), false);
    for (std::size_t i = 0; i < t_->outputs.size(); ++i) pin(t_->outputs[i], static_cast<int>(i), true);
  }

  void draw_thumbnail() {
    const auto dir = thumbnail_source(app_, n_);
    if (!dir) return;
    const auto [a, b] = thumbnail_frame(g_, app_, n_, r_);
    dl_->AddRectFilled(a, b, kThumbBg);
    const Thumbnails::Texture* tex = app_.thumbnails().get(*dir);
    if (r_.thumb && tex && tex->id)  // else still decoding: the frame stays empty
      dl_->AddImage(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(tex->id)),
                    ImVec2(r_.thumb->x, r_.thumb->y), ImVec2(r_.thumb->z, r_.thumb->w));
  }

  void draw_state() {
    auto it = app_.node_states().find(n_.id);
    const NodeRunState s = it == app_.node_states().end() ? NodeRunState{} : it->second;
    const float y = r_.max.y - (kStateH + 2) * z();
    if (s.state == ViewState::Running) {
      const float w = (r_.max.x - r_.min.x - 12 * z()) * static_cast<float>(std::clamp(s.progress, 0.0, 1.0));
      dl_->AddRectFilled(ImVec2(r_.min.x + 6 * z(), y + 2 * z()),
                         ImVec2(r_.min.x + 6 * z() + w, y + (kStateH - 2) * z()), theme::kProgress, 3 * z());
    }
    if (z() < kDetailZoom) {  // a colour bar says the state; the tooltip has the words
      dl_->AddRectFilled(ImVec2(r_.min.x + 6 * z(), y + 6 * z()), ImVec2(r_.max.x - 6 * z(), y + 12 * z()),
                         theme::state_colour(s.state));
    } else {
      const ImVec4 c = clip();
      dl_->AddText(font(), fs() * 0.92f, ImVec2(r_.min.x + 8 * z(), y + 3 * z()), theme::state_colour(s.state),
                   state_text(s).c_str(), nullptr, 0, &c);
    }
  }

  App& app_;
  const Geometry& g_;
  ImDrawList* dl_;
  const GraphNode& n_;
  const NodeType* t_;
  const CanvasView::NodeRect& r_;
};

}  // namespace

float title_px(const CanvasView& v) {
  const float px = ImGui::GetFontSize() * v.zoom;
  return v.lod ? std::max(px, kMinTitlePx) : px;
}

float title_extra(const CanvasView& v) {
  return v.lod && !block_mode(v) ? std::max(0.0f, title_px(v) + 4 - kTitleH * v.zoom) : 0.0f;
}

bool block_mode(const CanvasView& v) { return v.lod && v.zoom < kBlockZoom; }

std::optional<std::filesystem::path> thumbnail_source(App& app, const GraphNode& n) {
  const NodeType* t = app.registry().find(n.type);
  if (!t || !thumbnails_on(app.view(), n.id)) return std::nullopt;
  auto st = app.node_states().find(n.id);
  if (st == app.node_states().end() || (st->second.state != ViewState::Done && st->second.state != ViewState::Cached))
    return std::nullopt;
  for (const auto& o : t->outputs) {
    auto f = st->second.outputs.find(o.name);
    if (!thumbnail_type(o.type) || f == st->second.outputs.end()) continue;
    const Thumbnails::Texture* tex = app.thumbnails().get(f->second);
    if (tex && !tex->id) continue;  // decoded to nothing: no frame for it
    return f->second;
  }
  return std::nullopt;
}

float node_height(App& app, const GraphNode& n) {
  const float base = kTitleH + static_cast<float>(rows_of(app.registry().find(n.type))) * kRowH + kStateH + 4;
  return thumbnail_source(app, n) ? base + kThumbH : base;
}

CanvasView::NodeRect measure_node(App& app, const Geometry& g, const GraphNode& n) {
  const CanvasView& v = app.view();
  const ImVec2 a = g.to_screen(app.node_pos(n.id));
  const float z = v.zoom;
  CanvasView::NodeRect r;
  r.min = ImVec2(a.x, a.y - title_extra(v));
  r.max = ImVec2(a.x + kNodeW * z, a.y + node_height(app, n) * z);
  r.title_max = ImVec2(a.x + kNodeW * z, a.y + kTitleH * z);
  r.title_px = title_px(v);
  // A title block holds its title inside the node: nothing else is drawn there.
  if (block_mode(v)) {
    r.min.y = a.y;
    r.title_max.y = a.y + std::max(kTitleH * z, r.title_px + 4);
  }
  const auto dir = thumbnail_source(app, n);
  const Thumbnails::Texture* tex = dir ? app.thumbnails().get(*dir) : nullptr;
  if (!tex || !tex->id) return r;
  // Fitted into its frame, aspect kept.
  const auto [p, q] = thumbnail_frame(g, app, n, r);
  const float s = std::min((q.x - p.x) / static_cast<float>(tex->width), (q.y - p.y) / static_cast<float>(tex->height));
  const float w = static_cast<float>(tex->width) * s, h = static_cast<float>(tex->height) * s;
  const ImVec2 p0(p.x + (q.x - p.x - w) * 0.5f, p.y + (q.y - p.y - h) * 0.5f);
  r.thumb = ImVec4(p0.x, p0.y, p0.x + w, p0.y + h);
  return r;
}

void draw_node(App& app, const Geometry& g, ImDrawList* dl, const GraphNode& n, bool hovered) {
  NodePainter(app, g, dl, n).draw(hovered);
}

std::string state_text(const NodeRunState& s) {
  char buf[64];
  switch (s.state) {
    case ViewState::Running:
      std::snprintf(buf, sizeof buf, "running %3.0f%% ", 100.0 * s.progress);
      return buf + s.message;
    case ViewState::Done:
      std::snprintf(buf, sizeof buf, "done in %.2f s", s.wall_s);
      return buf;
    case ViewState::Failed:
      return "failed: " + s.message;
    case ViewState::Skipped:
      return "skipped: " + s.message;
    default:
      return std::string(to_string(s.state));
  }
}

}  // namespace ibrflow::editor
