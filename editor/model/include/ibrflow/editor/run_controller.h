// Runs graphs in the background with the CLI's executor and cache, and keeps
// what the canvas shows for each node: stale, cached, running with progress,
// done with its time, failed with its message. The UI thread only reads
// snapshots, so it never waits for a node.
#pragma once

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"
#include "ibrflow/graph.h"
#include "ibrflow/registry.h"

#include <condition_variable>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ibrflow::editor {

namespace fs = std::filesystem;

enum class ViewState { Stale, Cached, Running, Done, Failed, Skipped, Cancelled };
std::string_view to_string(ViewState s);

struct NodeRunState {
  ViewState state = ViewState::Stale;
  double progress = 0;                      // Running: [0, 1]
  std::string message;                      // Running: the node's progress message; else the error
  double wall_s = 0;                        // Done
  std::string key;                          // the cache key this state belongs to
  std::map<std::string, fs::path> outputs;  // port -> artifact folder (Done / Cached)
};

// The artifact folders feeding `node`'s inputs, by input port, from the
// results in `states` (a multi input takes its first link). Throws
// std::runtime_error naming the node, the input and the output feeding it
// when that output has no result yet; unlinked inputs are left out.
std::map<std::string, fs::path> linked_input_artifacts(const Graph& g,
                                                       const std::map<std::string, NodeRunState>& states,
                                                       const std::string& node);

class RunController {
 public:
  RunController(const Registry& reg, fs::path cache_dir, int jobs = 0);
  ~RunController();  // cancels a run and waits for it
  RunController(const RunController&) = delete;
  RunController& operator=(const RunController&) = delete;

  // Runs a copy of `g` up to `targets` (empty: every sink). Refused (false,
  // with the reason) while another job runs. `retime`: timed nodes (the
  // renderers) cached by another run run again with what they feed, so a
  // report's frame times all come from this run (RunOptions::retime).
  bool start(const Graph& g, std::vector<std::string> targets, std::string* why = nullptr, bool retime = false);
  void cancel();
  bool busy() const;
  // Waits until no job runs; false on timeout.
  bool wait(std::chrono::milliseconds timeout);

  // Recomputes, in the background, which nodes of `g` have a valid cache
  // entry (Cached) and which must run (Stale); a state whose key is unchanged
  // is kept. While a job runs the latest request waits for it.
  void refresh(const Graph& g);

  std::map<std::string, NodeRunState> states() const;
  // Graph-level problem of the last job (invalid graph, locked cache).
  std::string last_error() const;
  // Bumped on every change of states(), so the UI knows when to redraw.
  std::uint64_t generation() const;
  const fs::path& cache_dir() const { return cache_.root(); }

 private:
  struct Job {
    bool run = false;
    Graph graph;
    std::vector<std::string> targets;
    std::uint64_t order = 0;  // when it was asked for
    bool retime = false;
  };
  void worker();
  void do_run(const Job& j);
  void do_refresh(const Job& j);
  void on_event(const RunEvent& e);
  void set(const std::string& id, NodeRunState v);

  const Registry& reg_;
  Cache cache_;
  int jobs_;
  mutable std::mutex mu_;
  std::condition_variable cv_, idle_cv_;
  std::optional<Job> pending_run_, pending_refresh_;
  bool working_ = false, stop_ = false;
  bool running_ = false;  // the job being worked on is a run (a probe does not block start())
  std::unique_ptr<CancelToken> token_;
  std::map<std::string, NodeRunState> states_;
  std::string last_error_;
  std::uint64_t generation_ = 0;
  std::uint64_t asked_ = 0;  // jobs asked for (Job::order)
  std::thread thread_;
};

}  // namespace ibrflow::editor
