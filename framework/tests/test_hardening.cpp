// Hardening (ctest -L hardening): bad input that once crashed, hung, read
// without end, overwrote what was not ours or gave a silent wrong result.
// Each test names the item of the hardening issue it covers; the end-to-end
// side (the `ibrflow` binary) is in tests/cli/hardening_test.cpp.
#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/graph.h"
#include "ibrflow/hash.h"
#include "ibrflow/json_io.h"
#include "ibrflow/validate.h"
#include "ibrflow_test/error_of.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <thread>

namespace ibrflow {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) { return test::error_of<std::exception>(f); }

// Runs f on a thread; fails (instead of hanging the suite) when it blocks.
template <class F>
void finishes_within_seconds(int s, F f, const char* what) {
  auto done = std::async(std::launch::async, f);
  ASSERT_EQ(done.wait_for(std::chrono::seconds(s)), std::future_status::ready) << what << " blocked";
  done.get();
}

std::string deep(std::size_t levels, const std::string& inner = "1") {
  return std::string(levels, '[') + inner + std::string(levels, ']');
}

// Item 1: 100k levels of '[' overflowed the stack (copy/destroy recurse).
TEST(Hardening, Item01_DeeplyNestedJsonIsRefusedNotACrash) {
  for (const char* field : {"ui", "doc", "params", "links"}) {
    std::string text = R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "t", )";
    if (std::string(field) == "params")
      text += R"("params": {"x": )" + deep(100000) + "}}}";
    else
      text += R"("type2": 0}}, ")" + std::string(field) + R"(": )" + deep(100000) + "}";
    const std::string e = error_of([&] { (void)parse_graph(text, "deep.json"); });
    EXPECT_NE(e.find("nested deeper than 256 levels"), std::string::npos) << field << ": " << e;
    EXPECT_NE(e.find("deep.json"), std::string::npos) << e;
  }
  EXPECT_NO_THROW(parse_json(deep(200), "ok.json"));
}

// Item 3: the temp-and-rename write replaced a device node or a symlink.
TEST(Hardening, Item03_AtomicWriteRefusesNonRegularTargetsAndWritesThroughLinks) {
  test::TempDir t;
  const fs::path fifo = t / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string e = error_of([&] { write_file_atomic(fifo, "x"); });
  EXPECT_NE(e.find("is a FIFO, not a regular file"), std::string::npos) << e;
  EXPECT_EQ(file_type_name(fifo), "FIFO");
  EXPECT_NE(error_of([&] { write_file_atomic("/dev/null", "x"); }).find("character device"), std::string::npos);
  EXPECT_EQ(file_type_name("/dev/null"), "character device");

  write_file_atomic(t / "target.json", "old");
  fs::create_symlink("target.json", t / "link.json");
  write_file_atomic(t / "link.json", "new");
  EXPECT_TRUE(fs::is_symlink(t / "link.json")) << "the link was replaced by a file";
  EXPECT_EQ(read_file(t / "target.json"), "new");
  fs::create_symlink("made.json", t / "dangling.json");  // a link to a file yet to be made
  write_file_atomic(t / "dangling.json", "made");
  EXPECT_EQ(read_file(t / "made.json"), "made");
  fs::create_symlink("loop2", t / "loop1");
  fs::create_symlink("loop1", t / "loop2");
  EXPECT_NE(error_of([&] { write_file_atomic(t / "loop1", "x"); }).find("loop"), std::string::npos);
}

// Item 5: a path param on /dev/zero was hashed forever; Ctrl-C did not stop hashing.
TEST(Hardening, Item05_HashingRefusesDevicesAndStopsWhenCancelled) {
  EXPECT_NE(error_of([] { (void)sha256_file("/dev/zero"); }).find("is a character device"), std::string::npos);
  test::TempDir t;
  const fs::path big = t / "big.bin";
  {
    // Sparse: 64 GiB that take no disk, and minutes to hash.
    const int fd = ::open(big.c_str(), O_WRONLY | O_CREAT, 0600);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t(64) << 30), 0);
    ::close(fd);
  }
  std::atomic<bool> stop{false};
  std::thread cancel([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop = true;
  });
  finishes_within_seconds(
      30, [&] { EXPECT_THROW(sha256_tree(big, [&] { return stop.load(); }), Cancelled); },
      "hashing 64 GiB after a cancel");
  cancel.join();
}

// Item 6: a FIFO named as an input file blocked in open().
TEST(Hardening, Item06_FifoInputsAreRefusedWithoutBlocking) {
  test::TempDir t;
  const fs::path fifo = t / "in.json";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  finishes_within_seconds(
      10,
      [&] {
        EXPECT_NE(error_of([&] { (void)read_file(fifo); }).find("is a FIFO, not a regular file"), std::string::npos);
        EXPECT_NE(error_of([&] { (void)sha256_file(fifo); }).find("FIFO"), std::string::npos);
        EXPECT_NE(error_of([&] { (void)load_graph_file(fifo); }).find("FIFO"), std::string::npos);
        EXPECT_NE(regular_file_problem(fifo).find("FIFO"), std::string::npos);
      },
      "reading a FIFO");
}

// Item 7: /dev/zero as a graph file grew without bound before "malformed JSON".
TEST(Hardening, Item07_GraphFilesHaveASizeCapAndMustBeRegular) {
  EXPECT_NE(error_of([] { (void)load_graph_file("/dev/zero"); }).find("character device"), std::string::npos);
  test::TempDir t;
  const fs::path big = t / "big.json";
  {
    std::ofstream(big) << "{}";
    fs::resize_file(big, kMaxGraphFileBytes + 1);
  }
  const std::string e = error_of([&] { (void)load_graph_file(big); });
  EXPECT_NE(e.find("more than the 64.0 MiB"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { (void)read_file(big, 10); }).find("more than the 10 B"), std::string::npos);
}

// Item 8: a file param with hash_folder hashed the file's whole parent folder
// (scene_mesh=/etc/passwd hashed all of /etc). Now only what the file names.
TEST(Hardening, Item08_ReferencedFilesAreHashedNotTheFolder) {
  test::TempDir t;
  Registry reg = test::test_registry();
  std::atomic<int> listed{0};
  reg.add(NodeTypeBuilder("test.mesh", 1)
              .output("out", DataType::Value, "")
              .param_path("mesh", "", "")
              .references([&](const fs::path& f) {
                ++listed;
                return std::vector<fs::path>{f.parent_path() / "m.mtl"};
              })
              .run([](NodeContext&) {})
              .build());
  Cache cache(t / "cache");
  Executor ex(reg, cache);
  fs::create_directories(t / "scene");
  write_file_atomic(t / "scene" / "m.obj", "mtllib m.mtl");
  write_file_atomic(t / "scene" / "m.mtl", "newmtl a");
  // A FIFO and a link loop beside the mesh broke the folder hash; now unread.
  ASSERT_EQ(::mkfifo((t / "scene" / "pipe").c_str(), 0600), 0);
  fs::create_symlink("loop", t / "scene" / "loop");
  const char* g = R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.mesh", "params": {"mesh": "scene/m.obj"}}}})";
  std::string k0;
  finishes_within_seconds(
      10, [&] { k0 = ex.keys(test::graph_from(g, t.path())).at("a"); }, "keying");
  EXPECT_GT(listed.load(), 0);
  write_file_atomic(t / "scene" / "other.png", "not named");
  EXPECT_EQ(ex.keys(test::graph_from(g, t.path())).at("a"), k0);
  write_file_atomic(t / "scene" / "m.mtl", "newmtl b");
  EXPECT_NE(ex.keys(test::graph_from(g, t.path())).at("a"), k0);
}

// Item 9: objects with many keys took quadratic time (100k keys: 9.3 s):
// ordered_json searched its vector on every insert. A million keys now take
// about a second; the old code took minutes, past this test's ctest timeout.
TEST(Hardening, Item09_ManyKeysParseInLinearTime) {
  std::string text = R"({"ibrflow_graph": 1, "nodes": {}, "ui": {)";
  const int n = 1000000;
  for (int i = 0; i < n; ++i) text += (i ? ",\"k" : "\"k") + std::to_string(i) + "\":0";
  text += "}}";
  const Graph g = parse_graph(text, "many.json");
  ASSERT_EQ(g.ui.size(), std::size_t(n));
  EXPECT_EQ(g.ui.begin().key(), "k0");  // file order kept
  EXPECT_EQ(g.ui["k999999"], 0);
}

// Item 10: duplicate node ids validated as "valid"; the last one silently won.
TEST(Hardening, Item10_DuplicateKeysAreRefused) {
  const char* text = R"({"ibrflow_graph": 1, "nodes": {
      "a": {"type": "test.const"}, "a": {"type": "test.add"}}})";
  const std::string e = error_of([&] { (void)parse_graph(text, "dup.json"); });
  EXPECT_NE(e.find("duplicate key 'a' in nodes"), std::string::npos) << e;
  EXPECT_NE(error_of([] { (void)parse_json(R"({"x": {"y": 1, "y": 2}})", "f"); }).find("in x"), std::string::npos);
  // Graphs built in code (the editor) are checked by validation.
  Registry reg = test::test_registry();
  Graph g = test::graph_from(R"({"ibrflow_graph": 1, "nodes": {"a": {"type": "test.const"}}})");
  g.nodes.push_back(g.nodes.front());
  EXPECT_NE(validate_graph(g, reg).summary().find("duplicate node id 'a'"), std::string::npos);
}

// Item 12: integers wrapped instead of being refused.
TEST(Hardening, Item12_HugeIntegersAreRefusedNotWrapped) {
  for (const char* v : {"4294967297", "18446744073709551615", "-9223372036854775808"}) {
    const std::string e =
        error_of([&] { (void)parse_graph(std::string(R"({"ibrflow_graph": )") + v + R"(, "nodes": {}})", "g.json"); });
    EXPECT_TRUE(e.find("newer than") != std::string::npos || e.find("invalid graph schema") != std::string::npos)
        << v << ": " << e;
  }
  ParamSpec s;
  s.name = "n";
  s.kind = ParamKind::Int;
  EXPECT_TRUE(check_param(s, json(std::uint64_t(18446744073709551615ull))).has_value());
  EXPECT_TRUE(check_param(s, json((1LL << 53) + 2)).has_value());
  EXPECT_FALSE(check_param(s, json(1LL << 40)).has_value());
}

// Item 14: a wrong-architecture or truncated .so; checked before dlopen.
TEST(Hardening, Item14_PluginFilesAreCheckedBeforeDlopen) {
  test::TempDir t;
  Registry reg;
  write_file_atomic(t / "text.so", "not a library");
  EXPECT_NE(reg.load_plugin(t / "text.so").error.find("not an ELF shared library"), std::string::npos);
  // An x86-64 header claiming AArch64 (e_machine at byte 18).
  std::string elf(64, '\0');
  elf.replace(0, 4,
              "\x7f"
              "ELF");
  elf[4] = 2;                        // 64-bit
  elf[5] = 1;                        // little endian
  elf[16] = 3;                       // ET_DYN
  elf[18] = static_cast<char>(183);  // EM_AARCH64
  write_file_atomic(t / "arm.so", elf);
  const PluginStatus& arm = reg.load_plugin(t / "arm.so");
  EXPECT_EQ(arm.state, PluginState::LoadError);
#if defined(__x86_64__)
  EXPECT_NE(arm.error.find("built for AArch64; this ibrflow runs on x86-64"), std::string::npos) << arm.error;
#endif
}

// Item 16: an unknown node type made the next node's linked input look unlinked;
// a NUL byte in a name cut the message short; --set input=-5 was exit 2.
TEST(Hardening, Item16_MessagesAreTrueAndWhole) {
  Registry reg = test::test_registry();
  Graph g = test::graph_from(R"({"ibrflow_graph": 1, "nodes": {
      "a": {"type": "test.nonexistent"}, "b": {"type": "test.add"}, "c": {"type": "test.const"}},
      "links": ["a.out -> b.a", "c.out -> b.b"]})");
  const std::string v = validate_graph(g, reg).summary();
  EXPECT_NE(v.find("unknown node type 'test.nonexistent'"), std::string::npos) << v;
  EXPECT_EQ(v.find("required input 'a'"), std::string::npos) << v;

  const std::string text = R"({"ibrflow_graph": 1, "nodes": {"a\u0000b": {"type": "t"}}})";
  const std::string e = error_of([&] { (void)parse_graph(text, "nul.json"); });
  EXPECT_NE(e.find("node 'a\\x00b': ids may hold only"), std::string::npos) << e;
  EXPECT_EQ(printable(std::string("x\ny\x7f", 4)), "x\\x0ay\\x7f");

  Graph gi = test::graph_from(R"({"ibrflow_graph": 1,
      "inputs": {"v": {"kind": "int", "default": 1}},
      "nodes": {"a": {"type": "test.const", "params": {"verbosity": {"input": "v"}}}}})");
  const std::string set = error_of([&] { apply_override(gi, reg, "v=-5"); });
  EXPECT_NE(set.find("--set 'v=-5': graph input 'v' feeds node 'a': param 'verbosity' = -5 is out of range"),
            std::string::npos)
      << set;
}

}  // namespace
}  // namespace ibrflow
