#include "ibrflow/node.h"

namespace ibrflow {

std::vector<std::string> split_path_list(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    std::size_t end = s.find(';', start);
    if (end == std::string::npos) end = s.size();
    std::string item = s.substr(start, end - start);
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
    start = end + 1;
  }
  return out;
}

std::vector<fs::path> NodeContext::path_list_param(const std::string& name) const {
  std::vector<fs::path> out;
  for (const auto& p : split_path_list(param<std::string>(name))) out.push_back(resolve_path(p));
  return out;
}

const Artifact& NodeContext::input(const std::string& port) const {
  const auto v = inputs(port);
  if (v.empty()) throw NodeError("node '" + node_id() + "': input '" + port + "' is not linked");
  return *v.front();
}

std::pair<int, int> NodeContext::item_range(int items) const {
  const ChunkRange* c = chunk();
  if (!c) return {0, items};
  if (c->items != items)
    throw NodeError("node '" + node_id() + "': chunk " + std::to_string(c->index) + " was planned over " +
                    std::to_string(c->items) + " items, but the inputs have " + std::to_string(items));
  return {c->begin, c->end};
}

namespace {
template <class V>
auto find_named(const V& v, const std::string& n) -> decltype(&v.front()) {
  for (const auto& x : v)
    if (x.name == n) return &x;
  return nullptr;
}
}  // namespace

const PortSpec* NodeType::find_input(const std::string& n) const { return find_named(inputs, n); }
const PortSpec* NodeType::find_output(const std::string& n) const { return find_named(outputs, n); }
const ParamSpec* NodeType::find_param(const std::string& n) const { return find_named(params, n); }

json NodeType::default_params() const {
  json j = json::object();
  for (const auto& p : params) j[p.name] = p.default_value;
  return j;
}

NodeTypeBuilder::NodeTypeBuilder(std::string id, int version) {
  t_.id = std::move(id);
  t_.version = version;
  t_.label = t_.id;
}

NodeTypeBuilder& NodeTypeBuilder::label(std::string s) {
  t_.label = std::move(s);
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::category(std::string s) {
  t_.category = std::move(s);
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::exclusive() {
  t_.exclusive = true;
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::timed() {
  t_.timed = true;
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::view(ViewFactory f) {
  t_.view = std::move(f);
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::chunked(Chunking c) {
  if (!c.items || !c.merge || c.block < 1)
    throw std::invalid_argument("node type '" + t_.id + "': chunked() needs items, merge and a block of 1 or more");
  t_.chunking = std::move(c);
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::resources(Resources r) {
  if (r.cpus < 1 || !(r.memory_gb > 0) || r.gpus < 0 || !(r.minutes > 0))
    throw std::invalid_argument("node type '" + t_.id + "': resources need 1+ CPUs, memory and minutes above 0");
  t_.resources = r;
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::doc(std::string s) {
  t_.doc = std::move(s);
  return *this;
}

NodeTypeBuilder& NodeTypeBuilder::input(std::string name, DataType t, std::string doc, bool req) {
  t_.inputs.push_back({std::move(name), t, req, false, std::move(doc)});
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::multi_input(std::string name, DataType t, std::string doc, bool req) {
  t_.inputs.push_back({std::move(name), t, req, true, std::move(doc)});
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::output(std::string name, DataType t, std::string doc) {
  t_.outputs.push_back({std::move(name), t, true, false, std::move(doc)});
  return *this;
}

namespace {
ParamSpec spec(std::string name, ParamKind k, json def, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.kind = k;
  s.default_value = std::move(def);
  s.doc = std::move(doc);
  return s;
}
}  // namespace

NodeTypeBuilder& NodeTypeBuilder::param_int(std::string name, long long def, std::optional<double> min,
                                            std::optional<double> max, std::string unit, std::string doc) {
  auto s = spec(std::move(name), ParamKind::Int, def, std::move(doc));
  s.min = min, s.max = max, s.unit = std::move(unit);
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_float(std::string name, double def, std::optional<double> min,
                                              std::optional<double> max, std::string unit, std::string doc) {
  auto s = spec(std::move(name), ParamKind::Float, def, std::move(doc));
  s.min = min, s.max = max, s.unit = std::move(unit);
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_bool(std::string name, bool def, std::string doc) {
  t_.params.push_back(spec(std::move(name), ParamKind::Bool, def, std::move(doc)));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_enum(std::string name, std::string def, std::vector<std::string> choices,
                                             std::string doc) {
  auto s = spec(std::move(name), ParamKind::Enum, def, std::move(doc));
  s.choices = std::move(choices);
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_string(std::string name, std::string def, std::string doc) {
  t_.params.push_back(spec(std::move(name), ParamKind::String, def, std::move(doc)));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_path(std::string name, std::string def, std::string doc, bool is_input) {
  auto s = spec(std::move(name), ParamKind::Path, def, std::move(doc));
  s.path_is_input = is_input;
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_vec(std::string name, std::vector<double> def, std::optional<double> min,
                                            std::optional<double> max, std::string unit, std::string doc) {
  const ParamKind k = def.size() == 2 ? ParamKind::Vec2 : ParamKind::Vec3;
  auto s = spec(std::move(name), k, json(def), std::move(doc));
  s.min = min, s.max = max, s.unit = std::move(unit);
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param_path_list(std::string name, std::string def, std::string doc) {
  auto s = spec(std::move(name), ParamKind::String, def, std::move(doc));
  s.path_list = true;
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::references(
    std::function<std::vector<std::filesystem::path>(const std::filesystem::path&)> f) {
  if (!t_.params.empty()) t_.params.back().references = std::move(f);
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::param(ParamSpec s) {
  t_.params.push_back(std::move(s));
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::no_invalidate() {
  if (!t_.params.empty()) t_.params.back().invalidates = false;
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::upgrade(UpgradeFn f) {
  t_.upgrade = std::move(f);
  return *this;
}
NodeTypeBuilder& NodeTypeBuilder::run(RunFn f) {
  t_.run = std::move(f);
  return *this;
}
NodeType NodeTypeBuilder::build() { return std::move(t_); }

}  // namespace ibrflow
