// Hardening, end to end (ctest -L hardening): the `ibrflow` binary given the
// bad inputs that once crashed it, hung it, made it overwrite or delete what
// was not its own, or ran to a silent wrong result. Each test names the item
// of the hardening issue it covers; the unit side is in
// framework/tests/test_hardening.cpp. Commands that once blocked run under
// `timeout`, so a regression fails instead of hanging the suite.
#include "cli_harness.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <regex>
#include <thread>

namespace ibrflow::clitest {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A graph with one test.file node whose path param is `path`.
std::string file_graph(const std::string& path) {
  return json{
      {"ibrflow_graph", 1}, {"id", "file"}, {"nodes", {{"f", {{"type", "test.file"}, {"params", {{"path", path}}}}}}}}
      .dump();
}

fs::path test_plugin_file() {
  for (const auto& e : fs::directory_iterator(IBRFLOW_TEST_PLUGIN_DIR))
    if (e.path().extension() == ".so") return e.path();
  return {};
}

class Hardening : public CliTest {
 protected:
  fs::path fifo(const std::string& name) const {
    const fs::path p = dir() / name;
    EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0) << p;
    return p;
  }
  // Under `timeout`: 124 means it blocked.
  Result cli_bounded(const std::string& args, const std::string& env = "") const {
    return cli_shell("env -u IBRFLOW_PLUGIN_PATH -u IBRFLOW_CACHE " + env + " timeout 30 " + quote(IBRFLOW_CLI_BIN) +
                     " --plugin-dir " + quote(IBRFLOW_TEST_PLUGIN_DIR) + " " + args);
  }
};

// Item 1: ~100k levels of '[' in ui/params/links/doc segfaulted validate and run.
TEST_F(Hardening, Item01_DeepNestingIsAnInvalidGraphNotACrash) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  write("deep.json", R"({"ibrflow_graph": 1, "nodes": {}, "ui": )" + deep + "}");
  for (const char* cmd : {"validate deep.json", "run deep.json --cache cache"}) {
    const Result r = cli_bounded(cmd);
    EXPECT_EQ(r.code, 2) << cmd << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr("deep.json: JSON nested deeper than 256 levels in ui")) << cmd;
  }
}

// Item 2: a truncated plugin killed every command with SIGBUS inside dlopen.
TEST_F(Hardening, Item02_TruncatedPluginIsReportedAndTheRestLoad) {
  fs::create_directories(dir() / "plugins");
  const std::string whole = read_text(test_plugin_file());
  ASSERT_GT(whole.size(), 8192u);
  write("plugins/t.so", whole.substr(0, 4096));
  const Result r = cli_bounded("nodes", "IBRFLOW_PLUGIN_PATH=" + quote(dir() / "plugins"));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("plugin t: load error: truncated"));
  EXPECT_THAT(r.out, HasSubstr("test.const"));
}

// Item 3: --report replaced a device node (as root) or a symlink with a file.
TEST_F(Hardening, Item03_ReportIsNeverWrittenOverANonFileAndGoesThroughLinks) {
  write("g.json", kFiveNodes);
  const fs::path pipe = fifo("report.fifo");
  const Result r = cli_bounded("run g.json --cache cache --report " + quote(pipe));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("is a FIFO, not a regular file"));
  EXPECT_TRUE(fs::is_fifo(pipe)) << "the FIFO was replaced";

  write("reports/real.json", "old");
  fs::create_symlink("reports/real.json", dir() / "link.json");
  const Result l = cli_bounded("run g.json --cache cache --report link.json");
  EXPECT_EQ(l.code, 0) << l.err;
  EXPECT_TRUE(fs::is_symlink(dir() / "link.json")) << "the link was replaced";
  EXPECT_THAT(read_text(dir() / "reports/real.json"), HasSubstr("ibrflow_run_report"));
}

// Item 4: folders named ".export-*" in --out were deleted as abandoned temp folders.
TEST_F(Hardening, Item04_OnlyProvablyOwnTempFoldersAreRemoved) {
  write("g.json", kFiveNodes);
  write("out/.export-notes/mine.txt", "the user's");
  write("out/.export-1-0-abc/owner.json", R"({"note": "not a marker of ours"})");
  // A real leftover: our marker, this host and boot, a pid that has exited.
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  ::waitpid(dead, nullptr, 0);
  const std::string boot = read_text("/proc/sys/kernel/random/boot_id");
  write("out/.export-" + std::to_string(dead) + "-0-ff/owner.json", json{{"ibrflow_export_temp", 1},
                                                                         {"pid", dead},
                                                                         {"host", host()},
                                                                         {"boot_id", boot.substr(0, boot.find('\n'))},
                                                                         {"start_ticks", 1}}
                                                                        .dump());
  write("out/.export-" + std::to_string(dead) + "-0-ff/data/x", "half-copied");
  const Result r = cli_bounded("run g.json --cache cache --out out");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(read_text(dir() / "out/.export-notes/mine.txt"), "the user's");
  EXPECT_TRUE(fs::exists(dir() / "out/.export-1-0-abc/owner.json"));
  EXPECT_FALSE(fs::exists(dir() / ("out/.export-" + std::to_string(dead) + "-0-ff"))) << "abandoned temp kept";
  EXPECT_TRUE(fs::exists(dir() / "out/e/out/manifest.json"));
}

// Item 5: a path param on /dev/zero was hashed forever; SIGINT did not stop hashing.
TEST_F(Hardening, Item05_DevicePathParamIsRefusedAndHashingStopsOnSigint) {
  write("zero.json", file_graph("/dev/zero"));
  const Result r = cli_bounded("run zero.json --cache cache");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("param 'path': cannot read '/dev/zero': is a character device"));

  {
    const int fd = ::open((dir() / "huge.bin").c_str(), O_WRONLY | O_CREAT, 0600);  // sparse
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t(64) << 30), 0);
    ::close(fd);
  }
  write("huge.json", file_graph("huge.bin"));
  const fs::path err = dir() / "huge.err";
  const pid_t pid = spawn({"run", "huge.json", "--cache", cache().string()}, err);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // hashing by now
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  EXPECT_EQ(wait_exit(pid, std::chrono::seconds(10)), 4) << read_text(err);
}

// Item 6: a FIFO as a path param or as the graph blocked in open() with no message.
TEST_F(Hardening, Item06_FifosAreRefusedWithoutBlocking) {
  const fs::path g = fifo("graph.json");
  const Result v = cli_bounded("validate " + quote(g));
  EXPECT_EQ(v.code, 1) << v.err;
  EXPECT_THAT(v.err, HasSubstr("cannot read graph file '" + g.string() + "': is a FIFO, not a regular file"));
  const fs::path in = fifo("input.bin");
  write("f.json", file_graph(in.string()));
  const Result r = cli_bounded("run f.json --cache cache");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("is a FIFO, not a regular file"));
}

// Item 7: `validate /dev/zero` grew to GBs before "malformed JSON".
TEST_F(Hardening, Item07_GraphFileMustBeARegularFileOfBoundedSize) {
  const Result r = cli_bounded("validate /dev/zero");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_THAT(r.err, HasSubstr("'/dev/zero': is a character device, not a regular file"));
  {
    std::ofstream(dir() / "big.json") << "{}";
    fs::resize_file(dir() / "big.json", (std::uintmax_t(64) << 20) + 1);
  }
  const Result b = cli_bounded("validate big.json");
  EXPECT_EQ(b.code, 1) << b.err;
  EXPECT_THAT(b.err, HasSubstr("more than the 64.0 MiB ibrflow reads"));
}

// Item 8 is covered at the key level (hardening.framework.*Item08*) and, with
// the real mesh references of an OBJ/MTL, by the scene_assets tests.

// Item 11: a scene without 3D points ran the photo benchmark for minutes to
// black renders and exit 0. Now the graph triangulates points for it
// (ibr.scene.triangulate), and where there is nothing to triangulate (these
// noise images match nowhere) that node fails naming why; without it the
// samples node refuses such a scene by name (scene_triangulate tests).
TEST_F(Hardening, Item11_SceneWithoutPointsFailsNamingWhy) {
  json frames = json::array();
  for (int i = 0; i < 4; ++i) {
    cv::Mat img(48, 64, CV_8UC3);
    cv::randu(img, 0, 255);
    const std::string name = "images/" + std::to_string(i) + ".png";
    fs::create_directories(dir() / "nerf/images");
    ASSERT_TRUE(cv::imwrite((dir() / "nerf" / name).string(), img));
    frames.push_back(
        {{"file_path", name}, {"transform_matrix", {{1, 0, 0, 0.1 * i}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}});
  }
  write("nerf/transforms.json", json{{"camera_angle_x", 1.0}, {"frames", frames}}.dump());
  const Result r =
      cli_shell("env -u IBRFLOW_PLUGIN_PATH -u IBRFLOW_CACHE timeout 120 " + quote(IBRFLOW_CLI_BIN) + " run " +
                quote(fs::path(IBRFLOW_SOURCE_DIR) / "graphs/benchmark_photos.json") +
                " --cache cache --out out --to samples --set scene=" + quote(dir() / "nerf") + " --set superpixels=20");
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_THAT(r.err, HasSubstr("no point of input 'scene' could be triangulated"));
}

// Item 14: one bad *.so stopped every command, or was skipped with no status,
// or a wrong-architecture one was "No such file or directory".
TEST_F(Hardening, Item14_EveryBadPluginFileGetsAStatusAndStopsNothing) {
  const fs::path p = dir() / "plugins";
  fs::create_directories(p / "folder.so");
  fs::create_symlink("loop_b.so", p / "loop_a.so");
  fs::create_symlink("loop_a.so", p / "loop_b.so");
  ASSERT_EQ(::mkfifo((p / "pipe.so").c_str(), 0600), 0);
  fs::create_symlink("/dev/zero", p / "zero.so");
  std::string arm = read_text(test_plugin_file());
  arm[18] = static_cast<char>(183), arm[19] = 0;  // e_machine = EM_AARCH64
  write("plugins/arm.so", arm);
  const Result r = cli_bounded("nodes", "IBRFLOW_PLUGIN_PATH=" + quote(p));
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("plugin folder: load error: not loaded: it is a folder, not a regular file"));
  EXPECT_THAT(r.out, HasSubstr("plugin loop_a: load error: not loaded: it is a symbolic link loop"));
  EXPECT_THAT(r.out, HasSubstr("plugin pipe: load error: not loaded: it is a FIFO, not a regular file"));
  EXPECT_THAT(r.out, HasSubstr("plugin zero: load error: not loaded: it is a character device"));
#if defined(__x86_64__)
  EXPECT_THAT(r.out, HasSubstr("plugin arm: load error: built for AArch64; this ibrflow runs on x86-64"));
#endif
  EXPECT_THAT(r.out, HasSubstr("test.const"));
}

// Item 15: an unusable --out was reported only after the whole graph had run.
TEST_F(Hardening, Item15_UnusableOutIsRefusedBeforeRunning) {
  write("g.json", kFiveNodes);
  write("a-file", "not a folder");
  for (const std::string out : {"a-file", "/proc/ibrflow-test/x"}) {
    const Result r = cli_bounded("run g.json --cache cache --out " + quote(out));
    EXPECT_EQ(r.code, 1) << out << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr("cannot use export folder")) << out;
    EXPECT_FALSE(fs::exists(cache() / "test.add")) << out << ": nodes ran before the check";
  }
}

// Item 16: misleading or missing messages.
TEST_F(Hardening, Item16_MessagesNameWhatIsWrong) {
  // A NUL byte in a node id cut the message short.
  write("nul.json", std::string(R"({"ibrflow_graph": 1, "nodes": {"ab\u0000cd": {"type": "test.const"}}})"));
  const Result nul = cli_bounded("validate nul.json");
  EXPECT_EQ(nul.code, 2);
  EXPECT_THAT(nul.err, HasSubstr("node 'ab\\x00cd': ids may hold only"));
  // --set of an out-of-range graph input is a usage error (exit 1, docs/CLI.md).
  write("in.json", R"({"ibrflow_graph": 1, "inputs": {"width": {"kind": "int", "default": 1}},
      "nodes": {"a": {"type": "test.const", "params": {"verbosity": {"input": "width"}}}}})");
  const Result set = cli_bounded("run in.json --cache cache --set width=-5");
  EXPECT_EQ(set.code, 1) << set.err;
  EXPECT_THAT(set.err, HasSubstr("out of range"));
  // run --json printed nothing on exit 2 or 5.
  write("bad.json", R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.nope"}}})");
  const Result inv = cli_bounded("run bad.json --cache cache --json");
  EXPECT_EQ(inv.code, 2);
  const json ij = inv.out_json();
  EXPECT_EQ(ij.value("ok", true), false);
  EXPECT_EQ(ij.value("exit", 0), 2);
  EXPECT_THAT(ij.at("diagnostics").dump(), HasSubstr("unknown node type 'test.nope'"));
  write("g.json", kFiveNodes);
  fs::create_directories(cache());
  write("cache/lease.json", json{{"pid", ::getpid()}, {"host", host()}, {"heartbeat", 1e12}}.dump());
  const Result locked = cli_bounded("run g.json --cache cache --json");
  EXPECT_EQ(locked.code, 5) << locked.err;
  EXPECT_EQ(locked.out_json().value("exit", 0), 5);
  // Columns of `describe` ran together ("ground_raycastbool").
  const Result d = cli_shell("env -u IBRFLOW_PLUGIN_PATH " + quote(IBRFLOW_CLI_BIN) + " describe ibr.scene.assets");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_TRUE(std::regex_search(d.out, std::regex("ground_raycast +bool"))) << d.out;
}

}  // namespace
}  // namespace ibrflow::clitest
