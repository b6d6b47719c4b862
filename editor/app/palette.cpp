// The node palette (right click or Space): every node type of the loaded
// plugins, searchable by id, label, category and doc.
#include "app.h"

#include <imgui_stdlib.h>

#include <algorithm>
#include <cctype>

namespace ibrflow::editor {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Every word of the filter must appear somewhere in the type's text.
bool matches(const NodeType& t, const std::string& filter) {
  const std::string hay = lower(t.id + " " + t.label + " " + t.category + " " + t.doc);
  std::size_t i = 0;
  const std::string f = lower(filter);
  while (i < f.size()) {
    const std::size_t j = std::min(f.find(' ', i), f.size());
    if (j > i && hay.find(f.substr(i, j - i)) == std::string::npos) return false;
    i = j + 1;
  }
  return true;
}

}  // namespace

void draw_palette(App& app) {
  if (app.palette_open) {
    ImGui::OpenPopup("Add node");
    app.palette_open = false;
  }
  ImGui::SetNextWindowSize(ImVec2(440, 420), ImGuiCond_Appearing);
  if (!ImGui::BeginPopup("Add node")) return;
  if (app.palette_focus) {
    ImGui::SetKeyboardFocusHere();
    app.palette_focus = false;
  }
  ImGui::SetNextItemWidth(-1);
  const bool enter = ImGui::InputTextWithHint("##filter", "search node types", &app.palette_filter,
                                              ImGuiInputTextFlags_EnterReturnsTrue);
  std::vector<const NodeType*> shown;
  for (const NodeType* t : app.registry().types())
    if (matches(*t, app.palette_filter)) shown.push_back(t);
  std::stable_sort(shown.begin(), shown.end(),
                   [](const NodeType* a, const NodeType* b) { return a->category < b->category; });
  const NodeType* chosen = enter && !shown.empty() ? shown.front() : nullptr;
  ImGui::BeginChild("types");
  std::string category = "\x01";
  for (const NodeType* t : shown) {
    if (t->category != category) {
      category = t->category;
      ImGui::TextDisabled("%s", category.empty() ? "(no category)" : category.c_str());
    }
    const std::string label = "  " + (t->label.empty() ? t->id : t->label + "  (" + t->id + ")");
    if (ImGui::Selectable(label.c_str())) chosen = t;
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("%s v%d, plugin %s\n%s", t->id.c_str(), t->version, t->plugin.c_str(), t->doc.c_str());
  }
  if (shown.empty()) ImGui::TextDisabled("no node type matches (%zu loaded)", app.registry().types().size());
  ImGui::EndChild();
  if (chosen) {
    try {
      app.doc().add_node(chosen->id, app.palette_pos);
    } catch (const std::exception& e) {
      app.notify(e.what(), true);
    }
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
}

}  // namespace ibrflow::editor
