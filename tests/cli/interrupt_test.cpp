// Ctrl-C and the cache lease: runs that must stop, or must not start.
#include "cli_harness.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

namespace ibrflow::clitest {
namespace {

using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

class Interrupt : public CliTest {
 protected:
  void write_lease(long pid, const std::string& host, double age_s) const {
    const double now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    fs::create_directories(cache());
    write("cache/lease.json", json{{"pid", pid}, {"host", host}, {"heartbeat", now - age_s}}.dump() + "\n");
  }
};

const char* const kWait = R"({"ibrflow_graph": 1, "id": "wait",
  "nodes": {"w": {"type": "test.wait", "params": {"seconds": 30}}}})";

TEST_F(Interrupt, SigintCancelsExit4AndLeavesNoEntry) {
  write("w.json", kWait);
  const fs::path err = dir() / "run.err";
  const auto t0 = Clock::now();
  const pid_t pid = spawn({"run", "w.json", "--cache", cache().string()}, err);
  ASSERT_GT(pid, 0);
  // Wait until the node really runs, so the signal hits a running node.
  while (read_text(err).find("start     w") == std::string::npos && Clock::now() - t0 < std::chrono::seconds(10))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_until(t0 + std::chrono::milliseconds(500));
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  const auto sent = Clock::now();
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(5)), 4) << read_text(err);
  EXPECT_LT(Clock::now() - sent, std::chrono::seconds(3));
  EXPECT_THAT(read_text(err), HasSubstr("cancelled w"));

  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(cache() / "test.wait", ec))
    EXPECT_NE(e.path().filename(), "entry.json") << e.path();
  EXPECT_TRUE(fs::is_empty(cache() / ".staging"));
  const json report = json::parse(read_text(dir() / "out/wait/run_report.json"));
  EXPECT_EQ(report.at("cancelled"), true);
  EXPECT_EQ(report_node(report, "w").at("state"), "cancelled");
}

TEST_F(Interrupt, LiveLeaseExits5NamingThePid) {
  write("g.json", kFiveNodes);
  write_lease(::getpid(), host(), 0);
  const Result r = cli("run g.json --cache " + quote(cache()));
  EXPECT_EQ(r.code, 5) << r.err;
  EXPECT_THAT(r.err, HasSubstr("in use by pid " + std::to_string(::getpid())));
  EXPECT_FALSE(fs::exists(dir() / "out/five/e")) << "nothing ran";

  const Result forced = cli("run g.json --force-unlock --cache " + quote(cache()));
  EXPECT_EQ(forced.code, 0) << forced.err;
  EXPECT_TRUE(fs::exists(dir() / "out/five/e/out/manifest.json"));
}

TEST_F(Interrupt, LeaseOfDeadProcessDoesNotBlock) {
  write("g.json", kFiveNodes);
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  write_lease(dead, host(), 0);
  const Result r = cli("run g.json --cache " + quote(cache()));
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(Interrupt, LeaseWithOldHeartbeatDoesNotBlock) {
  write("g.json", kFiveNodes);
  write_lease(::getpid(), "some-other-host", 3600);
  const Result r = cli("run g.json --cache " + quote(cache()));
  EXPECT_EQ(r.code, 0) << r.err;
}

}  // namespace
}  // namespace ibrflow::clitest
