#include "progress.h"

#include <spdlog/sinks/base_sink.h>
#include <spdlog/spdlog.h>

#include <sys/ioctl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

namespace ibrflow::cli {
namespace {

class NoteSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  explicit NoteSink(Progress& p) : p_(p) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& m) override {
    spdlog::memory_buf_t buf;
    formatter_->format(m, buf);
    std::string line(buf.data(), buf.size());
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    p_.note(line);
  }
  void flush_() override {}

 private:
  Progress& p_;
};

std::size_t terminal_width() {
  winsize ws{};
  if (::ioctl(STDERR_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) return ws.ws_col;
  return 80;
}

std::string fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

std::string pad(std::string s, std::size_t n) {
  if (s.size() < n) s.append(n - s.size(), ' ');
  return s;
}

int percent(double f) { return static_cast<int>(std::lround(f * 100)); }

}  // namespace

std::string finished_line(const NodeStats& s) {
  std::string line = pad(std::string(to_string(s.state)), 10) + pad(s.node, 16) + " " +
                     pad(s.cache_hit ? "hit" : "miss", 5) + " wall " + fixed(s.wall_s, 2) + " s  cpu " +
                     fixed(s.cpu_s, 2) + " s  peak " + fixed(s.peak_rss_mb, 1) + " MB";
  if (!s.error.empty()) line += (s.state == NodeState::Failed ? "\n  error: " : "\n  reason: ") + s.error;
  return line;
}

Progress::Progress(bool tty) : tty_(tty) {}

Progress::~Progress() {
  close();
  if (previous_log_) spdlog::set_default_logger(previous_log_);
}

void Progress::capture_log() {
  previous_log_ = spdlog::default_logger();
  auto log = std::make_shared<spdlog::logger>(previous_log_->name(), std::make_shared<NoteSink>(*this));
  log->set_pattern("%l: %v");
  log->set_level(previous_log_->level());
  spdlog::set_default_logger(log);
}

void Progress::clear_status() {
  if (!status_shown_) return;
  std::cerr << "\r\033[K";
  status_shown_ = false;
}

void Progress::draw_status() {
  if (!tty_ || running_.empty()) return;
  std::string s = "running:";
  for (const auto& [id, r] : running_) s += " " + id + " " + std::to_string(percent(r.fraction)) + "%";
  // A wrapped line cannot be redrawn with "\r", so never let it wrap.
  const std::size_t width = terminal_width();
  if (s.size() >= width) s = s.substr(0, width > 4 ? width - 4 : 0) + "...";
  std::cerr << "\r\033[K" << s << std::flush;
  status_shown_ = true;
}

void Progress::print(const std::string& line) {
  clear_status();
  std::cerr << line << "\n";
  draw_status();
  std::cerr.flush();
}

void Progress::note(const std::string& line) {
  std::lock_guard lk(mu_);
  print(line);
}

void Progress::close() {
  std::lock_guard lk(mu_);
  running_.clear();
  clear_status();
  std::cerr.flush();
}

void Progress::on_event(const RunEvent& e) {
  std::lock_guard lk(mu_);
  const NodeStats& s = *e.stats;
  switch (e.kind) {
    case RunEvent::Kind::Started:
      running_[s.node] = {};
      if (tty_)
        draw_status();
      else
        print("start     " + s.node + " (" + s.type + ")");
      break;
    case RunEvent::Kind::Progress: {
      Running& r = running_[s.node];
      r.fraction = e.fraction;
      r.message = e.message;
      if (tty_) {
        draw_status();
        break;
      }
      const int step = static_cast<int>(std::floor(e.fraction * 10 + 1e-9));
      if (step <= r.step) break;
      r.step = step;
      print(pad(std::to_string(percent(e.fraction)) + "%", 10) + s.node + (e.message.empty() ? "" : "  " + e.message));
      break;
    }
    case RunEvent::Kind::Finished:
      running_.erase(s.node);
      print(finished_line(s));
      break;
  }
}

}  // namespace ibrflow::cli
