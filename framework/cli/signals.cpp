#include "signals.h"

#include "cli.h"

#include <unistd.h>

#include <atomic>
#include <chrono>

namespace ibrflow::cli {
namespace {

// Touched from the signal handler, so it must be lock-free to be async-signal-safe.
std::atomic<int> g_signals{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void on_signal(int) {
  if (g_signals.fetch_add(1) == 0) return;
  // The user insists: no cleanup can be trusted to be quick, and the executor
  // never lets staging become a cache entry, so leaving now is safe.
  static const char msg[] = "\nibrflow: interrupted again, exiting now\n";
  [[maybe_unused]] auto n = ::write(STDERR_FILENO, msg, sizeof msg - 1);
  ::_exit(kCancelled);
}

}  // namespace

SignalWatch::SignalWatch(CancelToken& token, Progress& progress) : token_(token), progress_(progress) {
  g_signals = 0;
  for (int sig : {SIGINT, SIGTERM}) {
    struct sigaction old {};
    ::sigaction(sig, nullptr, &old);
    // A background job of a non-interactive shell ignores Ctrl-C; keep it that way.
    if (old.sa_handler == SIG_IGN) continue;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    ::sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, &old);
    saved_.push_back({sig, old});
  }
  thread_ = std::thread([this] { watch(); });
}

SignalWatch::~SignalWatch() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  for (auto& [sig, old] : saved_) ::sigaction(sig, &old, nullptr);
}

void SignalWatch::watch() {
  std::unique_lock lk(mu_);
  while (!cv_.wait_for(lk, std::chrono::milliseconds(20), [this] { return stop_; })) {
    if (g_signals.load() == 0 || token_.cancelled()) continue;
    token_.cancel();
    progress_.note(
        "ibrflow: cancelling; running nodes stop at their next check "
        "(Ctrl-C again exits at once)");
  }
}

}  // namespace ibrflow::cli
