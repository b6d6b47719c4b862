// Content-addressed, crash-safe store of node outputs.
//
// <root>/<node type>/<key>/entry.json     written last: its presence makes the entry valid
//                          /outputs/<port>/manifest.json + files
//                          /log.txt, /stats.json
// <root>/.staging/...      entries being computed; renamed into place when complete
// <root>/lease.json        the run that holds the cache (pid, host, heartbeat)
#pragma once

#include "ibrflow/artifact.h"

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>

namespace ibrflow {

namespace fs = std::filesystem;

// Where runs keep their cache unless told otherwise, shared by the CLI and
// the editor: $IBRFLOW_CACHE, else $XDG_CACHE_HOME/ibrflow (absolute only, as
// the XDG spec says), else ~/.cache/ibrflow. Throws std::runtime_error when
// none applies (no HOME).
fs::path default_cache_dir();

class Cache {
 public:
  explicit Cache(fs::path root);
  const fs::path& root() const { return root_; }

  fs::path entry_dir(const std::string& type, const std::string& key) const;

  // The entry's outputs when it is complete and every file verifies; a
  // corrupt or partial entry is moved aside (so it is recomputed) and the
  // reason returned through `why`.
  std::optional<std::map<std::string, Artifact>> lookup(const std::string& type, const std::string& key,
                                                        std::string* why = nullptr) const;

  // A fresh staging folder for computing an entry.
  fs::path make_staging(const std::string& type, const std::string& key) const;
  // Writes entry.json into `staging` and renames it into place. If an entry
  // of the same key exists (another run committed it meanwhile), keeps that
  // one, unless `replace` (a forced recompute: the user distrusts the old
  // one), which moves it aside first. Returns the outputs. `hashed` is each
  // output's ArtifactWriter::hashed_stamps(): an output whose files all
  // still have them is stamped verified without being read again.
  std::map<std::string, Artifact> commit(
      const fs::path& staging, const std::string& type, const std::string& key, const json& entry_info,
      bool replace = false, const std::map<std::string, std::map<std::string, std::string>>& hashed = {}) const;
  // Removes leftover staging folders of dead runs.
  void clean_staging() const;

 private:
  fs::path root_;
};

struct LeaseInfo {
  long pid = 0;
  std::string host;
  double heartbeat = 0;  // seconds since epoch
};

// Held while a run uses the cache. A lease whose process is gone (same host)
// or whose heartbeat is older than `stale_after` is taken over, so a crashed
// run never leaves the cache locked.
class Lease {
 public:
  static constexpr double kStaleAfterSeconds = 30.0;
  // Throws CacheLocked if a live run holds it (unless force).
  Lease(const fs::path& cache_root, bool force = false);
  ~Lease();
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;

  static std::optional<LeaseInfo> read(const fs::path& cache_root);

 private:
  void beat();
  fs::path file_;
  struct State;
  std::unique_ptr<State> state_;
};

// Held while one process computes one entry (or one chunk of it), so that
// processes on many hosts sharing one cache folder never compute an entry
// twice at once: <root>/.leases/<type>/<key>.json, taken with link() (atomic
// on local and NFS file systems), kept alive by a heartbeat, taken over when
// its holder is gone (same host) or silent for kStaleAfterSeconds.
class EntryLease {
 public:
  static constexpr double kStaleAfterSeconds = 30.0;
  // Null when a live process holds it; `holder` then says who.
  static std::unique_ptr<EntryLease> try_acquire(const fs::path& cache_root, const std::string& type,
                                                 const std::string& key, std::string* holder = nullptr);
  ~EntryLease();
  EntryLease(const EntryLease&) = delete;
  EntryLease& operator=(const EntryLease&) = delete;

 private:
  explicit EntryLease(fs::path file);
  void beat();
  fs::path file_;
  struct State;
  std::unique_ptr<State> state_;
};

struct CacheLocked : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Process helpers used by the lease and by stats.
std::string host_name();
bool process_alive(long pid);

}  // namespace ibrflow
