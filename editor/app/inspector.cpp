// The inspector: the selected node's params with widgets that match their
// kind, range and unit (doc as tooltip, reset to default, bind to a graph
// input), its run state and outputs; with no node selected, the graph header,
// its inputs and what validation says.
#include "app.h"
#include "theme.h"

#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace ibrflow::editor {
namespace {

struct Edit {
  json value;
  bool continuous = false;  // a drag in progress: merge into one undo step
};

// Text fields commit when the edit ends (Enter or focus lost), not per
// keystroke: one undo step per edit.
std::optional<Edit> text_widget(const char* id, const std::string& current) {
  static std::map<ImGuiID, std::string> editing;  // fields being edited, with their text
  const ImGuiID key = ImGui::GetID(id);
  auto it = editing.find(key);
  std::string text = it != editing.end() ? it->second : current;
  ImGui::SetNextItemWidth(-1);
  ImGui::InputText(id, &text);
  const bool done = ImGui::IsItemDeactivatedAfterEdit();
  if (ImGui::IsItemActive() && !done)
    editing[key] = text;
  else
    editing.erase(key);
  if (done && text != current) return Edit{text, false};
  return std::nullopt;
}

double drag_speed(const ParamSpec& s, double v) {
  if (s.step > 0) return s.step;
  if (s.min && s.max && std::isfinite(*s.max - *s.min)) return std::max(1e-6, (*s.max - *s.min) / 500.0);
  return std::max(1e-4, std::abs(v) * 0.01);
}

std::optional<Edit> value_widget(const char* id, const ParamSpec& s, const json& v) {
  const double lo = s.min.value_or(-std::numeric_limits<double>::max());
  const double hi = s.max.value_or(std::numeric_limits<double>::max());
  const std::string fmt = "%.6g" + (s.unit.empty() ? std::string() : " " + s.unit);
  ImGui::SetNextItemWidth(-1);
  switch (s.kind) {
    case ParamKind::Int: {
      long long x = v.is_number() ? v.get<long long>() : 0;
      const long long l = static_cast<long long>(std::max(lo, -9e18)), h = static_cast<long long>(std::min(hi, 9e18));
      const std::string ifmt = "%lld" + (s.unit.empty() ? std::string() : " " + s.unit);
      const float speed = s.step > 0 ? static_cast<float>(s.step) : 0.2f;
      if (ImGui::DragScalar(id, ImGuiDataType_S64, &x, speed, &l, &h, ifmt.c_str(), ImGuiSliderFlags_AlwaysClamp))
        return Edit{x, true};
      break;
    }
    case ParamKind::Float: {
      double x = v.is_number() ? v.get<double>() : 0.0;
      if (ImGui::DragScalar(id, ImGuiDataType_Double, &x, static_cast<float>(drag_speed(s, x)), &lo, &hi, fmt.c_str(),
                            ImGuiSliderFlags_AlwaysClamp))
        return Edit{x, true};
      break;
    }
    case ParamKind::Bool: {
      bool b = v.is_boolean() && v.get<bool>();
      if (ImGui::Checkbox(id, &b)) return Edit{b, false};
      break;
    }
    case ParamKind::Enum: {
      const std::string cur = v.is_string() ? v.get<std::string>() : "";
      if (ImGui::BeginCombo(id, cur.c_str())) {
        std::optional<Edit> e;
        for (const auto& c : s.choices)
          if (ImGui::Selectable(c.c_str(), c == cur)) e = Edit{c, false};
        ImGui::EndCombo();
        return e;
      }
      break;
    }
    case ParamKind::String:
    case ParamKind::Path:
      return text_widget(id, v.is_string() ? v.get<std::string>() : "");
    case ParamKind::Vec2:
    case ParamKind::Vec3: {
      const int n = s.kind == ParamKind::Vec2 ? 2 : 3;
      double x[3] = {0, 0, 0};
      for (int i = 0; i < n && v.is_array() && i < static_cast<int>(v.size()); ++i)
        x[i] = v[static_cast<std::size_t>(i)].get<double>();
      if (ImGui::DragScalarN(id, ImGuiDataType_Double, x, n, static_cast<float>(drag_speed(s, x[0])), &lo, &hi,
                             fmt.c_str(), ImGuiSliderFlags_AlwaysClamp)) {
        json a = json::array();
        for (int i = 0; i < n; ++i) a.push_back(x[i]);
        return Edit{a, true};
      }
      break;
    }
  }
  return std::nullopt;
}

std::string range_text(const ParamSpec& s) {
  std::string r;
  char buf[96];
  if (s.min || s.max) {
    std::snprintf(buf, sizeof buf, "range [%s, %s]", s.min ? std::to_string(*s.min).c_str() : "-inf",
                  s.max ? std::to_string(*s.max).c_str() : "inf");
    r = buf;
  }
  if (!s.unit.empty()) r += (r.empty() ? "" : ", ") + std::string("unit ") + s.unit;
  return r;
}

bool is_ref(const json& v) { return v.is_object() && v.contains("input"); }

// "only when prior is "beta"", for a param whose enabled_if does not hold.
std::string enabled_text(const ParamSpec& s) {
  std::string t = "only when " + s.enabled_if_param + " is";
  for (std::size_t i = 0; i < s.enabled_if_values.size(); ++i) t += (i ? " or " : " ") + s.enabled_if_values[i].dump();
  return t;
}

// The node's values as a run would resolve them; the defaults while a bound
// graph input has no value yet.
json current_params(const Document& doc, const GraphNode& n, const NodeType& t) {
  try {
    return resolve_params(doc.graph(), n, t);
  } catch (const std::invalid_argument&) {
    return t.default_params();
  }
}

void param_row(App& app, const GraphNode& n, const ParamSpec& s, bool enabled) {
  Document& doc = app.doc();
  ImGui::PushID(s.name.c_str());
  ImGui::TableNextRow();
  ImGui::TableNextColumn();
  const bool set = n.params.contains(s.name);
  const std::string& shown = s.label.empty() ? s.name : s.label;
  ImGui::TextColored(set ? ImVec4(1, 1, 1, 1) : ImVec4(0.7f, 0.7f, 0.7f, 1), "%s", shown.c_str());
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("%s%s\n%s (%s)\ndefault %s%s%s", s.label.empty() ? "" : (s.name + ": ").c_str(), s.doc.c_str(),
                      std::string(to_string(s.kind)).c_str(), range_text(s).c_str(), s.default_value.dump().c_str(),
                      s.invalidates ? "" : "\ndoes not change results (not in the cache key)",
                      s.enabled_if_param.empty() ? "" : ("\n" + enabled_text(s)).c_str());
  ImGui::TableNextColumn();
  const json cur = set ? n.params[s.name] : s.default_value;
  // Still editable in spirit (the value is kept and keyed), but greyed out so
  // the user sees it does nothing now.
  if (!enabled) ImGui::BeginDisabled();
  if (is_ref(cur)) {
    ImGui::TextColored(ImVec4(0.6f, 0.8f, 1, 1), "= input '%s'", cur["input"].get<std::string>().c_str());
  } else if (auto e = value_widget("##v", s, cur)) {
    app.guarded([&] { doc.set_param(n.id, s.name, e->value, e->continuous); });
  }
  if (!enabled) {
    ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled)) ImGui::SetTooltip("%s", enabled_text(s).c_str());
  }
  if (ImGui::IsItemDeactivatedAfterEdit()) doc.close_merge();
  ImGui::TableNextColumn();
  if (!set) ImGui::BeginDisabled();
  if (ImGui::SmallButton("R")) app.guarded([&] { doc.reset_param(n.id, s.name); });
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("reset to the default %s", s.default_value.dump().c_str());
  if (!set) ImGui::EndDisabled();
  ImGui::SameLine();
  if (!s.strokes_over.empty()) {
    if (ImGui::SmallButton("draw")) app.draw_strokes(n.id, s.name);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("draw strokes over the images of input '%s' (run the graph first)", s.strokes_over.c_str());
    ImGui::SameLine();
  }
  if (ImGui::SmallButton("in")) ImGui::OpenPopup("bind");
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("take the value from a graph input");
  if (ImGui::BeginPopup("bind")) {
    for (const auto& in : doc.graph().inputs)
      if (ImGui::MenuItem(in.name.c_str(), std::string(to_string(in.kind)).c_str()))
        app.guarded([&] { doc.bind_param(n.id, s.name, in.name); });
    if (doc.graph().inputs.empty()) ImGui::TextDisabled("the graph has no inputs");
    ImGui::EndPopup();
  }
  ImGui::PopID();
}

bool has_advanced(const NodeType& t) {
  for (const auto& s : t.params)
    if (s.advanced) return true;
  return false;
}

// Ungrouped params first, then each group under its name, in declaration
// order; advanced ones only on request (or when set away from the default).
void param_rows(App& app, const GraphNode& n, const NodeType& t) {
  const json values = current_params(app.doc(), n, t);
  std::vector<std::string> groups = {""};
  for (const auto& s : t.params)
    if (std::find(groups.begin(), groups.end(), s.group) == groups.end()) groups.push_back(s.group);
  for (const auto& g : groups) {
    bool header = g.empty();
    for (const auto& s : t.params) {
      if (s.group != g) continue;
      if (s.advanced && !app.show_advanced_params() && !n.params.contains(s.name)) continue;
      if (!header) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextDisabled("%s", g.c_str());
        header = true;
      }
      param_row(app, n, s, param_enabled(s, values));
    }
  }
}

void node_state(App& app, const GraphNode& n) {
  auto it = app.node_states().find(n.id);
  const NodeRunState s = it == app.node_states().end() ? NodeRunState{} : it->second;
  ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(theme::state_colour(s.state)), "%s",
                     std::string(to_string(s.state)).c_str());
  if (s.state == ViewState::Done) {
    ImGui::SameLine();
    ImGui::Text("in %.2f s", s.wall_s);
  }
  if (s.state == ViewState::Running) {
    ImGui::SameLine();
    ImGui::ProgressBar(static_cast<float>(s.progress), ImVec2(-1, 0), s.message.c_str());
  } else if (!s.message.empty()) {
    ImGui::PushTextWrapPos(0);
    ImGui::TextColored(ImVec4(1, 0.55f, 0.5f, 1), "%s", s.message.c_str());
    ImGui::PopTextWrapPos();
  }
  const bool busy = app.runs().busy();
  if (busy) ImGui::BeginDisabled();
  if (ImGui::Button("Run to here")) app.run({n.id});
  if (busy) ImGui::EndDisabled();
  for (const auto& [port, dir] : s.outputs) {
    ImGui::SameLine();
    if (ImGui::SmallButton(("preview " + port).c_str())) app.preview({n.id, port, true});
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", dir.string().c_str());
  }
}

void node_panel(App& app, const GraphNode& n) {
  const NodeType* t = app.registry().find(n.type);
  ImGui::Text("%s", n.id.c_str());
  ImGui::SameLine();
  ImGui::TextDisabled("%s v%d%s", n.type.c_str(), n.version, t ? (", plugin " + t->plugin).c_str() : "");
  if (!t) {
    ImGui::TextColored(ImVec4(1, 0.5f, 0.4f, 1), "unknown node type: kept as a placeholder");
    ImGui::TextWrapped("%s", app.registry().describe_sources().c_str());
    return;
  }
  ImGui::PushTextWrapPos(0);
  ImGui::TextDisabled("%s", t->doc.c_str());
  ImGui::PopTextWrapPos();
  node_state(app, n);
  bool exported = app.doc().exported(n.id);
  if (ImGui::Checkbox("export its outputs", &exported)) app.guarded([&] { app.doc().set_exported(n.id, exported); });
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "listed in the graph's \"exports\": `ibrflow run` copies its outputs to the output folder\n"
        "besides those of the sinks");
  ImGui::Separator();
  if (t->params.empty())
    ImGui::TextDisabled("no params");
  else if (ImGui::BeginTable("params", 3, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
    ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed, 120);
    ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
    const bool draws =
        std::any_of(t->params.begin(), t->params.end(), [](const ParamSpec& p) { return !p.strokes_over.empty(); });
    ImGui::TableSetupColumn("act", ImGuiTableColumnFlags_WidthFixed, draws ? 84.0f : 44.0f);
    param_rows(app, n, *t);
    ImGui::EndTable();
  }
  if (has_advanced(*t)) ImGui::Checkbox("show advanced params", &app.show_advanced_params());
}

void inputs_panel(App& app) {
  Document& doc = app.doc();
  static std::string new_name;
  static int new_kind = 0;
  if (ImGui::BeginTable("inputs", 3, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
    ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthFixed, 120);
    ImGui::TableSetupColumn("value", ImGuiTableColumnFlags_WidthStretch);
    ImGui::TableSetupColumn("act", ImGuiTableColumnFlags_WidthFixed, 24);
    for (const auto& in : doc.graph().inputs) {
      ImGui::PushID(in.name.c_str());
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(in.name.c_str());
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s (%s)", in.doc.c_str(), std::string(to_string(in.kind)).c_str());
      ImGui::TableNextColumn();
      ParamSpec s;
      s.kind = in.kind;
      if (auto e = value_widget("##v", s, in.default_value))
        app.guarded([&] { doc.set_input_value(in.name, e->value, e->continuous); });
      if (ImGui::IsItemDeactivatedAfterEdit()) doc.close_merge();
      ImGui::TableNextColumn();
      if (ImGui::SmallButton("x")) app.guarded([&] { doc.remove_input(in.name); });
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  static const char* kinds[] = {"int", "float", "bool", "enum", "string", "path", "vec2", "vec3"};
  ImGui::SetNextItemWidth(120);
  ImGui::InputTextWithHint("##newname", "new input", &new_name);
  ImGui::SameLine();
  ImGui::SetNextItemWidth(80);
  ImGui::Combo("##newkind", &new_kind, kinds, 8);
  ImGui::SameLine();
  if (ImGui::Button("Add input")) {
    GraphInput in;
    in.name = new_name;
    in.kind = static_cast<ParamKind>(new_kind);
    app.guarded([&] {
      doc.add_input(in);
      new_name.clear();
    });
  }
}

void graph_panel(App& app) {
  Document& doc = app.doc();
  ImGui::TextUnformatted("Graph");
  ImGui::TextDisabled("id");
  if (auto e = text_widget("##gid", doc.graph().id))
    app.guarded([&] { doc.set_header(e->value.get<std::string>(), doc.graph().doc); });
  ImGui::TextDisabled("doc");
  if (auto e = text_widget("##gdoc", doc.graph().doc))
    app.guarded([&] { doc.set_header(doc.graph().id, e->value.get<std::string>()); });
  ImGui::Separator();
  ImGui::TextUnformatted("Inputs");
  inputs_panel(app);
  ImGui::Separator();
  static std::uint64_t rev = ~0ull;
  static Validation v;
  if (rev != doc.revision()) {
    v = doc.validate();
    rev = doc.revision();
  }
  if (v.diagnostics.empty()) ImGui::TextColored(ImVec4(0.5f, 0.9f, 0.5f, 1), "valid: ready to run");
  ImGui::PushTextWrapPos(0);
  for (const auto& d : v.diagnostics)
    ImGui::TextColored(d.level == Diagnostic::Level::Error ? ImVec4(1, 0.5f, 0.45f, 1) : ImVec4(1, 0.85f, 0.4f, 1),
                       "%s%s", d.node.empty() ? "" : (d.node + ": ").c_str(), d.message.c_str());
  ImGui::PopTextWrapPos();
}

}  // namespace

void draw_inspector(App& app) {
  const auto& sel = app.doc().selection();
  if (sel.size() == 1)
    if (const GraphNode* n = app.doc().graph().find_node(*sel.begin())) {
      node_panel(app, *n);
      return;
    }
  if (sel.size() > 1) ImGui::Text("%zu nodes selected", sel.size());
  graph_panel(app);
}

}  // namespace ibrflow::editor
