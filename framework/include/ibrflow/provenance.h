// Where, when and in which run a result was made. Every output's producer
// record (manifest meta "producer", written by the executor) holds:
//   node, type, version, wall_s, cpu_s, peak_rss_mb   what made it, at what cost
//   host, cpu_model                                   the machine
//   run_id, run_started (UTC, ISO 8601)               the run (one ibrflow run or sweep)
//   timed                                             the node type measures time
//   timing_sources                                    the timed nodes upstream (and
//                                                     itself): node, run_id, host, gl_renderer
//   gl_renderer (+ gl_vendor, gl_version)             what the node rendered on,
//                                                     null when it recorded none
// and whatever else the node recorded (NodeContext::record).
//
// Time measurements compare only within one run on one machine: a cached
// frame time from yesterday's run, or another GPU, says nothing next to
// today's. check_timing() is the rule reports and sweeps apply.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

namespace ibrflow {

using json = nlohmann::ordered_json;

struct MachineInfo {
  std::string host;       // gethostname
  std::string cpu_model;  // /proc/cpuinfo "model name" (or the CPU's, else "unknown")
};
const MachineInfo& this_machine();

// Unique per call: "<UTC time>-<host>-<pid>-<random>".
std::string new_run_id();
// Now, UTC, "2026-12-20T13:45:00Z".
std::string utc_now();

// A timed node's measurement as its outputs' producer records carry it.
struct TimingSource {
  std::string node, run_id, host, gl_renderer;
  json to_json() const;
  bool operator==(const TimingSource&) const = default;
};
// The producer record's "timing_sources": every timed node upstream of (and
// including) the node that made it, as the executor propagates them, so a
// cached report still knows which runs its frame times came from. Empty for
// a record without them.
std::vector<TimingSource> timing_sources(const json& producer);

struct TimingCheck {
  bool mixed = false;                 // more than one (run, host, GL renderer), or a source without a run id
  std::string message;                // names each run and its nodes; empty when not mixed
  std::vector<TimingSource> sources;  // deduplicated, in first-seen order
  // {"mixed", "sources": [...], and when not mixed "run_id", "host", "gl_renderer"}
  json to_json() const;
};
TimingCheck check_timing(const std::vector<TimingSource>& sources);

}  // namespace ibrflow
