#include "ibrflow/cache.h"

#include "ibrflow/fsutil.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace ibrflow {

fs::path default_cache_dir() {
  auto env = [](const char* name) -> std::string {
    const char* v = std::getenv(name);
    return v ? v : "";
  };
  if (auto c = env("IBRFLOW_CACHE"); !c.empty()) return c;
  if (auto x = env("XDG_CACHE_HOME"); !x.empty() && fs::path(x).is_absolute()) return fs::path(x) / "ibrflow";
  if (auto h = env("HOME"); !h.empty()) return fs::path(h) / ".cache" / "ibrflow";
  throw std::runtime_error("no cache folder: HOME is not set; pass --cache DIR or set IBRFLOW_CACHE");
}

namespace {

constexpr int kEntrySchema = 1;

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Renames a bad entry out of the way before deleting it, so no reader ever
// sees it half-deleted.
void discard(const fs::path& root, const fs::path& dir) {
  std::error_code ec;
  const fs::path trash = root / ".trash" / unique_name("entry");
  fs::create_directories(trash.parent_path(), ec);
  fs::rename(dir, trash, ec);
  fs::remove_all(ec ? dir : trash, ec);
}

}  // namespace

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

bool process_alive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

namespace {

// What a file is on disk without reading it: size, inode, change time.
// Hashing every file of every cached input on each lookup made a cluster
// job cost as much as its inputs' bytes (5 s of SHA-256 per job at 100
// views, 260 MB; O(views) per job). A full check is stamped with each
// file's stat in the entry's verified.json; a later lookup hashes again
// only the outputs whose files changed on disk (rewritten, truncated,
// replaced), which is what a crash or a stray write does.
std::string stamp_of(const Artifact& a) {
  std::string out;
  for (const auto& [rel, info] : a.files()) {
    const std::string s = file_stamp(a.dir() / rel);
    if (s.empty()) return {};
    out += rel + ":" + s + ";";
  }
  return out;
}

// The same from stamps taken earlier (ArtifactWriter::hashed_stamps);
// empty when one of the artifact's files has none.
std::string stamp_of(const Artifact& a, const std::map<std::string, std::string>& earlier) {
  std::string out;
  for (const auto& [rel, info] : a.files()) {
    const auto it = earlier.find(rel);
    if (it == earlier.end() || it->second.empty()) return {};
    out += rel + ":" + it->second + ";";
  }
  return out;
}

}  // namespace

Cache::Cache(fs::path root) : root_(fs::absolute(std::move(root))) { fs::create_directories(root_ / ".staging"); }

fs::path Cache::entry_dir(const std::string& type, const std::string& key) const { return root_ / type / key; }

std::optional<std::map<std::string, Artifact>> Cache::lookup(const std::string& type, const std::string& key,
                                                             std::string* why) const {
  const fs::path dir = entry_dir(type, key);
  auto bad = [&](const std::string& reason) -> std::optional<std::map<std::string, Artifact>> {
    if (why) *why = reason;
    discard(root_, dir);
    return std::nullopt;
  };
  std::error_code ec;
  if (!fs::exists(dir / "entry.json", ec)) {
    if (why) *why = "not cached";
    if (fs::exists(dir, ec)) discard(root_, dir);  // a folder without entry.json is partial
    return std::nullopt;
  }
  json e;
  try {
    e = json::parse(read_file(dir / "entry.json"));
  } catch (const std::exception& ex) {
    return bad(std::string("corrupt entry.json: ") + ex.what());
  }
  if (!e.is_object() || e.value("ibrflow_entry", 0) != kEntrySchema || e.value("key", "") != key ||
      !e.contains("outputs") || !e["outputs"].is_object())
    return bad("entry.json does not describe this entry");
  std::map<std::string, Artifact> out;
  json stamps;
  try {
    stamps = json::parse(read_file(dir / "verified.json"));
  } catch (const std::exception&) {
    stamps = json::object();  // none yet, or unreadable: verify everything
  }
  if (!stamps.is_object()) stamps = json::object();
  bool restamp = false;
  for (const auto& [port, digest] : e["outputs"].items()) {
    try {
      Artifact a = Artifact::open(dir / "outputs" / port);
      if (!digest.is_string() || a.digest() != digest.get<std::string>())
        return bad("manifest of output '" + port + "' changed after it was written");
      const std::string stamp = stamp_of(a);
      if (stamp.empty() || stamps.value(port, std::string()) != stamp) {
        if (auto err = a.verify()) return bad(*err);
        stamps[port] = stamp;
        restamp = true;
      }
      out.emplace(port, std::move(a));
    } catch (const std::exception& ex) {
      return bad(std::string("output '") + port + "': " + ex.what());
    }
  }
  if (restamp) {
    try {
      write_file_atomic(dir / "verified.json", stamps.dump() + "\n", false);
    } catch (const std::exception&) {
      // A read-only cache still works; it verifies in full each time.
    }
  }
  return out;
}

fs::path Cache::make_staging(const std::string& type, const std::string& key) const {
  // The host is in the name: a cache shared by hosts cleans only its own.
  const fs::path p = root_ / ".staging" / unique_name(type + "-" + key.substr(0, 16) + "@" + host_name());
  fs::create_directories(p);
  return p;
}

std::map<std::string, Artifact> Cache::commit(
    const fs::path& staging, const std::string& type, const std::string& key, const json& info, bool replace,
    const std::map<std::string, std::map<std::string, std::string>>& hashed) const {
  json e = info;
  e["ibrflow_entry"] = kEntrySchema;
  e["node_type"] = type;
  e["key"] = key;
  json outs = json::object(), stamps = json::object();
  for (const auto& d : fs::directory_iterator(staging / "outputs")) {
    const std::string port = d.path().filename().string();
    const Artifact a = Artifact::open(d.path());
    outs[port] = a.digest();
    // Files unchanged since their writer hashed them need not be read
    // again, neither by the lookup below nor by the next job's: at 1,000
    // views that is 5.5 GB per entry. A rename keeps inodes and ctimes.
    if (const auto h = hashed.find(port); h != hashed.end()) {
      const std::string now = stamp_of(a);
      if (!now.empty() && now == stamp_of(a, h->second)) stamps[port] = now;
    }
  }
  e["outputs"] = outs;
  write_file_atomic(staging / "verified.json", stamps.dump() + "\n", false);
  write_file_atomic(staging / "entry.json", e.dump(2) + "\n", false);

  const fs::path dst = entry_dir(type, key);
  fs::create_directories(dst.parent_path());
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (::rename(staging.c_str(), dst.c_str()) == 0) break;
    if (errno != ENOTEMPTY && errno != EEXIST)
      throw std::runtime_error("cannot commit cache entry '" + dst.string() + "': " + std::strerror(errno));
    if (replace) {
      discard(root_, dst);
      continue;
    }
    // Another run committed the same key: keep a valid one, replace a bad one.
    if (lookup(type, key)) {
      std::error_code ec;
      fs::remove_all(staging, ec);
      break;
    }
  }
  auto got = lookup(type, key);
  if (!got) throw std::runtime_error("cache entry '" + dst.string() + "' did not verify after commit");
  return *got;
}

void Cache::clean_staging() const {
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(root_ / ".staging", ec)) {
    // Names are "<type>-<key16>@<host>-<pid>-<n>-<rand>" (older ones have no
    // host): the pid is the third field from the end.
    const std::string n = d.path().filename().string();
    std::size_t end = n.size();
    long pid = -1;
    for (int field = 0; field < 3 && end != std::string::npos; ++field) {
      const auto dash = n.rfind('-', end - 1);
      if (dash == std::string::npos) break;
      if (field == 2) pid = std::strtol(n.c_str() + dash + 1, nullptr, 10);
      end = dash;
    }
    if (const auto at = n.rfind('@'); at != std::string::npos && end != std::string::npos && at < end &&
                                      n.substr(at + 1, end - at - 1) != host_name())
      continue;  // another host's: only it knows whether its process lives
    if (pid == ::getpid() || process_alive(pid)) continue;
    fs::remove_all(d.path(), ec);
  }
  fs::remove_all(root_ / ".trash", ec);
}

namespace {

std::string lease_json() {
  return json{{"pid", ::getpid()}, {"host", host_name()}, {"heartbeat", now_seconds()}}.dump() + "\n";
}

std::optional<LeaseInfo> read_lease(const fs::path& file) {
  try {
    const json j = json::parse(read_file(file));
    return LeaseInfo{j.at("pid").get<long>(), j.at("host").get<std::string>(), j.at("heartbeat").get<double>()};
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool ours(const std::optional<LeaseInfo>& l) { return l && l->pid == ::getpid() && l->host == host_name(); }

// Writes this process's lease under a temp name and link()s it into place:
// link fails if a lease exists, so two processes can never both take it,
// and a linked lease is always complete. False when one exists.
bool link_lease(const fs::path& file) {
  const fs::path tmp = file.parent_path() / ("." + unique_name("lease"));
  write_file_atomic(tmp, lease_json(), false);
  const int rc = ::link(tmp.c_str(), file.c_str());
  const int err = errno;
  ::unlink(tmp.c_str());
  if (rc == 0) return true;
  if (err != EEXIST) throw std::runtime_error("cannot create '" + file.string() + "': " + std::strerror(err));
  return false;
}

// Unreadable, its process gone (same host), or its heartbeat older than
// `stale_after`; `age` gets the heartbeat's age.
bool is_stale(const std::optional<LeaseInfo>& cur, double stale_after, double* age) {
  *age = cur ? now_seconds() - cur->heartbeat : 1e9;
  return !cur || *age > stale_after || (cur->host == host_name() && !process_alive(cur->pid));
}

// Rename, not unlink: of two processes taking over one stale lease, only
// one moves it; the other's link() then fails on the winner's lease.
void move_aside(const fs::path& file) {
  const fs::path aside = file.parent_path() / ("." + unique_name("stale-lease"));
  if (::rename(file.c_str(), aside.c_str()) == 0) ::unlink(aside.c_str());
}

// A lease file of this process, kept fresh every 5 s and removed at the
// end; never written back once another process took it over (a
// --force-unlock, a stale takeover).
struct Heartbeat {
  fs::path file;
  std::mutex m;
  std::condition_variable cv;
  bool stop = false;
  std::thread beater;

  void start() {
    beater = std::thread([this] {
      std::unique_lock lk(m);
      while (!cv.wait_for(lk, std::chrono::seconds(5), [this] { return stop; })) beat();
    });
  }
  void beat() {
    try {
      if (ours(read_lease(file))) write_file_atomic(file, lease_json(), false);
    } catch (const std::exception&) {
      // A missed heartbeat only makes the lease look older; the next one retries.
    }
  }
  void end() {
    {
      std::lock_guard lk(m);
      stop = true;
    }
    cv.notify_all();
    if (beater.joinable()) beater.join();
    if (ours(read_lease(file))) ::unlink(file.c_str());
  }
};

}  // namespace

struct Lease::State : Heartbeat {};
struct EntryLease::State : Heartbeat {};

std::optional<LeaseInfo> Lease::read(const fs::path& cache_root) { return read_lease(cache_root / "lease.json"); }

Lease::Lease(const fs::path& cache_root, bool force)
    : file_(cache_root / "lease.json"), state_(std::make_unique<State>()) {
  fs::create_directories(cache_root);
  while (!link_lease(file_)) {
    const auto cur = read_lease(file_);
    double age = 0;
    if (!is_stale(cur, kStaleAfterSeconds, &age) && !force)
      throw CacheLocked("cache '" + cache_root.string() + "' is in use by pid " + std::to_string(cur->pid) +
                        " on host " + cur->host + " (heartbeat " + std::to_string(static_cast<int>(age)) +
                        " s ago); wait for it or pass --force-unlock");
    move_aside(file_);
  }
  state_->file = file_;
  state_->start();
}

void Lease::beat() { state_->beat(); }

Lease::~Lease() { state_->end(); }

std::unique_ptr<EntryLease> EntryLease::try_acquire(const fs::path& cache_root, const std::string& type,
                                                    const std::string& key, std::string* holder) {
  const fs::path dir = cache_root / ".leases" / type;
  fs::create_directories(dir);
  const fs::path file = dir / (key + ".json");
  for (int attempt = 0; attempt < 8; ++attempt) {
    if (link_lease(file)) return std::unique_ptr<EntryLease>(new EntryLease(file));
    const auto cur = read_lease(file);
    double age = 0;
    if (ours(cur)) {
      // Another thread of this process: it is computing the entry.
      if (holder) *holder = "this process (pid " + std::to_string(::getpid()) + ")";
      return nullptr;
    }
    if (!is_stale(cur, kStaleAfterSeconds, &age)) {
      if (holder)
        *holder = "pid " + std::to_string(cur->pid) + " on host " + cur->host + " (heartbeat " +
                  std::to_string(static_cast<int>(age)) + " s ago)";
      return nullptr;
    }
    move_aside(file);
  }
  if (holder) *holder = "processes that keep taking it over";
  return nullptr;
}

EntryLease::EntryLease(fs::path file) : file_(std::move(file)), state_(std::make_unique<State>()) {
  state_->file = file_;
  state_->start();
}

void EntryLease::beat() { state_->beat(); }

EntryLease::~EntryLease() { state_->end(); }

}  // namespace ibrflow
