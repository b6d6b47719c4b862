#include "ibrflow/provenance.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <ctime>
#include <fstream>
#include <random>
#include <tuple>

namespace ibrflow {
namespace {

std::string read_cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  // x86 says "model name", ARM "Hardware" or "CPU part", POWER "cpu".
  for (const char* key : {"model name", "Hardware", "cpu model", "cpu"}) {
    in.clear();
    in.seekg(0);
    while (std::getline(in, line)) {
      if (line.rfind(key, 0) != 0) continue;
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      const auto b = line.find_first_not_of(" \t", colon + 1);
      if (b != std::string::npos) return line.substr(b);
    }
  }
  return "unknown";
}

std::string read_host() {
  std::array<char, 256> buf{};
  if (gethostname(buf.data(), buf.size() - 1) != 0 || buf[0] == '\0') return "unknown";
  return buf.data();
}

std::string or_empty(const json& p, const char* k) {
  return p.contains(k) && p[k].is_string() ? p[k].get<std::string>() : std::string();
}

}  // namespace

const MachineInfo& this_machine() {
  static const MachineInfo m{read_host(), read_cpu_model()};
  return m;
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> b{};
  std::strftime(b.data(), b.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b.data();
}

std::string new_run_id() {
  // Two runs in one second on one host still differ: the pid, a counter and
  // a random part (processes may reuse pids).
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  std::array<char, 24> r{};
  std::snprintf(r.data(), r.size(), "%08x%02x", rd(), counter.fetch_add(1) & 0xffu);
  std::string t = utc_now();
  std::erase_if(t, [](char c) { return c == '-' || c == ':'; });
  return t + "-" + this_machine().host + "-" + std::to_string(::getpid()) + "-" + r.data();
}

json TimingSource::to_json() const {
  return {{"node", node},
          {"run_id", run_id},
          {"host", host},
          {"gl_renderer", gl_renderer.empty() ? json(nullptr) : json(gl_renderer)}};
}

std::vector<TimingSource> timing_sources(const json& p) {
  std::vector<TimingSource> out;
  if (!p.is_object() || !p.contains("timing_sources") || !p["timing_sources"].is_array()) return out;
  for (const json& s : p["timing_sources"]) {
    if (!s.is_object()) continue;
    out.push_back({or_empty(s, "node"), or_empty(s, "run_id"), or_empty(s, "host"), or_empty(s, "gl_renderer")});
  }
  return out;
}

json TimingCheck::to_json() const {
  json src = json::array();
  for (const auto& s : sources) src.push_back(s.to_json());
  json j = {{"mixed", mixed}, {"sources", src}};
  if (!sources.empty() && !mixed) {
    j["run_id"] = sources.front().run_id;
    j["host"] = sources.front().host;
    j["gl_renderer"] = sources.front().gl_renderer;
  }
  return j;
}

TimingCheck check_timing(const std::vector<TimingSource>& sources) {
  TimingCheck c;
  for (const auto& s : sources)
    if (std::find(c.sources.begin(), c.sources.end(), s) == c.sources.end()) c.sources.push_back(s);
  // Each distinct (run, host, GL) and the nodes measured in it.
  std::vector<std::pair<std::tuple<std::string, std::string, std::string>, std::string>> runs;
  for (const auto& s : c.sources) {
    const auto key = std::make_tuple(s.run_id, s.host, s.gl_renderer);
    auto it = std::find_if(runs.begin(), runs.end(), [&](const auto& r) { return r.first == key; });
    if (it == runs.end()) {
      runs.emplace_back(key, "'" + s.node + "'");
    } else {
      it->second += ", '" + s.node + "'";
    }
  }
  const bool no_id =
      std::any_of(c.sources.begin(), c.sources.end(), [](const TimingSource& s) { return s.run_id.empty(); });
  c.mixed = runs.size() > 1 || no_id;
  if (!c.mixed) return c;
  c.message = "frame times come from " + std::to_string(runs.size()) + " different runs:";
  for (const auto& [key, nodes] : runs) {
    const auto& [run, host, gl] = key;
    c.message += " run " + (run.empty() ? std::string("? (no run id: an older cache entry)") : run) + " on host " +
                 (host.empty() ? std::string("?") : host) + " (" + (gl.empty() ? std::string("no GL") : gl) +
                 "): " + nodes + ";";
  }
  c.message.pop_back();
  return c;
}

}  // namespace ibrflow
