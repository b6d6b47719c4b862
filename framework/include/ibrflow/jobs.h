// One node of a graph as a job of its own, against a cache that already
// holds its upstream entries: what a cluster job runs (ibrflow run-chunk,
// ibrflow submit). A chunked node's job is one chunk, or the merge of its
// chunks; any other node's job is the whole node.
#pragma once

#include "ibrflow/executor.h"

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ibrflow {

struct JobSpec {
  enum class Part { Whole, Chunk, Merge };
  std::string node;
  Part part = Part::Whole;
  int chunk = 0;       // Part::Chunk: its index
  int chunk_size = 0;  // items per chunk; 0: the node type's block
};

struct JobResult {
  NodeStats stats;   // state Done, Cached (found computed), Failed or Cancelled
  int chunks = 0;    // the node's chunks (chunked nodes)
  std::string note;  // e.g. a chunk index past the last chunk: nothing to do
};

// Upstream entries the job needs are not in the cache (their jobs have not
// run, or failed); the message names them.
struct JobNotReady : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The chunks of a chunked node over `items` in blocks of `chunk_size`
// (below 1: 1); no items: one empty chunk, so the node still runs and
// merges. Each chunk's entry is (chunk_entry_type(t), chunk_key(node key, c)).
std::vector<ChunkRange> plan_chunks(int items, int chunk_size);
// The same in blocks of `chunk_size`, or of the type's block when that is 0.
std::vector<ChunkRange> plan_chunks(const Chunking& c, int items, int chunk_size);
std::string chunk_key(const std::string& node_key, const ChunkRange& c);
std::string chunk_entry_type(const NodeType& t);

// What a submission plans from: the nodes the targets need (every sink
// when empty) in topological order, each with its type, key and the nodes
// it reads from. Throws GraphInvalid.
struct JobGraph {
  std::vector<std::string> order;
  std::map<std::string, const NodeType*> types;
  std::map<std::string, std::string> keys;
  std::map<std::string, std::vector<std::string>> upstream;  // each once, in link order
  // node -> the chunked node that feeds its Chunking::same_items_as input
  // (by one link): the node has that node's items.
  std::map<std::string, std::string> items_from;
};
JobGraph job_graph(const Registry& reg, const Graph& g, const std::vector<std::string>& targets);

// Throws GraphInvalid (bad graph, unknown node, a chunk of a node that is
// not chunked) or JobNotReady before anything runs.
JobResult run_job(const Registry& reg, Cache& cache, const Graph& g, const JobSpec& job, const RunOptions& opt);

// A chunked node's chunks once its inputs are in the cache (nullopt while
// they are not): how many, and which have no entry yet. A node that is not
// chunked has one.
struct ChunkStatus {
  int count = 1;
  int items = 0;
  std::vector<int> missing;
};
// `keys`: the graph's keys when the caller has them (job_graph's), so its
// input files are not hashed again for every node. `items`: the count when
// the caller knows it (from JobGraph::items_from); then the inputs need not
// be computed yet.
std::optional<ChunkStatus> chunk_status(const Registry& reg, Cache& cache, const Graph& g, const std::string& node,
                                        int chunk_size, const std::map<std::string, std::string>* keys = nullptr,
                                        std::optional<int> items = std::nullopt);

}  // namespace ibrflow
