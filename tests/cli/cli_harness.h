// Runs the built `ibrflow` binary from tests, each test in its own folder.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace ibrflow::clitest {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct Result {
  int code = -1;  // exit status, or 128 + signal
  std::string out;
  std::string err;
  json out_json() const;  // stdout parsed; fails the test if it is not one JSON value
};

// Five nodes: a, b, c constants; d = a + b; e = d + c (the only sink).
extern const char* const kFiveNodes;

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;

  // `args` go after `ibrflow --plugin-dir <test plugins>`; `env` is prefixed
  // as "NAME=value ..." assignments. Runs in dir().
  Result cli(const std::string& args, const std::string& env = "") const;
  // Any shell command, run in dir().
  Result cli_shell(const std::string& command) const;
  // `run GRAPH --cache <dir>/cache --json ...`, expecting exit `code`; returns the report.
  json run_json(const std::string& graph, const std::string& extra = "", int code = 0) const;

  // `ibrflow --plugin-dir <test plugins> args...` started with fork/exec
  // rather than through a shell (a shell's background job would inherit an
  // ignored SIGINT, which ibrflow rightly keeps ignoring); stderr to `err`.
  pid_t spawn(const std::vector<std::string>& args, const fs::path& err) const;
  // Exit code, or -1 if it did not end within `limit` (it is then killed).
  static int wait_exit(pid_t pid, std::chrono::milliseconds limit);
  static std::string host();

  fs::path write(const std::string& name, const std::string& text) const;
  const fs::path& dir() const { return dir_; }
  fs::path cache() const { return dir_ / "cache"; }

 private:
  fs::path dir_;
};

std::string quote(const fs::path& p);
std::string read_text(const fs::path& p);
// The ids of the report's nodes, optionally only those with cache_hit == hit.
std::set<std::string> node_ids(const json& report);
std::set<std::string> node_ids(const json& report, bool hit);
const json& report_node(const json& report, const std::string& id);

}  // namespace ibrflow::clitest
