// Human-readable run progress on stderr.
#pragma once

#include "ibrflow/executor.h"

#include <map>
#include <memory>
#include <mutex>
#include <string>

namespace spdlog {
class logger;
}

namespace ibrflow::cli {

// On a terminal: one status line, redrawn in place, listing the running
// nodes. Elsewhere (logs, CI): plain lines only, so nothing relies on "\r".
class Progress {
 public:
  explicit Progress(bool tty);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Executor callback; the executor serialises calls, but note() may come
  // from other threads, hence the own mutex.
  void on_event(const RunEvent& e);
  // Prints a whole line without tearing the status line.
  void note(const std::string& line);
  // Routes spdlog's default logger through note() until destroyed, so node
  // warnings do not tear the status line either.
  void capture_log();
  // Removes the status line for good (before the final summary).
  void close();

 private:
  struct Running {
    double fraction = 0;
    std::string message;
    int step = -1;  // last 10% step printed (plain mode)
  };
  void clear_status();
  void draw_status();
  void print(const std::string& line);

  std::mutex mu_;
  bool tty_;
  bool status_shown_ = false;
  std::map<std::string, Running> running_;
  std::shared_ptr<spdlog::logger> previous_log_;
};

// One line per finished node: state, cache hit/miss, wall, CPU, peak RSS.
std::string finished_line(const NodeStats& s);

}  // namespace ibrflow::cli
