// Runs graphs built in code through the real executor and a temp cache.
#pragma once

#include "ibrflow/cache.h"
#include "ibrflow/executor.h"
#include "ibrflow/graph.h"
#include "ibrflow/registry.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <string>

namespace ibrflow::test {

inline GraphNode node(std::string id, std::string type, json params = json::object()) {
  GraphNode n;
  n.id = std::move(id);
  n.type = std::move(type);
  n.params = std::move(params);
  return n;
}

inline Link link(const std::string& text) {
  const auto l = parse_link(text);
  if (!l) throw std::invalid_argument("bad link in test: " + text);
  return *l;
}

class Runtime {
 public:
  Runtime() : cache_(tmp_ / "cache") {}
  Registry& registry() { return reg_; }
  const fs::path& dir() const { return tmp_.path(); }

  RunResult run(const Graph& g, std::vector<std::string> targets = {}) {
    Executor ex(reg_, cache_);
    RunOptions o;
    o.jobs = 2;
    o.targets = std::move(targets);
    return ex.run(g, o, [this](const RunEvent& e) {
      if (e.kind == RunEvent::Kind::Progress) progress_.push_back(e.stats->node + ":" + e.message);
    });
  }
  // The artifact a finished node wrote on `port`; fails the test when absent.
  Artifact output(const RunResult& r, const std::string& node, const std::string& port) {
    const NodeStats* s = r.find(node);
    if (!s || !s->outputs.count(port))
      throw std::runtime_error("node '" + node + "' has no output '" + port + "'" +
                               (s ? ": " + s->error : std::string()));
    return Artifact::open(s->outputs.at(port));
  }
  const std::vector<std::string>& progress() const { return progress_; }

 private:
  TempDir tmp_;
  Registry reg_;
  Cache cache_;
  std::vector<std::string> progress_;
};

}  // namespace ibrflow::test
