#include "app.h"

#include "canvas_cache.h"
#include "thumbnails.h"
#include "view_panel.h"
#include "preview.h"

#include <imgui_stdlib.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace ibrflow::editor {
namespace {

constexpr float kInspectorWidth = 380.0f;
constexpr double kRefreshDelay = 0.3;  // s after the last edit before cache states are probed

}  // namespace

App::App(const Registry& reg, AppOptions opt)
    : reg_(reg),
      opt_(std::move(opt)),
      doc_(reg),
      runs_(std::make_unique<RunController>(reg, opt_.cache_dir, opt_.jobs)),
      preview_(std::make_unique<Preview>()),
      view_panel_(std::make_unique<ViewPanel>()),
      canvas_cache_(opt_.canvas_cache ? std::make_unique<CanvasCache>() : nullptr),
      thumbnails_(std::make_unique<Thumbnails>()) {
  if (opt_.interactive) {
    try {
      recent_ = std::make_unique<RecentFiles>(config_dir() / "recent.json");
      recent_->load();
      if (!recent_->warning().empty()) notify(recent_->warning(), true);
    } catch (const std::exception& e) {
      notify(std::string("recent files disabled: ") + e.what(), true);
    }
  }
  autosave_.reset(AutosaveTimer::Clock::now(), doc_.revision());
}

App::~App() = default;

void App::release_gl() {
  preview_.reset();
  view_panel_.reset();
  canvas_cache_.reset();
  thumbnails_.reset();
}

long App::canvas_redraws() const { return canvas_cache_ ? canvas_cache_->redraws() : -1; }

void App::notify(std::string text, bool error) {
  notice_ = std::move(text);
  notice_error_ = error;
  notice_until_ = ImGui::GetCurrentContext() ? ImGui::GetTime() + (error ? 12.0 : 5.0) : 1e9;
}

void App::guarded(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    notify(e.what(), true);
  }
}

bool App::animating() const {
  if (runs_->busy() || view_panel_->busy() || (thumbnails_ && thumbnails_->pending())) return true;
  return doc_.revision() != probed_rev_;
}

Vec2 App::node_pos(const std::string& id) const {
  if (auto p = doc_.position(id)) return *p;
  if (auto it = view_.auto_pos.find(id); it != view_.auto_pos.end()) return it->second;
  return {};
}

std::map<std::string, std::array<float, 4>> App::title_rects() const {
  const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
  std::map<std::string, std::array<float, 4>> out;
  for (const auto& [id, r] : view_.rects)
    out[id] = {r.min.x * scale.x, r.min.y * scale.y, r.max.x * scale.x, r.title_max.y * scale.y};
  return out;
}

std::map<std::string, std::array<float, 4>> App::panel_rects() const {
  const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
  auto out = view_panel_->rects();
  if (!preview_->empty() && preview_->image_rect()[2] > preview_->image_rect()[0])
    out["preview_image"] = preview_->image_rect();
  out["canvas"] = {view_.origin.x, view_.origin.y, view_.origin.x + view_.size.x, view_.origin.y + view_.size.y};
  for (auto& [id, r] : out) r = {r[0] * scale.x, r[1] * scale.y, r[2] * scale.x, r[3] * scale.y};
  return out;
}

// ---- files ------------------------------------------------------------------

void App::guard_unsaved(std::function<void()> then) {
  if (!doc_.dirty() || !opt_.interactive) {
    then();
    return;
  }
  pending_ = std::move(then);
  ask_unsaved_ = true;
}

void App::new_graph() {
  guard_unsaved([this] {
    doc_.clear();
    view_.auto_pos.clear();
    view_.fit_request = true;
    preview_->clear();
    view_panel_->close();
  });
}

void App::apply_load(const fs::path& file, const fs::path& source) {
  if (source == file) {
    doc_.load_file(file);
  } else {
    // Recovering an autosave: its text, but saving goes to the graph file.
    Document tmp(reg_);
    tmp.load_file(source);
    doc_.load_text(tmp.serialize(), file);
    doc_.mark_unsaved();
  }
  view_.auto_pos.clear();
  view_.fit_request = true;
  preview_->clear();
  view_panel_->close();
  if (recent_ && !file.empty()) {
    recent_->add(file);
    try {
      recent_->save();
    } catch (const std::exception& e) {
      notify(std::string("recent files: ") + e.what(), true);
    }
  }
  autosave_.reset(AutosaveTimer::Clock::now(), doc_.revision());
}

void App::open_or_throw(const fs::path& file) {
  apply_load(file, file);
  const Validation v = doc_.validate();
  notify("opened " + file.string() + (v.ok() ? "" : " (does not validate: see the inspector)"), !v.ok());
}

void App::open(const fs::path& file) {
  guard_unsaved([this, file] {
    try {
      if (opt_.interactive)
        if (auto a = recoverable_autosave(file)) {
          recover_file_ = file;
          recover_autosave_ = *a;
          ask_recover_ = true;
          return;
        }
      open_or_throw(file);
    } catch (const std::exception& e) {
      notify(e.what(), true);
    }
  });
}

bool App::save() {
  if (doc_.file().empty()) {
    ask_path_ = true;
    path_for_open_ = false;
    path_buf_ = "untitled.json";
    return false;
  }
  try {
    save_as_or_throw(doc_.file());
    return true;
  } catch (const std::exception& e) {
    notify(std::string("save failed: ") + e.what(), true);
    return false;
  }
}

void App::save_as_or_throw(const fs::path& file) {
  const fs::path old_autosave = autosave_path(doc_.file());
  doc_.save(file);
  std::error_code ec;
  fs::remove(old_autosave, ec);  // saved: nothing left to recover
  fs::remove(autosave_path(file), ec);
  if (recent_) {
    recent_->add(file);
    try {
      recent_->save();
    } catch (const std::exception&) {
    }
  }
  notify("saved " + file.string());
}

void App::request_quit() {
  guard_unsaved([this] { quit_ = true; });
}

// ---- edits --------------------------------------------------------------------

void App::run(std::vector<std::string> targets, bool retime) {
  const Validation v = doc_.validate();
  if (!v.ok()) {
    notify("the graph does not validate:\n" + v.summary(), true);
    return;
  }
  std::string why;
  if (!start_run(doc_.graph(), std::move(targets), &why, retime)) notify(why, true);
}

bool App::start_run(const Graph& g, std::vector<std::string> targets, std::string* why, bool retime) {
  const bool whole = targets.empty();
  if (!runs_->start(g, std::move(targets), why, retime)) return false;
  // A whole run reports every node: a cache probe of this revision queued
  // behind it would only repeat that (and, for a run with --set overrides,
  // relabel its results stale). A partial run leaves others to the probe.
  if (whole) {
    probed_rev_ = doc_.revision();
    last_edit_time_ = 0;
  }
  return true;
}

void App::delete_selection() {
  guarded([&] { doc_.remove_nodes(doc_.selection()); });
}

void App::copy_selection() {
  if (doc_.selection().empty()) return;
  clipboard = doc_.copy(doc_.selection());
  ImGui::SetClipboardText(clipboard.c_str());
}

void App::paste(Vec2 offset) {
  const char* sys = ImGui::GetClipboardText();
  const std::string text = sys && *sys ? std::string(sys) : clipboard;
  guarded([&] { doc_.paste(text, offset); });
}

void App::duplicate_selection() {
  guarded([&] { doc_.duplicate(doc_.selection()); });
}

void App::undo() {
  const std::string l = doc_.undo_label();
  if (doc_.undo()) notify("undid " + l);
}

void App::redo() {
  const std::string l = doc_.redo_label();
  if (doc_.redo()) notify("redid " + l);
}

void App::select_all() {
  std::set<std::string> all;
  for (const auto& n : doc_.graph().nodes) all.insert(n.id);
  doc_.select(all);
}

void App::preview(const PinRef& pin) {
  auto it = states_.find(pin.node);
  if (it == states_.end() || !it->second.outputs.count(pin.port)) {
    notify("'" + pin.node + "." + pin.port + "' has no result yet: run the graph first", true);
    return;
  }
  preview_->show(it->second.outputs.at(pin.port), pin.node + "." + pin.port);
}

void App::draw_strokes_or_throw(const std::string& node, const std::string& param) {
  const GraphNode* n = doc_.graph().find_node(node);
  if (!n) throw std::runtime_error("no node '" + node + "' in the graph");
  const NodeType* t = reg_.find(n->type);
  const ParamSpec* spec = t ? t->find_param(param) : nullptr;
  if (!spec || spec->strokes_over.empty())
    throw std::runtime_error("'" + node + "." + param + "' is not a param strokes are drawn for");
  const auto inputs = linked_input_artifacts(doc_.graph(), runs_->states(), node);
  const auto in = inputs.find(spec->strokes_over);
  if (in == inputs.end())
    throw std::runtime_error("node '" + node + "': link its input '" + spec->strokes_over + "' to draw strokes over");
  std::string file = resolve_params(doc_.graph(), *n, *t).value(param, std::string());
  if (file.empty()) {
    if (n->params.contains(param) && n->params[param].is_object())
      throw std::runtime_error("'" + node + "." + param + "' is bound to a graph input: give that input a file");
    const std::string stem = doc_.file().empty() ? std::string("graph") : doc_.file().stem().string();
    file = stem + "." + node + "." + param + ".json";
    doc_.set_param(node, param, file);
  }
  fs::path path = file;
  if (path.is_relative()) path = doc_.graph().base_dir / path;
  auto editor = std::make_unique<StrokeEditor>(path, spec->stroke_labels);
  // The file is an input of the node: its cache state changes with it.
  preview_->show_strokes(in->second, node + "." + param, std::move(editor), [this] { probed_rev_ = ~0ull; });
}

void App::draw_strokes(const std::string& node, const std::string& param) {
  guarded([&] { draw_strokes_or_throw(node, param); });
}

bool App::has_view(const std::string& node) const {
  const GraphNode* n = doc_.graph().find_node(node);
  const NodeType* t = n ? reg_.find(n->type) : nullptr;
  return t && t->view;
}

void App::open_view_or_throw(const std::string& node, const std::string& mode) {
  const GraphNode* n = doc_.graph().find_node(node);
  if (!n) throw std::runtime_error("no node '" + node + "' in the graph");
  const NodeType* t = reg_.find(n->type);
  if (!t || !t->view) throw std::runtime_error("node '" + node + "' (" + n->type + ") has no interactive view");
  ViewRequest r;
  r.node = node;
  r.type = n->type;
  r.params = resolve_params(doc_.graph(), *n, *t);
  fs::path path_file = doc_.file();
  if (!path_file.empty()) path_file.replace_extension(".path.json");
  view_panel_->open(t->view, std::move(r), linked_input_artifacts(doc_.graph(), runs_->states(), node), mode,
                    path_file);
}

void App::open_view(const std::string& node, const std::string& mode) {
  guarded([&] { open_view_or_throw(node, mode); });
}

void App::open_palette(Vec2 canvas_pos) {
  palette_open = true;
  palette_focus = true;
  palette_pos = canvas_pos;
  palette_filter.clear();
}

// ---- per frame ----------------------------------------------------------------

void App::after_edit_checks() {
  const double now = ImGui::GetTime();
  if (runs_->generation() != states_gen_) {
    states_gen_ = runs_->generation();
    states_ = runs_->states();
  }
  // Probe the cache for the edited graph once edits pause.
  if (doc_.revision() != probed_rev_) {
    if (last_edit_time_ == 0) last_edit_time_ = now;
    if (now - last_edit_time_ >= kRefreshDelay && !runs_->busy()) {
      runs_->refresh(doc_.graph());
      probed_rev_ = doc_.revision();
      last_edit_time_ = 0;
    }
  }
  const auto t = AutosaveTimer::Clock::now();
  if (autosave_.due(t, doc_.revision(), doc_.dirty())) {
    try {
      write_autosave(doc_, autosave_path(doc_.file()));
    } catch (const std::exception& e) {
      notify(std::string("autosave failed: ") + e.what(), true);
    }
    autosave_.written(t, doc_.revision());
  }
}

void App::frame() {
  after_edit_checks();
  thumbnails_->poll();
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(vp->WorkPos);
  ImGui::SetNextWindowSize(vp->WorkSize);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowRounding, 0.0f);
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(4, 4));
  ImGui::Begin("ibrflow-editor", nullptr,
               ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_MenuBar | ImGuiWindowFlags_NoBringToFrontOnFocus |
                   ImGuiWindowFlags_NoSavedSettings);
  ImGui::PopStyleVar(2);
  draw_menu();
  const float status_h = ImGui::GetFrameHeightWithSpacing();
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  ImGui::BeginChild("canvas", ImVec2(avail.x - kInspectorWidth, avail.y - status_h), true,
                    ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoScrollWithMouse | ImGuiWindowFlags_NoMove);
  draw_canvas(*this);
  ImGui::EndChild();
  ImGui::SameLine();
  ImGui::BeginChild("side", ImVec2(0, avail.y - status_h), false);
  const float side_h = ImGui::GetContentRegionAvail().y;
  ImGui::BeginChild("inspector", ImVec2(0, preview_->empty() ? side_h : side_h * 0.55f), true);
  draw_inspector(*this);
  ImGui::EndChild();
  if (!preview_->empty()) {
    ImGui::BeginChild("preview", ImVec2(0, 0), true);
    preview_->draw();
    ImGui::EndChild();
  }
  ImGui::EndChild();
  draw_status();
  ImGui::End();
  // The viewer floats over the canvas's right half until the user moves it.
  view_panel_->draw(view_.origin.x + std::max(10.0f, view_.size.x - 580.0f), view_.origin.y + 10.0f);
  draw_palette(*this);
  draw_prompts();
}

void App::draw_menu() {
  if (!ImGui::BeginMenuBar()) return;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("New", "Ctrl+N")) new_graph();
    if (ImGui::MenuItem("Open...", "Ctrl+O")) {
      ask_path_ = true;
      path_for_open_ = true;
      path_buf_ = doc_.file().string();
    }
    if (recent_ && ImGui::BeginMenu("Open recent", !recent_->items().empty())) {
      for (const auto& f : recent_->items())
        if (ImGui::MenuItem(f.string().c_str())) open(f);
      ImGui::EndMenu();
    }
    if (ImGui::MenuItem("Save", "Ctrl+S")) save();
    if (ImGui::MenuItem("Save as...")) {
      ask_path_ = true;
      path_for_open_ = false;
      path_buf_ = doc_.file().string();
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) request_quit();
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    if (ImGui::MenuItem(("Undo " + doc_.undo_label()).c_str(), "Ctrl+Z", false, doc_.can_undo())) undo();
    if (ImGui::MenuItem(("Redo " + doc_.redo_label()).c_str(), "Ctrl+Shift+Z", false, doc_.can_redo())) redo();
    ImGui::Separator();
    const bool sel = !doc_.selection().empty();
    if (ImGui::MenuItem("Copy", "Ctrl+C", false, sel)) copy_selection();
    if (ImGui::MenuItem("Paste", "Ctrl+V")) paste();
    if (ImGui::MenuItem("Duplicate", "Ctrl+D", false, sel)) duplicate_selection();
    if (ImGui::MenuItem("Delete", "Del", false, sel)) delete_selection();
    if (ImGui::MenuItem("Select all", "Ctrl+A")) select_all();
    if (ImGui::MenuItem("Add node...", "Space")) open_palette({0, 0});
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Run")) {
    const bool busy = runs_->busy();
    if (ImGui::MenuItem("Run graph", "F5", false, !busy)) run();
    // A report refuses frame times of different runs: this measures every
    // cached renderer again in one run (ibrflow run --retime).
    if (ImGui::MenuItem("Re-time renders", "Shift+F5", false, !busy)) run({}, true);
    const bool one = doc_.selection().size() == 1;
    if (ImGui::MenuItem("Run to selected", "F6", false, !busy && one)) run({*doc_.selection().begin()});
    if (ImGui::MenuItem("Cancel", "Esc", false, busy)) cancel_run();
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    if (ImGui::MenuItem("Frame all", "F")) view_.fit_request = true;
    canvas_view_menu(*this);
    ImGui::EndMenu();
  }
  ImGui::EndMenuBar();
}

void App::draw_status() {
  std::string left =
      (doc_.file().empty() ? std::string("untitled") : doc_.file().string()) + (doc_.dirty() ? " *" : "");
  if (runs_->busy()) left += "  |  running...";
  if (const std::string e = runs_->last_error(); !e.empty()) left += "  |  run error: " + e.substr(0, e.find('\n'));
  ImGui::TextUnformatted(left.c_str());
  if (!notice_.empty() && ImGui::GetTime() < notice_until_) {
    ImGui::SameLine();
    ImGui::TextColored(notice_error_ ? ImVec4(1, 0.45f, 0.4f, 1) : ImVec4(0.6f, 0.9f, 0.6f, 1), "  %s",
                       notice_.substr(0, notice_.find('\n')).c_str());
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", notice_.c_str());
  }
}

void App::run_pending() {
  if (pending_) std::exchange(pending_, {})();
}

// Cancel drops what was waiting for the prompt's answer.
void App::cancel_button() {
  ImGui::SameLine();
  if (ImGui::Button("Cancel")) {
    pending_ = {};
    ImGui::CloseCurrentPopup();
  }
}

void App::draw_prompts() {
  if (ask_unsaved_) {
    ImGui::OpenPopup("Unsaved changes");
    ask_unsaved_ = false;
  }
  if (ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::Text("%s has unsaved changes.", doc_.file().empty() ? "The graph" : doc_.file().string().c_str());
    if (ImGui::Button("Save")) {
      if (save()) run_pending();
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Discard")) {
      run_pending();
      ImGui::CloseCurrentPopup();
    }
    cancel_button();
    ImGui::EndPopup();
  }
  if (ask_recover_) {
    ImGui::OpenPopup("Recover autosave");
    ask_recover_ = false;
  }
  if (ImGui::BeginPopupModal("Recover autosave", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::Text("An autosave newer than %s exists\n(%s): the editor stopped without saving.",
                recover_file_.string().c_str(), recover_autosave_.string().c_str());
    auto load = [&](const fs::path& src) {
      try {
        apply_load(recover_file_, src);
      } catch (const std::exception& e) {
        notify(e.what(), true);
      }
      ImGui::CloseCurrentPopup();
    };
    if (ImGui::Button("Recover")) load(recover_autosave_);
    ImGui::SameLine();
    if (ImGui::Button("Open the saved file")) load(recover_file_);
    ImGui::EndPopup();
  }
  if (ask_path_) {
    ImGui::OpenPopup("File path");
    ask_path_ = false;
  }
  if (ImGui::BeginPopupModal("File path", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::TextUnformatted(path_for_open_ ? "Open graph file:" : "Save graph as:");
    ImGui::SetNextItemWidth(520);
    if (ImGui::IsWindowAppearing()) ImGui::SetKeyboardFocusHere();
    const bool enter = ImGui::InputText("##path", &path_buf_, ImGuiInputTextFlags_EnterReturnsTrue);
    if ((ImGui::Button("OK") || enter) && !path_buf_.empty()) {
      const fs::path p = path_buf_;
      if (path_for_open_) {
        open(p);
      } else {
        try {
          save_as_or_throw(p);
          run_pending();
        } catch (const std::exception& e) {
          notify(std::string("save failed: ") + e.what(), true);
        }
      }
      ImGui::CloseCurrentPopup();
    }
    cancel_button();
    ImGui::EndPopup();
  }
}

}  // namespace ibrflow::editor
