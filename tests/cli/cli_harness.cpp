#include "cli_harness.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

namespace ibrflow::clitest {

const char* const kFiveNodes = R"({
  "ibrflow_graph": 1, "id": "five",
  "nodes": {
    "a": {"type": "test.const", "params": {"value": 1}},
    "b": {"type": "test.const", "params": {"value": 2}},
    "c": {"type": "test.const", "params": {"value": 3}},
    "d": {"type": "test.add"},
    "e": {"type": "test.add", "params": {"bias": 0.5}}
  },
  "links": ["a.out -> d.a", "b.out -> d.b", "d.out -> e.a", "c.out -> e.b"]
})";

std::string quote(const fs::path& p) {
  std::string q = "'";
  for (char c : p.string()) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json Result::out_json() const {
  json j;
  try {
    j = json::parse(out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "stdout is not JSON: " << e.what() << "\nstdout:\n" << out << "\nstderr:\n" << err;
  }
  return j;
}

void CliTest::SetUp() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  dir_ = fs::temp_directory_path() / ("ibrflow-cli-" + std::string(info->test_suite_name()) + "-" + info->name() + "-" +
                                      std::to_string(::getpid()));
  fs::remove_all(dir_);
  fs::create_directories(dir_);
}

void CliTest::TearDown() {
  if (!HasFailure()) fs::remove_all(dir_);
}

pid_t CliTest::spawn(const std::vector<std::string>& args, const fs::path& err) const {
  std::vector<std::string> argv = {IBRFLOW_CLI_BIN, "--plugin-dir", IBRFLOW_TEST_PLUGIN_DIR};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (::chdir(dir().c_str()) != 0) ::_exit(127);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(fd, STDERR_FILENO);
    ::dup2(null, STDOUT_FILENO);
    ::signal(SIGINT, SIG_DFL);
    ::unsetenv("IBRFLOW_PLUGIN_PATH");
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  return pid;
}

int CliTest::wait_exit(pid_t pid, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  int st = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (::waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &st, 0);
  return -1;
}

std::string CliTest::host() {
  char buf[256] = {};
  ::gethostname(buf, sizeof buf - 1);
  return buf;
}

fs::path CliTest::write(const std::string& name, const std::string& text) const {
  const fs::path p = dir_ / name;
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

Result CliTest::cli(const std::string& args, const std::string& env) const {
  // A developer's own plugin path or cache must not leak into the tests.
  return cli_shell("env -u IBRFLOW_PLUGIN_PATH -u IBRFLOW_CACHE " + env + " " + quote(IBRFLOW_CLI_BIN) +
                   " --plugin-dir " + quote(IBRFLOW_TEST_PLUGIN_DIR) + " " + args);
}

Result CliTest::cli_shell(const std::string& command) const {
  const fs::path err = dir_ / ".stderr";
  const std::string cmd = "cd " + quote(dir_) + " && " + command + " 2>" + quote(err);
  Result r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    ADD_FAILURE() << "popen failed: " << cmd;
    return r;
  }
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.err = read_text(err);
  return r;
}

json CliTest::run_json(const std::string& graph, const std::string& extra, int code) const {
  const Result r = cli("run " + graph + " --cache " + quote(cache()) + " --json " + extra);
  EXPECT_EQ(r.code, code) << "run " << graph << " " << extra << "\nstderr:\n" << r.err;
  return r.out_json();
}

std::set<std::string> node_ids(const json& report) {
  std::set<std::string> ids;
  for (const auto& n : report.at("nodes")) ids.insert(n.at("node").get<std::string>());
  return ids;
}

std::set<std::string> node_ids(const json& report, bool hit) {
  std::set<std::string> ids;
  for (const auto& n : report.at("nodes"))
    if (n.at("cache_hit").get<bool>() == hit) ids.insert(n.at("node").get<std::string>());
  return ids;
}

const json& report_node(const json& report, const std::string& id) {
  for (const auto& n : report.at("nodes"))
    if (n.at("node") == id) return n;
  throw std::runtime_error("node '" + id + "' is not in the report");
}

}  // namespace ibrflow::clitest
