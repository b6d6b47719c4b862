#include "script.h"

#include "preview.h"
#include "thumbnails.h"
#include "view_panel.h"

#include <algorithm>
#include <array>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace ibrflow::editor {
namespace {

std::string expand_vars(const std::string& s, const std::string& where) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '$' && i + 1 < s.size() && s[i + 1] == '{') {
      const std::size_t end = s.find('}', i);
      if (end == std::string::npos) throw std::runtime_error(where + ": unclosed ${");
      const std::string name = s.substr(i + 2, end - i - 2);
      const char* v = std::getenv(name.c_str());
      if (!v) throw std::runtime_error(where + ": environment variable '" + name + "' is not set");
      out += v;
      i = end;
    } else {
      out += s[i];
    }
  }
  return out;
}

std::vector<std::string> split_words(const std::string& line, const std::string& where) {
  std::vector<std::string> words;
  std::string cur;
  bool in_word = false, quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '\\' && i + 1 < line.size())
        cur += line[++i];
      else if (c == '"')
        quoted = false;
      else
        cur += c;
    } else if (c == '"') {
      quoted = in_word = true;
    } else if (c == ' ' || c == '\t' || c == '\r') {
      if (in_word) words.push_back(std::move(cur));
      cur.clear();
      in_word = false;
    } else {
      cur += c;
      in_word = true;
    }
  }
  if (quoted) throw std::runtime_error(where + ": unclosed quote");
  if (in_word) words.push_back(std::move(cur));
  return words;
}

json parse_value(const std::string& s) {
  try {
    return json::parse(s);
  } catch (const json::exception&) {
    return s;  // bare words are strings, as with `ibrflow run --set`
  }
}

std::pair<std::string, std::string> dotted(const std::string& s) {
  const auto dot = s.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == s.size())
    throw std::runtime_error("expected NODE.NAME, got '" + s + "'");
  return {s.substr(0, dot), s.substr(dot + 1)};
}

// "a.out -> b.in" or "a.out b.in" from the words after the command.
Link link_of(const std::vector<std::string>& w, std::size_t first) {
  std::vector<std::string> ends;
  for (std::size_t i = first; i < w.size() && ends.size() < 2; ++i)
    if (w[i] != "->") ends.push_back(w[i]);
  if (ends.size() != 2) throw std::runtime_error("expected FROM.OUT -> TO.IN");
  const auto [a, ap] = dotted(ends[0]);
  const auto [b, bp] = dotted(ends[1]);
  return Link{{a, ap}, {b, bp}};
}

double number(const std::string& s) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size()) throw std::runtime_error("expected a number, got '" + s + "'");
  return v;
}

bool on_off(const std::vector<std::string>& w, const char* usage) {
  if (w.size() < 2 || (w[1] != "on" && w[1] != "off")) throw std::runtime_error(std::string("usage: ") + usage);
  return w[1] == "on";
}

std::optional<ParamKind> kind_named(const std::string& s) {
  for (auto k : {ParamKind::Int, ParamKind::Float, ParamKind::Bool, ParamKind::Enum, ParamKind::String, ParamKind::Path,
                 ParamKind::Vec2, ParamKind::Vec3})
    if (to_string(k) == s) return k;
  return std::nullopt;
}

}  // namespace

std::vector<ScriptLine> parse_script(const std::string& text, const std::string& source) {
  std::vector<ScriptLine> out;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = source + ":" + std::to_string(n);
    out.push_back({n, split_words(expand_vars(line, where), where)});
  }
  return out;
}

ScriptRunner::ScriptRunner(App& app, std::vector<ScriptLine> lines, std::string source)
    : app_(app), lines_(std::move(lines)), source_(std::move(source)) {}

void ScriptRunner::fail(const ScriptLine& l, const std::string& message) {
  error_ = source_ + ":" + std::to_string(l.line) + ": " + message;
  done_ = true;
}

std::optional<std::filesystem::path> ScriptRunner::take_screenshot() {
  return std::exchange(screenshot_, std::nullopt);
}

bool ScriptRunner::step() {
  while (!done_ && pc_ < lines_.size()) {
    const ScriptLine& l = lines_[pc_];
    bool finished = false;
    try {
      finished = exec(l);
    } catch (const std::exception& e) {
      fail(l, e.what());
      break;
    }
    if (!finished) return true;  // resume on the next frame
    ++pc_;
    frames_left_ = -1;
    deadline_.reset();
  }
  done_ = true;
  return false;
}

bool ScriptRunner::wait_run(const ScriptLine& l) {
  if (!deadline_) {
    const double s = l.words.size() > 1 ? number(l.words[1]) : 600.0;
    deadline_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long long>(s * 1000));
  }
  if (app_.runs().busy()) {
    if (std::chrono::steady_clock::now() > *deadline_) throw std::runtime_error("the run did not finish in time");
    return false;
  }
  if (const std::string e = app_.runs().last_error(); !e.empty()) throw std::runtime_error("run: " + e);
  for (const auto& [id, s] : app_.runs().states())
    if (s.state == ViewState::Failed) throw std::runtime_error("node '" + id + "' failed: " + s.message);
  return true;
}

// Opens (or switches) the node's view, then waits for its first frame.
bool ScriptRunner::view_frame(const std::vector<std::string>& w) {
  ViewPanel& v = app_.view_panel();
  if (!deadline_) {
    // Counted after opening: a rebuilt view starts again from 0 frames.
    app_.open_view_or_throw(w[1], w.size() > 2 ? w[2] : "");
    view_frames_ = v.frames_rendered();
    deadline_ = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  }
  if (!v.error().empty()) throw std::runtime_error("view " + w[1] + ": " + v.error());
  if (!v.loading() && !v.busy() && v.frames_rendered() > view_frames_) return true;
  if (std::chrono::steady_clock::now() > *deadline_) throw std::runtime_error("view " + w[1] + ": no frame in 120 s");
  return false;
}

// The canvas's view switches (levels of detail, thumbnails, links by type).
bool ScriptRunner::exec_canvas(const ScriptLine& l, const std::string& cmd) {
  const auto& w = l.words;
  CanvasView& v = app_.view();
  if (cmd == "lod") {
    v.lod = on_off(w, "lod on|off");
  } else if (cmd == "bundle") {
    v.bundle = on_off(w, "bundle on|off");
  } else if (cmd == "zoom") {
    if (w.size() != 2) throw std::runtime_error("usage: zoom Z");
    const float z = static_cast<float>(number(w[1]));
    if (!(z > 0)) throw std::runtime_error("zoom must be > 0");
    v.pan = {v.pan.x + v.size.x * 0.5f * (1 / z - 1 / v.zoom), v.pan.y + v.size.y * 0.5f * (1 / z - 1 / v.zoom)};
    v.zoom = z;
  } else if (cmd == "thumbnails") {
    const bool on = on_off(w, "thumbnails on|off [NODE]...");
    if (w.size() == 2) v.thumbnails = on;
    for (std::size_t i = 2; i < w.size(); ++i) {
      if (!app_.doc().graph().find_node(w[i])) throw std::runtime_error("no node '" + w[i] + "' in the graph");
      v.node_thumbnails[w[i]] = on;
    }
  } else if (cmd == "wait_thumbnails") {
    // One frame first: the canvas asks for thumbnails while it draws.
    if (frames_left_ < 0) {
      frames_left_ = 0;
      const double s = w.size() > 1 ? number(w[1]) : 60.0;
      deadline_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long long>(s * 1000));
      return false;
    }
    if (!app_.thumbnails().pending()) return true;
    if (std::chrono::steady_clock::now() > *deadline_) throw std::runtime_error("thumbnails not decoded in time");
    return false;
  } else if (cmd == "hide_links" || cmd == "show_links") {
    if (w.size() != 2) throw std::runtime_error("usage: " + cmd + " TYPE");
    const auto t = data_type_from_string(w[1]);
    if (!t) throw std::runtime_error("unknown data type '" + w[1] + "'");
    if (cmd == "hide_links")
      v.hidden_links.insert(*t);
    else
      v.hidden_links.erase(*t);
  } else {
    return exec_run(l, cmd);
  }
  return true;
}

bool ScriptRunner::exec_run(const ScriptLine& l, const std::string& cmd) {
  Document& doc = app_.doc();
  if (cmd == "run") {
    const Validation v = doc.validate();
    if (!v.ok()) throw std::runtime_error("the graph does not validate:\n" + v.summary());
    // --set changes only the graph this run gets: a test runs a smaller
    // scene and still saves the document it built.
    Graph g = doc.graph();
    std::vector<std::string> targets;
    bool retime = false;
    for (std::size_t i = 1; i < l.words.size(); ++i) {
      if (l.words[i] == "--retime") {
        retime = true;
        continue;
      }
      if (l.words[i] != "--set") {
        targets.push_back(l.words[i]);
        continue;
      }
      if (++i == l.words.size())
        throw std::runtime_error("usage: run [--retime] [--set NODE.PARAM=VALUE | INPUT=VALUE]... [NODE]...");
      apply_override(g, app_.registry(), l.words[i]);
    }
    std::string why;
    if (!app_.start_run(g, targets, &why, retime)) throw std::runtime_error(why);
    return true;
  }
  if (cmd == "wait") return wait_run(l);
  if (cmd == "cancel") {
    app_.cancel_run();
    return true;
  }
  if (cmd == "expect_state") {
    if (l.words.size() != 3) throw std::runtime_error("expect_state NODE STATE");
    const auto st = app_.runs().states();
    const auto it = st.find(l.words[1]);
    const std::string got = it == st.end() ? "stale" : std::string(to_string(it->second.state));
    if (got != l.words[2]) throw std::runtime_error("node '" + l.words[1] + "' is " + got + ", expected " + l.words[2]);
    return true;
  }
  throw std::runtime_error("unknown action '" + cmd + "'");
}

bool ScriptRunner::exec(const ScriptLine& l) {
  const auto& w = l.words;
  const std::string& cmd = w.at(0);
  auto need = [&](std::size_t n, const char* usage) {
    if (w.size() < n + 1) throw std::runtime_error(std::string("usage: ") + usage);
  };
  Document& doc = app_.doc();
  if (cmd == "new")
    doc.clear();
  else if (cmd == "open") {
    need(1, "open FILE");
    app_.open_or_throw(w[1]);
  } else if (cmd == "save") {
    app_.save_as_or_throw(w.size() > 1 ? std::filesystem::path(w[1]) : doc.file());
  } else if (cmd == "quit") {
    app_.force_quit();
    done_ = true;
  } else if (cmd == "header") {
    need(2, "header ID DOC");
    doc.set_header(w[1], w[2]);
  } else if (cmd == "input") {
    need(3, "input NAME KIND DEFAULT_JSON [DOC]");
    const auto k = kind_named(w[2]);
    if (!k) throw std::runtime_error("unknown input kind '" + w[2] + "'");
    doc.add_input({w[1], *k, parse_value(w[3]), w.size() > 4 ? w[4] : ""});
  } else if (cmd == "add") {
    need(4, "add TYPE ID X Y");
    doc.add_node(w[1], {number(w[3]), number(w[4])}, w[2]);
  } else if (cmd == "delete") {
    doc.remove_nodes({w.begin() + 1, w.end()});
  } else if (cmd == "select") {
    doc.select({w.begin() + 1, w.end()});
  } else if (cmd == "move") {
    need(3, "move ID DX DY");
    doc.move_nodes({w[1]}, {number(w[2]), number(w[3])});
  } else if (cmd == "link") {
    doc.connect(link_of(w, 1));
  } else if (cmd == "unlink") {
    doc.disconnect(link_of(w, 1));
  } else if (cmd == "expect_refused") {
    const Link lk = link_of(w, 1);
    const LinkCheck c = doc.check_link(lk);
    if (c.ok) throw std::runtime_error("link " + to_string(lk) + " was accepted");
    const std::string& text = w.back();
    if (w.size() > 3 && w[w.size() - 2] != "->" && c.reason.find(text) == std::string::npos)
      throw std::runtime_error("refused for '" + c.reason + "', expected a reason with '" + text + "'");
  } else if (cmd == "set") {
    need(2, "set NODE.PARAM JSON");
    const auto [n, p] = dotted(w[1]);
    doc.set_param(n, p, parse_value(w[2]));
  } else if (cmd == "reset") {
    need(1, "reset NODE.PARAM");
    const auto [n, p] = dotted(w[1]);
    doc.reset_param(n, p);
  } else if (cmd == "bind") {
    need(2, "bind NODE.PARAM INPUT");
    const auto [n, p] = dotted(w[1]);
    doc.bind_param(n, p, w[2]);
  } else if (cmd == "export" || cmd == "unexport") {
    need(1, "export NODE... | unexport NODE...");
    for (std::size_t i = 1; i < w.size(); ++i) doc.set_exported(w[i], cmd == "export");
  } else if (cmd == "copy") {
    app_.clipboard = doc.copy(doc.selection());
  } else if (cmd == "paste") {
    need(2, "paste DX DY");
    doc.paste(app_.clipboard, {number(w[1]), number(w[2])});
  } else if (cmd == "duplicate") {
    doc.duplicate(doc.selection());
  } else if (cmd == "undo") {
    if (!doc.undo()) throw std::runtime_error("nothing to undo");
  } else if (cmd == "redo") {
    if (!doc.redo()) throw std::runtime_error("nothing to redo");
  } else if (cmd == "expect_nodes") {
    need(1, "expect_nodes N");
    if (static_cast<double>(doc.graph().nodes.size()) != number(w[1]))
      throw std::runtime_error("the graph has " + std::to_string(doc.graph().nodes.size()) + " nodes, expected " +
                               w[1]);
  } else if (cmd == "preview") {
    need(1, "preview NODE.PORT");
    const auto [n, p] = dotted(w[1]);
    if (frames_left_ < 0) {
      const auto st = app_.runs().states();
      if (!st.count(n) || !st.at(n).outputs.count(p))
        throw std::runtime_error("'" + w[1] + "' has no result to preview");
      app_.preview({n, p, true});
      frames_left_ = 2;
    }
    return --frames_left_ <= 0;
  } else if (cmd == "strokes") {
    need(1, "strokes NODE.PARAM");
    const auto [n, p] = dotted(w[1]);
    if (frames_left_ < 0) {
      app_.draw_strokes_or_throw(n, p);
      frames_left_ = 2;
    }
    // Frames until the images are decoded and shown.
    if (--frames_left_ > 0 || !app_.preview_panel().ready()) {
      frames_left_ = std::max(frames_left_, 1);
      return false;
    }
    frames_left_ = -1;
    return true;
  } else if (cmd == "stroke") {
    need(3, "stroke VIEW LABEL X,Y [X,Y]...");
    StrokeEditor* e = app_.preview_panel().strokes();
    if (!e) throw std::runtime_error("no strokes are being drawn: 'strokes NODE.PARAM' first");
    const auto& labels = e->labels();
    const auto it = std::find(labels.begin(), labels.end(), w[2]);
    if (it == labels.end()) throw std::runtime_error("'" + w[2] + "' is not one of this param's stroke labels");
    std::vector<std::array<double, 2>> pts;
    for (std::size_t i = 3; i < w.size(); ++i) {
      const auto comma = w[i].find(',');
      if (comma == std::string::npos) throw std::runtime_error("'" + w[i] + "' is not X,Y");
      pts.push_back({number(w[i].substr(0, comma)), number(w[i].substr(comma + 1))});
    }
    app_.preview_panel().stroke(w[1], static_cast<int>(it - labels.begin()), pts);
  } else if (cmd == "undo_stroke") {
    need(1, "undo_stroke VIEW");
    if (!app_.preview_panel().strokes())
      throw std::runtime_error("no strokes are being drawn: 'strokes NODE.PARAM' first");
    if (!app_.preview_panel().undo_stroke(w[1])) throw std::runtime_error("view '" + w[1] + "' has no stroke to undo");
  } else if (cmd == "view") {
    need(1, "view NODE [MODE]");
    return view_frame(w);
  } else if (cmd == "view_save") {
    need(1, "view_save FILE.png");
    app_.view_panel().save_frame(w[1]);
  } else if (cmd == "fit") {
    app_.view().fit_request = true;
  } else if (cmd == "frames") {
    need(1, "frames N");
    if (frames_left_ < 0) frames_left_ = static_cast<int>(number(w[1]));
    return --frames_left_ < 0;
  } else if (cmd == "screenshot") {
    need(1, "screenshot FILE.png");
    // Frames first, so layout settles (ImGui sizes windows on the first);
    // the loop takes the picture after the next frame, then the script goes on.
    if (shot_requested_) {
      shot_requested_ = false;
      return true;
    }
    if (frames_left_ < 0) frames_left_ = 2;
    if (frames_left_-- > 0) return false;
    screenshot_ = w[1];
    shot_requested_ = true;
    return false;
  } else {
    return exec_canvas(l, cmd);
  }
  return true;
}

}  // namespace ibrflow::editor
