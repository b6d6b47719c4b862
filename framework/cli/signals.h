// Ctrl-C and SIGTERM during a run: the first asks the run to stop, a second exits at once.
#pragma once

#include "progress.h"

#include "ibrflow/node.h"

#include <signal.h>

#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace ibrflow::cli {

// The handler cannot call CancelToken::cancel() safely in every context
// (nor print), so a thread turns the flag into a cancel request.
class SignalWatch {
 public:
  SignalWatch(CancelToken& token, Progress& progress);
  ~SignalWatch();
  SignalWatch(const SignalWatch&) = delete;
  SignalWatch& operator=(const SignalWatch&) = delete;

 private:
  void watch();

  CancelToken& token_;
  Progress& progress_;
  std::vector<std::pair<int, struct sigaction>> saved_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace ibrflow::cli
