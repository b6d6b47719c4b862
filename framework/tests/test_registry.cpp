#include "ibrflow/registry.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

using namespace ibrflow;

namespace {
const std::filesystem::path kBad = IBRFLOW_BAD_PLUGIN_DIR;
const std::filesystem::path kTest = IBRFLOW_TEST_PLUGIN_DIR;

bool has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }
}  // namespace

TEST(Registry, DuplicateTypeIdIsAnErrorNamingBothPlugins) {
  Registry r = test::test_registry();
  try {
    r.add(NodeTypeBuilder("test.const", 1).run([](NodeContext&) {}).build(), "other");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "'test.const'")) << e.what();
    EXPECT_TRUE(has(e.what(), "'builtin'")) << e.what();
    EXPECT_TRUE(has(e.what(), "'other'")) << e.what();
  }
}

TEST(Registry, MalformedDescriptorsAreRefused) {
  Registry r;
  auto run = [](NodeContext&) {};
  EXPECT_THROW(r.add(NodeTypeBuilder("", 1).run(run).build()), std::runtime_error);
  EXPECT_THROW(r.add(NodeTypeBuilder("Upper.Case", 1).run(run).build()), std::runtime_error);
  EXPECT_THROW(r.add(NodeTypeBuilder("x", 0).run(run).build()), std::runtime_error);
  EXPECT_THROW(r.add(NodeTypeBuilder("x", 1).build()), std::runtime_error);  // no run()
  EXPECT_THROW(r.add(NodeTypeBuilder("x", 1).param_int("n", 50, 0, 10, "", "").run(run).build()),
               std::runtime_error);  // default out of range
  EXPECT_THROW(
      r.add(NodeTypeBuilder("x", 1).output("o", DataType::Value, "").output("o", DataType::Value, "").run(run).build()),
      std::runtime_error);
}

TEST(Registry, LoadsAGoodPlugin) {
  Registry r;
  const auto& st = r.load_plugin(kTest / "testnodes.so");
  ASSERT_EQ(st.state, PluginState::Loaded) << st.error;
  EXPECT_EQ(st.name, "testnodes");
  EXPECT_NE(r.find("test.add"), nullptr);
  EXPECT_EQ(r.find("test.add")->plugin, "testnodes");
}

TEST(Registry, AbiMismatchIsRefusedWithReason) {
  Registry r;
  const auto& st = r.load_plugin(kBad / "bad_abi.so");
  EXPECT_EQ(st.state, PluginState::LoadError);
  EXPECT_TRUE(has(st.error, "ABI 42")) << st.error;
  EXPECT_TRUE(has(st.error, "rebuild")) << st.error;
}

TEST(Registry, MissingEntryPointIsRefusedWithReason) {
  Registry r;
  const auto& st = r.load_plugin(kBad / "no_entry.so");
  EXPECT_EQ(st.state, PluginState::LoadError);
  EXPECT_TRUE(has(st.error, "no entry point 'ibrflow_plugin'")) << st.error;
}

TEST(Registry, NotASharedLibraryIsRefusedWithReason) {
  test::TempDir t;
  { std::ofstream(t / "junk.so") << "not an ELF file"; }
  Registry r;
  const auto& st = r.load_plugin(t / "junk.so");
  EXPECT_EQ(st.state, PluginState::LoadError);
  EXPECT_TRUE(has(st.error, "not an ELF shared library")) << st.error;
}

TEST(Registry, PluginRegisteringADuplicateAddsNothing) {
  Registry r;
  r.load_plugin(kTest / "testnodes.so");
  const auto& st = r.load_plugin(kBad / "dup_type.so");
  EXPECT_EQ(st.state, PluginState::LoadError);
  EXPECT_TRUE(has(st.error, "duplicate node type 'test.const'")) << st.error;
  EXPECT_EQ(r.find("test.const")->plugin, "testnodes");
}

TEST(Registry, PluginThatThrowsWhileRegisteringReportsIt) {
  Registry r;
  const auto& st = r.load_plugin(kBad / "throws.so");
  EXPECT_EQ(st.state, PluginState::LoadError);
  EXPECT_TRUE(has(st.error, "registration failed")) << st.error;
  EXPECT_TRUE(has(st.error, "'Bad Id'")) << st.error;
}

TEST(Registry, LoadsFoldersAndEnvPathAndReportsEach) {
  Registry r;
  ::setenv("IBRFLOW_PLUGIN_PATH", (kBad.string() + ":/nonexistent-dir").c_str(), 1);
  r.load_plugins({kTest});
  ::unsetenv("IBRFLOW_PLUGIN_PATH");
  EXPECT_NE(r.find("test.add"), nullptr);
  int errors = 0;
  for (const auto& p : r.plugins()) errors += p.state == PluginState::LoadError;
  EXPECT_EQ(errors, 4);  // bad_abi, dup_type, no_entry, throws
  const std::string src = r.describe_sources();
  EXPECT_TRUE(has(src, "testnodes")) << src;
  EXPECT_TRUE(has(src, "/nonexistent-dir")) << src;
  EXPECT_TRUE(has(src, "load error")) << src;
}

TEST(Registry, CommandsAreRegisteredOnceEach) {
  Registry r;
  r.add_command({"scene", "info PATH", "inspect a scene",
                 [](const std::vector<std::string>& a) { return static_cast<int>(a.size()); }, ""});
  ASSERT_NE(r.find_command("scene"), nullptr);
  EXPECT_EQ(r.find_command("scene")->run({"info", "x"}), 2);
  EXPECT_EQ(r.commands().size(), 1u);
  try {
    r.add_command({"scene", "", "", [](const std::vector<std::string>&) { return 0; }, ""}, "other");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(has(e.what(), "duplicate command 'scene'")) << e.what();
  }
  EXPECT_THROW(r.add_command({"x", "", "", {}, ""}), std::runtime_error);
}
