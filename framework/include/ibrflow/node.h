// The node API: what a node type declares and what its run() receives.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data_types.h"
#include "ibrflow/params.h"
#include "ibrflow/view.h"

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace spdlog {
class logger;
}

namespace ibrflow {

namespace fs = std::filesystem;

struct PortSpec {
  std::string name;
  DataType type = DataType::Value;
  bool required = true;  // inputs only
  bool multi = false;    // inputs only: accepts several links, in link order
  std::string doc;
};

// Thrown by NodeContext::check_cancel(); the executor treats it as a clean stop.
struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("cancelled") {}
};

// Thrown for bad input the user can fix; the message names what is wrong.
struct NodeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class CancelToken {
 public:
  void cancel() noexcept { flag_.store(true, std::memory_order_relaxed); }
  bool cancelled() const noexcept { return flag_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> flag_{false};
};

// One chunk of a node that is parallel over items (views): items [begin,
// end) of `items`, chunk `index` of `count`.
struct ChunkRange {
  int index = 0, count = 1;
  int begin = 0, end = 0;
  int items = 0;
};

class NodeContext {
 public:
  virtual ~NodeContext() = default;

  // The chunk this run computes, or null when it computes every item (a
  // node that is not chunked, or a run that does not split it).
  virtual const ChunkRange* chunk() const { return nullptr; }
  // Items [first, second) of `items` this run computes: its chunk's, or all.
  std::pair<int, int> item_range(int items) const;

  virtual const std::string& node_id() const = 0;

  // Inputs: one artifact per link (empty for an unlinked optional input).
  virtual std::vector<const Artifact*> inputs(const std::string& port) const = 0;
  // The single artifact of a non-multi input; throws NodeError if unlinked.
  const Artifact& input(const std::string& port) const;
  bool has_input(const std::string& port) const { return !inputs(port).empty(); }

  // The writer of an output port; every declared output must be written.
  virtual ArtifactWriter& output(const std::string& port) = 0;

  // Parameter values, already checked against their specs (defaults filled in).
  virtual const json& params() const = 0;
  template <class T>
  T param(const std::string& name) const {
    return params().at(name).get<T>();
  }
  // A path param resolved against the graph file's folder.
  virtual fs::path path_param(const std::string& name) const = 0;
  // A path as path params resolve it: relative to the graph file's folder.
  virtual fs::path resolve_path(const std::string& path) const = 0;
  // The files of a path-list param, resolved.
  std::vector<fs::path> path_list_param(const std::string& name) const;

  // fraction in [0,1]; cheap enough to call per item.
  virtual void progress(double fraction, const std::string& message = {}) = 0;
  virtual bool cancelled() const = 0;
  void check_cancel() const {
    if (cancelled()) throw Cancelled();
  }
  virtual spdlog::logger& log() = 0;
  // A private folder removed after the run; also the place for temp files.
  virtual const fs::path& scratch() const = 0;
  // A fact about what the node ran on (its GL renderer, a device) for the
  // producer record of its outputs (ibrflow/provenance.h). The framework's own
  // fields (host, run_id, ...) cannot be overridden: std::invalid_argument.
  virtual void record(const std::string& key, json value) = 0;
};

// "a.obj; b.obj" -> {"a.obj", "b.obj"} (blank items dropped).
std::vector<std::string> split_path_list(const std::string& s);

using RunFn = std::function<void(NodeContext&)>;
using InputMap = std::map<std::string, std::vector<const Artifact*>>;  // port -> artifacts, link order

// A node parallel over items (Meshroom's parallelization / blockSize): its
// run() computes the items of NodeContext::chunk(), each chunk is a cache
// entry of its own, and merge() joins them, in chunk order, into the node's
// outputs, which must equal those of one run over every item.
struct Chunking {
  // How many, from the node's inputs and its params (resolved: defaults and
  // graph inputs filled in), e.g. a generator's views.
  std::function<int(const InputMap&, const json& params)> items;
  int block = 8;  // items per chunk unless a run says otherwise
  std::function<void(NodeContext&, const std::vector<std::map<std::string, Artifact>>&)> merge;
  std::string doc;  // what the items are ("training views")
  // The input whose producer, a chunked node, has these same items one for
  // one (planes over 'superpixels': SLIC's views). A submission then plans
  // this node's chunks in the round of that producer's, rather than in a
  // round of its own once the producer has run.
  std::string same_items_as = {};
};

// What one job of the node needs on a cluster (ibrflow submit); a run on
// one machine ignores it.
struct Resources {
  int cpus = 2;
  double memory_gb = 4;
  int gpus = 0;
  double minutes = 60;  // wall-time limit of one job (one chunk)
};
// Rewrites params saved by an older type version in place.
using UpgradeFn = std::function<void(json& params, int from_version)>;

struct NodeType {
  std::string id;   // stable, dotted: "ibr.segment.slic"
  int version = 1;  // bump when results change: it is part of the cache key
  std::string label;
  std::string category;
  std::string doc;
  std::vector<PortSpec> inputs;
  std::vector<PortSpec> outputs;
  std::vector<ParamSpec> params;
  RunFn run;
  UpgradeFn upgrade;
  // Runs with no other node of the run at once: nodes that time themselves
  // (benchmarks), so their figures do not depend on what ran beside them
  // and their own parallel loops get every core.
  bool exclusive = false;
  // Its outputs hold time measurements (frame times): they compare only with
  // measurements of the same run, so `--retime` runs it again when its cache
  // entry was made by another run (ibrflow/provenance.h).
  bool timed = false;
  // An interactive view of the node's results (ibrflow/view.h); empty: none.
  ViewFactory view;
  std::optional<Chunking> chunking;  // none: one run computes every item
  Resources resources;
  std::string plugin;  // filled in by the registry

  const PortSpec* find_input(const std::string& n) const;
  const PortSpec* find_output(const std::string& n) const;
  const ParamSpec* find_param(const std::string& n) const;
  json default_params() const;
};

// Fluent declaration, so a node's descriptor reads as a table.
class NodeTypeBuilder {
 public:
  NodeTypeBuilder(std::string id, int version);
  NodeTypeBuilder& label(std::string s);
  NodeTypeBuilder& category(std::string s);
  NodeTypeBuilder& doc(std::string s);
  NodeTypeBuilder& input(std::string name, DataType t, std::string doc, bool required = true);
  NodeTypeBuilder& multi_input(std::string name, DataType t, std::string doc, bool required = true);
  NodeTypeBuilder& output(std::string name, DataType t, std::string doc);
  NodeTypeBuilder& param_int(std::string name, long long def, std::optional<double> min, std::optional<double> max,
                             std::string unit, std::string doc);
  NodeTypeBuilder& param_float(std::string name, double def, std::optional<double> min, std::optional<double> max,
                               std::string unit, std::string doc);
  NodeTypeBuilder& param_bool(std::string name, bool def, std::string doc);
  NodeTypeBuilder& param_enum(std::string name, std::string def, std::vector<std::string> choices, std::string doc);
  NodeTypeBuilder& param_string(std::string name, std::string def, std::string doc);
  NodeTypeBuilder& param_path(std::string name, std::string def, std::string doc, bool is_input = true);
  NodeTypeBuilder& param_vec(std::string name, std::vector<double> def, std::optional<double> min,
                             std::optional<double> max, std::string unit, std::string doc);
  // ';'-separated input files; each file's content is part of the cache key.
  NodeTypeBuilder& param_path_list(std::string name, std::string def, std::string doc);
  // Marks the last param as not affecting results (left out of the cache key).
  NodeTypeBuilder& no_invalidate();
  // A param declared elsewhere (a ParamTable binding it to an options struct).
  NodeTypeBuilder& param(ParamSpec s);
  // Every param of a table (ibrflow/param_table.h), in its order.
  template <class Table>
  NodeTypeBuilder& params(const Table& table) {
    for (const ParamSpec& s : table.specs()) param(s);
    return *this;
  }
  // The last (path or path-list) param's files name other files (materials,
  // textures) that `f` lists; their content is part of the cache key.
  NodeTypeBuilder& references(std::function<std::vector<std::filesystem::path>(const std::filesystem::path&)> f);
  NodeTypeBuilder& upgrade(UpgradeFn f);
  NodeTypeBuilder& exclusive();
  NodeTypeBuilder& timed();
  NodeTypeBuilder& view(ViewFactory f);
  NodeTypeBuilder& chunked(Chunking c);
  NodeTypeBuilder& resources(Resources r);
  NodeTypeBuilder& run(RunFn f);
  NodeType build();

 private:
  NodeType t_;
};

}  // namespace ibrflow
