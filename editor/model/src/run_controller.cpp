#include "ibrflow/editor/run_controller.h"

#include "ibrflow/validate.h"

namespace ibrflow::editor {

std::string_view to_string(ViewState s) {
  switch (s) {
    case ViewState::Stale:
      return "stale";
    case ViewState::Cached:
      return "cached";
    case ViewState::Running:
      return "running";
    case ViewState::Done:
      return "done";
    case ViewState::Failed:
      return "failed";
    case ViewState::Skipped:
      return "skipped";
    case ViewState::Cancelled:
      return "cancelled";
  }
  return "?";
}

namespace {

ViewState view_of(NodeState s) {
  switch (s) {
    case NodeState::Pending:
      return ViewState::Stale;
    case NodeState::Cached:
      return ViewState::Cached;
    case NodeState::Running:
      return ViewState::Running;
    case NodeState::Done:
      return ViewState::Done;
    case NodeState::Failed:
      return ViewState::Failed;
    case NodeState::Skipped:
      return ViewState::Skipped;
    case NodeState::Cancelled:
      return ViewState::Cancelled;
  }
  return ViewState::Stale;
}

}  // namespace

RunController::RunController(const Registry& reg, fs::path cache_dir, int jobs)
    : reg_(reg), cache_(std::move(cache_dir)), jobs_(jobs) {
  thread_ = std::thread([this] { worker(); });
}

RunController::~RunController() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
    if (token_) token_->cancel();
  }
  cv_.notify_all();
  thread_.join();
}

bool RunController::start(const Graph& g, std::vector<std::string> targets, std::string* why, bool retime) {
  std::lock_guard lk(mu_);
  // A probe being worked on only delays the run: jobs go in the order asked.
  if (running_ || pending_run_) {
    if (why) *why = "a run is in progress; cancel it first";
    return false;
  }
  pending_run_ = Job{true, g, std::move(targets), ++asked_, retime};
  token_ = std::make_unique<CancelToken>();
  last_error_.clear();
  ++generation_;
  cv_.notify_all();
  return true;
}

void RunController::cancel() {
  std::lock_guard lk(mu_);
  if (token_) token_->cancel();
}

bool RunController::busy() const {
  std::lock_guard lk(mu_);
  return working_ || pending_run_.has_value() || pending_refresh_.has_value();
}

bool RunController::wait(std::chrono::milliseconds timeout) {
  std::unique_lock lk(mu_);
  return idle_cv_.wait_for(lk, timeout, [this] { return !working_ && !pending_run_ && !pending_refresh_; });
}

void RunController::refresh(const Graph& g) {
  std::lock_guard lk(mu_);
  pending_refresh_ = Job{false, g, {}, ++asked_};
  cv_.notify_all();
}

std::map<std::string, NodeRunState> RunController::states() const {
  std::lock_guard lk(mu_);
  return states_;
}

std::string RunController::last_error() const {
  std::lock_guard lk(mu_);
  return last_error_;
}

std::uint64_t RunController::generation() const {
  std::lock_guard lk(mu_);
  return generation_;
}

void RunController::worker() {
  std::unique_lock lk(mu_);
  for (;;) {
    cv_.wait(lk, [this] { return stop_ || pending_run_ || pending_refresh_; });
    if (stop_) return;
    // Jobs go in the order they were asked for: a probe of an older graph
    // that ran after a run would relabel the run's results stale.
    const bool run = pending_run_ && (!pending_refresh_ || pending_run_->order < pending_refresh_->order);
    Job job = run ? std::move(*pending_run_) : std::move(*pending_refresh_);
    if (job.run)
      pending_run_.reset();
    else
      pending_refresh_.reset();
    working_ = true;
    running_ = job.run;
    lk.unlock();
    try {
      if (job.run)
        do_run(job);
      else
        do_refresh(job);
    } catch (const std::exception& e) {
      std::lock_guard g(mu_);
      last_error_ = e.what();
      ++generation_;
    }
    lk.lock();
    working_ = running_ = false;
    if (!pending_run_ && !pending_refresh_) idle_cv_.notify_all();
  }
}

void RunController::set(const std::string& id, NodeRunState v) {
  std::lock_guard lk(mu_);
  states_[id] = std::move(v);
  ++generation_;
}

void RunController::on_event(const RunEvent& e) {
  const NodeStats& s = *e.stats;
  std::lock_guard lk(mu_);
  NodeRunState& v = states_[s.node];
  v.key = s.key;
  switch (e.kind) {
    case RunEvent::Kind::Started:
      v = NodeRunState{ViewState::Running, 0, "", 0, s.key, {}};
      break;
    case RunEvent::Kind::Progress:
      v.state = ViewState::Running;
      v.progress = e.fraction;
      v.message = e.message;
      break;
    case RunEvent::Kind::Finished:
      v.state = view_of(s.state);
      v.progress = 1;
      v.message = s.error;
      v.wall_s = s.wall_s;
      v.outputs = s.outputs;
      break;
  }
  ++generation_;
}

void RunController::do_run(const Job& j) {
  CancelToken* token;
  {
    std::lock_guard lk(mu_);
    token = token_.get();
  }
  RunOptions o;
  o.targets = j.targets;
  o.jobs = jobs_;
  o.cancel = token;
  o.retime = j.retime;
  Executor ex(reg_, cache_);
  try {
    const RunResult r = ex.run(j.graph, o, [this](const RunEvent& e) { on_event(e); });
    // The run skips the ancestors of cached nodes (it does not need them),
    // so they get no event; they are in the cache all the same, and their
    // results must stay reachable (preview, a node's view of its inputs).
    std::map<std::string, std::string> keys;
    for (const auto& n : j.graph.nodes) {
      if (r.find(n.id)) continue;
      if (keys.empty()) keys = ex.keys(j.graph);
      const auto k = keys.find(n.id);
      if (k == keys.end()) continue;
      if (auto hit = cache_.lookup(n.type, k->second)) {
        NodeRunState v;
        v.state = ViewState::Cached;
        v.key = k->second;
        for (const auto& [port, a] : *hit) v.outputs[port] = a.dir();
        set(n.id, std::move(v));
      }
    }
  } catch (const std::exception& e) {
    // Invalid graph or locked cache: nothing ran.
    std::lock_guard lk(mu_);
    last_error_ = e.what();
    ++generation_;
  }
}

void RunController::do_refresh(const Job& j) {
  Graph g = j.graph;
  std::map<std::string, std::string> keys;
  if (validate_graph(g, reg_).ok()) {
    try {
      keys = Executor(reg_, cache_).keys(g);
    } catch (const std::exception&) {
      keys.clear();  // e.g. an input file that cannot be read: everything is stale
    }
  }
  const auto old = states();
  std::map<std::string, NodeRunState> fresh;
  for (const auto& n : g.nodes) {
    auto k = keys.find(n.id);
    if (k == keys.end()) {
      fresh[n.id] = NodeRunState{};
      continue;
    }
    if (auto o = old.find(n.id); o != old.end() && o->second.key == k->second &&
                                 (o->second.state == ViewState::Done || o->second.state == ViewState::Cached ||
                                  o->second.state == ViewState::Failed)) {
      fresh[n.id] = o->second;
      continue;
    }
    NodeRunState v;
    v.key = k->second;
    if (auto hit = cache_.lookup(n.type, k->second)) {
      v.state = ViewState::Cached;
      for (const auto& [port, a] : *hit) v.outputs[port] = a.dir();
    }
    fresh[n.id] = std::move(v);
  }
  std::lock_guard lk(mu_);
  // A run started meanwhile owns the states now.
  if (pending_run_) return;
  states_ = std::move(fresh);
  ++generation_;
}

std::map<std::string, fs::path> linked_input_artifacts(const Graph& g,
                                                       const std::map<std::string, NodeRunState>& states,
                                                       const std::string& node) {
  if (!g.find_node(node)) throw std::runtime_error("no node '" + node + "' in the graph");
  std::map<std::string, fs::path> out;
  for (const auto& l : g.links) {
    if (l.to.node != node || out.count(l.to.port)) continue;
    const fs::path* dir = nullptr;
    if (const auto s = states.find(l.from.node); s != states.end())
      if (const auto o = s->second.outputs.find(l.from.port); o != s->second.outputs.end()) dir = &o->second;
    if (!dir)
      throw std::runtime_error("node '" + node + "': input '" + l.to.port + "' (from '" + l.from.node + "." +
                               l.from.port + "') has no result yet: run the graph first");
    out[l.to.port] = *dir;
  }
  return out;
}

}  // namespace ibrflow::editor
