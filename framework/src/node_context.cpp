#include "node_context.h"

#include "ibrflow/provenance.h"
#include "ibrflow/validate.h"
#include "run_stats.h"

#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <mutex>

namespace ibrflow {
namespace {

// Passes a node's warnings and errors on to the console logger; the full log
// stays in the entry's log.txt.
class ConsoleWarnings final : public spdlog::sinks::base_sink<std::mutex> {
 protected:
  void sink_it_(const spdlog::details::log_msg& m) override {
    if (m.level < spdlog::level::warn) return;
    spdlog::default_logger_raw()->log(m.level, "[{}] {}", fmt::string_view(m.logger_name.data(), m.logger_name.size()),
                                      fmt::string_view(m.payload.data(), m.payload.size()));
  }
  void flush_() override {}
};

class Context final : public NodeContext {
 public:
  Context(const Graph& g, const GraphNode& n, const NodeType& t, json params, fs::path staging,
          const std::map<std::string, std::vector<const Artifact*>>& inputs, const CancelToken& cancel,
          const std::function<void(double, const std::string&)>& prog, const ChunkRange* chunk)
      : chunk_(chunk),
        g_(g),
        n_(n),
        t_(t),
        params_(std::move(params)),
        inputs_(inputs),
        cancel_(cancel),
        prog_(prog),
        scratch_(staging / "scratch") {
    fs::create_directories(scratch_);
    for (const auto& p : t.outputs) writers_.emplace(p.name, ArtifactWriter(staging / "outputs" / p.name, p.type));
    auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>((staging / "log.txt").string());
    std::vector<spdlog::sink_ptr> sinks{file, std::make_shared<ConsoleWarnings>()};
    log_ = std::make_shared<spdlog::logger>(n.id, sinks.begin(), sinks.end());
    log_->set_level(spdlog::level::debug);
  }

  const std::string& node_id() const override { return n_.id; }
  const ChunkRange* chunk() const override { return chunk_; }
  std::vector<const Artifact*> inputs(const std::string& port) const override {
    if (!t_.find_input(port)) throw NodeError("node '" + n_.id + "' (" + t_.id + ") has no input '" + port + "'");
    auto it = inputs_.find(port);
    return it == inputs_.end() ? std::vector<const Artifact*>{} : it->second;
  }
  ArtifactWriter& output(const std::string& port) override {
    auto it = writers_.find(port);
    if (it == writers_.end()) throw NodeError("node '" + n_.id + "' (" + t_.id + ") has no output '" + port + "'");
    return it->second;
  }
  const json& params() const override { return params_; }
  fs::path path_param(const std::string& name) const override {
    return resolve_path(params_.at(name).get<std::string>());
  }
  fs::path resolve_path(const std::string& v) const override {
    if (v.empty()) return {};
    const fs::path p(v);
    return p.is_absolute() ? p : g_.base_dir / p;
  }
  void progress(double f, const std::string& m) override {
    // Throttled: nodes may report per item without flooding the terminal.
    const auto now = std::chrono::steady_clock::now();
    if (f < 1.0 && now - last_progress_ < std::chrono::milliseconds(100)) return;
    last_progress_ = now;
    if (prog_) prog_(std::clamp(f, 0.0, 1.0), m);
  }
  bool cancelled() const override { return cancel_.cancelled(); }
  spdlog::logger& log() override { return *log_; }
  const fs::path& scratch() const override { return scratch_; }
  void record(const std::string& key, json value) override {
    if (key.empty()) throw std::invalid_argument("node '" + n_.id + "' (" + t_.id + ") recorded an empty key");
    recorded_[key] = std::move(value);
  }
  const json& recorded() const { return recorded_; }

  std::map<std::string, ArtifactWriter>& writers() { return writers_; }
  void close_log() { log_->flush(); }

 private:
  const ChunkRange* chunk_;
  const Graph& g_;
  const GraphNode& n_;
  const NodeType& t_;
  json params_;
  const std::map<std::string, std::vector<const Artifact*>>& inputs_;
  const CancelToken& cancel_;
  const std::function<void(double, const std::string&)>& prog_;
  fs::path scratch_;
  std::map<std::string, ArtifactWriter> writers_;
  std::shared_ptr<spdlog::logger> log_;
  std::chrono::steady_clock::time_point last_progress_{};
  json recorded_ = json::object();
};

// The timed nodes upstream (from the inputs' records) and this one if timed,
// each once: a report downstream knows where its frame times were measured
// even when everything between came from the cache.
json timing_sources_of(const GraphNode& n, const NodeType& t, const RunInfo& run,
                       const std::map<std::string, std::vector<const Artifact*>>& inputs, const json& producer) {
  std::vector<TimingSource> all;
  for (const auto& [port, artifacts] : inputs)
    for (const Artifact* a : artifacts)
      if (a->meta().contains("producer"))
        for (auto& s : timing_sources(a->meta()["producer"]))
          if (std::find(all.begin(), all.end(), s) == all.end()) all.push_back(std::move(s));
  if (t.timed) {
    const json& gl = producer["gl_renderer"];
    all.push_back({n.id, run.run_id, this_machine().host, gl.is_string() ? gl.get<std::string>() : std::string()});
  }
  json out = json::array();
  for (const auto& s : all) out.push_back(s.to_json());
  return out;
}

}  // namespace

NodeRun run_node(const Graph& g, const GraphNode& n, const NodeType& t, const std::string& key, const Cache& cache,
                 const RunInfo& run, const std::map<std::string, std::vector<const Artifact*>>& inputs,
                 const CancelToken& cancel, const std::function<void(double, const std::string&)>& on_progress,
                 bool replace, const NodeRunSpec& spec) {
  NodeRun r;
  const std::string entry_type = spec.entry_type.empty() ? t.id : spec.entry_type;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_seconds();
  const double m0 = peak_rss_mb();
  const fs::path staging = cache.make_staging(entry_type, key);
  const std::string where =
      "graph '" + g.id + "', node '" + n.id + "' (" + t.id + ")" +
      (spec.chunk ? ", chunk " + std::to_string(spec.chunk->index) + " of " + std::to_string(spec.chunk->count)
                  : std::string()) +
      ": ";
  try {
    Context ctx(g, n, t, resolve_params(g, n, t), staging, inputs, cancel, on_progress, spec.chunk);
    (spec.body ? *spec.body : t.run)(ctx);
    ctx.check_cancel();
    // Every output says what made it and at what cost, so reports downstream
    // (benchmarks) can attribute time without the run report.
    json producer = {{"node", n.id},
                     {"type", t.id},
                     {"version", t.version},
                     {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()},
                     {"cpu_s", thread_cpu_seconds() - c0},
                     {"peak_rss_mb", peak_rss_mb()},
                     {"host", this_machine().host},
                     {"cpu_model", this_machine().cpu_model},
                     {"run_id", run.run_id},
                     {"run_started", run.started},
                     {"timed", t.timed},
                     {"gl_renderer", nullptr}};
    // What the node recorded fills the record's open fields (null:
    // gl_renderer) and adds its own; the framework's fields stay its own.
    for (const auto& [k, v] : ctx.recorded().items()) {
      if (producer.contains(k) && !producer[k].is_null())
        throw std::invalid_argument("cannot record '" + k +
                                    "' in the producer record: the framework writes that field");
      producer[k] = v;
    }
    producer["timing_sources"] = timing_sources_of(n, t, run, inputs, producer);
    if (spec.chunk)
      producer["chunk"] = {{"index", spec.chunk->index},
                           {"count", spec.chunk->count},
                           {"begin", spec.chunk->begin},
                           {"end", spec.chunk->end},
                           {"items", spec.chunk->items}};
    if (!spec.chunks.is_null()) {
      producer["wall_s"] = producer["wall_s"].get<double>() + spec.extra_wall_s;
      producer["cpu_s"] = producer["cpu_s"].get<double>() + spec.extra_cpu_s;
      producer["chunks"] = spec.chunks;
    }
    for (auto& [port, w] : ctx.writers())
      if (!w.finished()) {
        w.meta()["producer"] = producer;
        w.finish();
      }
    ctx.close_log();
    fs::remove_all(staging / "scratch");
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.cpu_s = thread_cpu_seconds() - c0;
    r.peak_rss_mb = peak_rss_mb();
    r.rss_growth_mb = r.peak_rss_mb - m0;
    json info = spec.entry_info;
    info["node"] = n.id;
    info["stats"] = {{"wall_s", r.wall_s}, {"cpu_s", r.cpu_s}, {"peak_rss_mb", r.peak_rss_mb}};
    std::map<std::string, std::map<std::string, std::string>> hashed;
    for (auto& [port, w] : ctx.writers()) hashed[port] = w.hashed_stamps();
    r.outputs = cache.commit(staging, entry_type, key, info, replace, hashed);
    r.state = NodeState::Done;
  } catch (const Cancelled&) {
    r.state = NodeState::Cancelled;
    r.error = where + "cancelled";
  } catch (const std::exception& e) {
    r.state = NodeState::Failed;
    r.error = where + e.what();
  } catch (...) {
    r.state = NodeState::Failed;
    r.error = where + "unknown exception";
  }
  if (r.state != NodeState::Done) {
    std::error_code ec;
    fs::remove_all(staging, ec);  // nothing half-written ever becomes an entry
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.cpu_s = thread_cpu_seconds() - c0;
    r.peak_rss_mb = peak_rss_mb();
    r.rss_growth_mb = r.peak_rss_mb - m0;
  }
  return r;
}

}  // namespace ibrflow
