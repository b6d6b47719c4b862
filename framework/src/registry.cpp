#include "ibrflow/registry.h"

#include "elf_check.h"
#include "plugin_index.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/plugin.h"

#include <dlfcn.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <set>
#include <sstream>
#include <stdexcept>

namespace ibrflow {
namespace {

std::string check_descriptor(const NodeType& t) {
  if (t.id.empty()) return "node type with an empty id";
  for (char c : t.id)
    if (!(std::islower(static_cast<unsigned char>(c)) || std::isdigit(static_cast<unsigned char>(c)) || c == '.' ||
          c == '_' || c == '-'))
      return "node type id '" + t.id + "' may hold only a-z, 0-9, '.', '_' and '-'";
  if (t.version < 1) return "node type '" + t.id + "' has version < 1";
  if (!t.run) return "node type '" + t.id + "' has no run function";
  std::set<std::string> names;
  for (const auto* list : {&t.inputs, &t.outputs})
    for (const auto& p : *list)
      if (p.name.empty() || !names.insert((list == &t.inputs ? "in:" : "out:") + p.name).second)
        return "node type '" + t.id + "' has an empty or duplicate port '" + p.name + "'";
  names.clear();
  for (const auto& p : t.params) {
    if (p.name.empty() || !names.insert(p.name).second)
      return "node type '" + t.id + "' has an empty or duplicate param '" + p.name + "'";
    if (auto e = check_param(p, p.default_value)) return "node type '" + t.id + "': default of " + *e;
  }
  for (const auto& p : t.params)
    if (!p.enabled_if_param.empty() && !t.find_param(p.enabled_if_param))
      return "node type '" + t.id + "': param '" + p.name + "' is enabled_if unknown param '" + p.enabled_if_param +
             "'";
  for (const auto& p : t.params) {
    if (p.strokes_over.empty()) continue;
    const bool input =
        std::any_of(t.inputs.begin(), t.inputs.end(), [&](const auto& i) { return i.name == p.strokes_over; });
    if (p.kind != ParamKind::Path || !input || p.stroke_labels.empty())
      return "node type '" + t.id + "': param '" + p.name + "' draws strokes over '" + p.strokes_over +
             "', which must be an input, the param a path and its labels named";
  }
  if (t.chunking && !t.chunking->same_items_as.empty() &&
      std::none_of(t.inputs.begin(), t.inputs.end(),
                   [&](const auto& i) { return i.name == t.chunking->same_items_as; }))
    return "node type '" + t.id + "': chunked with the items of '" + t.chunking->same_items_as +
           "', which is not an input";
  return {};
}

}  // namespace

void Registry::add(NodeType t, const std::string& plugin) {
  if (auto e = check_descriptor(t); !e.empty()) throw std::runtime_error(e);
  if (auto it = types_.find(t.id); it != types_.end())
    throw std::runtime_error("duplicate node type '" + t.id + "': registered by plugin '" + it->second.plugin +
                             "' and again by '" + plugin + "'");
  t.plugin = plugin;
  std::string id = t.id;
  types_.emplace(std::move(id), std::move(t));
}

void Registry::add_command(CommandSpec c, const std::string& plugin) {
  if (c.name.empty() || !c.run) throw std::runtime_error("command without a name or run function");
  if (auto it = commands_.find(c.name); it != commands_.end())
    throw std::runtime_error("duplicate command '" + c.name + "': registered by plugin '" + it->second.plugin +
                             "' and again by '" + plugin + "'");
  c.plugin = plugin;
  std::string name = c.name;
  commands_.emplace(std::move(name), std::move(c));
}

const CommandSpec* Registry::find_command(const std::string& name) const {
  auto it = commands_.find(name);
  return it == commands_.end() ? nullptr : &it->second;
}

std::vector<const CommandSpec*> Registry::commands() const {
  std::vector<const CommandSpec*> v;
  for (const auto& [n, c] : commands_) v.push_back(&c);
  return v;
}

const NodeType* Registry::find(const std::string& id) const {
  auto it = types_.find(id);
  return it == types_.end() ? nullptr : &it->second;
}

std::vector<const NodeType*> Registry::types() const {
  std::vector<const NodeType*> v;
  for (const auto& [id, t] : types_) v.push_back(&t);
  return v;
}

const PluginStatus& Registry::load_plugin(const std::filesystem::path& file) {
  PluginStatus st;
  st.file = file;
  st.name = file.stem().string();
  auto fail = [&](std::string why) -> const PluginStatus& {
    st.state = PluginState::LoadError;
    st.error = std::move(why);
    plugins_.push_back(std::move(st));
    return plugins_.back();
  };
  // A folder, FIFO or link loop named like a plugin is reported, never opened.
  if (const std::string why = regular_file_problem(file); !why.empty()) return fail("not loaded: it " + why);
  // dlopen trusts the file: a truncated one kills the process with SIGBUS.
  if (const std::string why = detail::elf_problem(file); !why.empty()) return fail(why);
  void* h = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    const char* e = ::dlerror();
    return fail(std::string("dlopen failed: ") + (e ? e : "unknown error"));
  }
  auto entry = reinterpret_cast<IbrflowPluginEntry>(::dlsym(h, IBRFLOW_PLUGIN_ENTRY_NAME));
  if (!entry) {
    ::dlclose(h);
    return fail("no entry point '" IBRFLOW_PLUGIN_ENTRY_NAME "' (not an ibrflow plugin?)");
  }
  const IbrflowPluginInfo* info = entry();
  if (!info) {
    ::dlclose(h);
    return fail("entry point returned no plugin info");
  }
  if (const std::uint32_t abi = info->abi; abi != IBRFLOW_PLUGIN_ABI) {
    ::dlclose(h);  // info lives in the plugin: read nothing from it after this
    return fail("plugin ABI " + std::to_string(abi) + " does not match the runtime's ABI " +
                std::to_string(IBRFLOW_PLUGIN_ABI) + "; rebuild the plugin");
  }
  if (info->name && *info->name) st.name = info->name;
  for (const auto& p : plugins_)
    if (p.state == PluginState::Loaded && p.name == st.name) {
      ::dlclose(h);
      return fail("a plugin named '" + st.name + "' is already loaded from '" + p.file.string() + "'");
    }
  // Register into a scratch registry first, so a plugin that fails half-way
  // (e.g. a duplicate id) adds nothing.
  Registry staged;
  const char* err = info->register_types(&staged);
  if (err) {
    // Handles stay open: the error string lives in the plugin.
    handles_.push_back(h);
    return fail(std::string("registration failed: ") + err);
  }
  for (auto& [id, t] : staged.types_)
    if (auto it = types_.find(id); it != types_.end()) {
      handles_.push_back(h);
      return fail("duplicate node type '" + id + "': already registered by plugin '" + it->second.plugin + "'");
    }
  for (auto& [name, c] : staged.commands_)
    if (auto it = commands_.find(name); it != commands_.end()) {
      handles_.push_back(h);
      return fail("duplicate command '" + name + "': already registered by plugin '" + it->second.plugin + "'");
    }
  for (auto& [id, t] : staged.types_) {
    st.node_types.push_back(id);
    t.plugin = st.name;
    types_.emplace(id, std::move(t));
  }
  for (auto& [name, c] : staged.commands_) {
    c.plugin = st.name;
    commands_.emplace(name, std::move(c));
  }
  handles_.push_back(h);
  plugins_.push_back(std::move(st));
  return plugins_.back();
}

std::vector<std::filesystem::path> Registry::plugin_files(const std::vector<std::filesystem::path>& dirs,
                                                          bool use_env) {
  namespace fs = std::filesystem;
  std::vector<fs::path> all = dirs;
  if (use_env)
    if (const char* env = std::getenv("IBRFLOW_PLUGIN_PATH")) {
      std::stringstream ss(env);
      std::string d;
      while (std::getline(ss, d, ':'))
        if (!d.empty()) all.emplace_back(d);
    }
  std::vector<fs::path> files;
  for (const auto& d : all) {
    std::error_code canon_ec;
    fs::path dir = fs::weakly_canonical(d, canon_ec);
    if (canon_ec) dir = fs::absolute(d);  // unreadable folders are reported, not fatal
    if (std::find(searched_.begin(), searched_.end(), dir) != searched_.end()) continue;
    searched_.push_back(dir);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> in_dir;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().extension() == ".so") in_dir.push_back(it->path());
    std::sort(in_dir.begin(), in_dir.end());
    files.insert(files.end(), in_dir.begin(), in_dir.end());
  }
  return files;
}

void Registry::load_plugins(const std::vector<std::filesystem::path>& dirs, bool use_env) {
  // Every *.so gets a status, whatever it is: one bad entry stops nothing else.
  for (const auto& f : plugin_files(dirs, use_env)) load_plugin(f);
}

bool Registry::provides_all(const PluginNeeds& needs) const {
  return std::all_of(needs.types.begin(), needs.types.end(), [&](const auto& t) { return types_.count(t); }) &&
         std::all_of(needs.commands.begin(), needs.commands.end(), [&](const auto& c) { return commands_.count(c); });
}

void Registry::load_plugins_for(const PluginNeeds& needs, const std::vector<std::filesystem::path>& dirs,
                                const std::filesystem::path& index_file, bool use_env) {
  if (index_file.empty()) return load_plugins(dirs, use_env);
  detail::PluginIndex index(index_file);
  auto wanted = [&](const detail::IndexedPlugin& p) {
    return std::any_of(p.types.begin(), p.types.end(), [&](const auto& t) { return needs.types.count(t); }) ||
           std::any_of(p.commands.begin(), p.commands.end(), [&](const auto& c) { return needs.commands.count(c); });
  };
  auto open = [&](const std::filesystem::path& f) {
    const PluginStatus& st = load_plugin(f);
    if (st.state != PluginState::Loaded) return;  // never indexed: opened, and reported, every time
    detail::IndexedPlugin p{st.name, st.node_types, {}};
    for (const auto& [name, c] : commands_)
      if (c.plugin == st.name) p.commands.push_back(name);
    index.record(f, std::move(p));
  };
  for (const auto& f : plugin_files(dirs, use_env)) {
    const detail::IndexedPlugin* known = index.find(f);
    if (!known || wanted(*known)) {
      open(f);
      continue;
    }
    PluginStatus st;
    st.name = known->name;
    st.file = f;
    st.state = PluginState::NotOpened;
    st.node_types = known->types;
    plugins_.push_back(std::move(st));
  }
  if (!provides_all(needs)) {
    std::vector<std::filesystem::path> rest;
    for (auto it = plugins_.begin(); it != plugins_.end();)
      if (it->state == PluginState::NotOpened) {
        rest.push_back(it->file);
        it = plugins_.erase(it);
      } else {
        ++it;
      }
    for (const auto& f : rest) open(f);
  }
  index.save();
}

std::string Registry::describe_sources() const {
  std::string s = "loaded plugins: ";
  if (plugins_.empty()) s += "(none)";
  for (std::size_t i = 0; i < plugins_.size(); ++i) {
    const auto& p = plugins_[i];
    s += (i ? ", " : "") + p.name;
    if (p.state == PluginState::LoadError) s += " (load error: " + p.error + ")";
    if (p.state == PluginState::NotOpened) s += " (not opened: not needed)";
  }
  s += "; searched folders: ";
  if (searched_.empty()) s += "(none)";
  for (std::size_t i = 0; i < searched_.size(); ++i) s += (i ? ", " : "") + searched_[i].string();
  return s;
}

std::vector<std::filesystem::path> default_plugin_dirs() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path bin = exe.parent_path();
  // Build tree: <build>/bin/ibrflow + <build>/lib/ibrflow/plugins;
  // install tree: <prefix>/bin + <prefix>/lib/ibrflow/plugins.
  return {bin / ".." / "lib" / "ibrflow" / "plugins"};
}

std::filesystem::path default_plugin_index() {
  namespace fs = std::filesystem;
  if (const char* e = std::getenv("IBRFLOW_PLUGIN_INDEX")) return std::string(e) == "off" ? fs::path() : fs::path(e);
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && fs::path(x).is_absolute())
    return fs::path(x) / "ibrflow-plugins.json";
  if (const char* h = std::getenv("HOME"); h && *h) return fs::path(h) / ".cache" / "ibrflow-plugins.json";
  return {};
}

}  // namespace ibrflow
