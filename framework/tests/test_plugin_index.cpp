// Registry::load_plugins_for: a command opens only the plugins it needs, and
// a missing, stale, wrong or corrupt index costs time, never a node type.
#include "ibrflow/fsutil.h"
#include "ibrflow/registry.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <fstream>

using namespace ibrflow;
namespace fs = std::filesystem;

namespace {

const fs::path kTest = IBRFLOW_TEST_PLUGIN_DIR;
const fs::path kOther = IBRFLOW_OTHER_PLUGIN_DIR;

// testnodes.so (test.add, test.const, ...) and other_types.so (test.other, command 'other') in one folder.
struct TwoPlugins {
  test::TempDir t;
  fs::path dir = t / "plugins", index = t / "index.json";
  TwoPlugins() {
    fs::create_directories(dir);
    fs::copy_file(kTest / "testnodes.so", dir / "testnodes.so");
    fs::copy_file(kOther / "other_types.so", dir / "other_types.so");
  }
  Registry load(const PluginNeeds& needs) const {
    Registry r;
    r.load_plugins_for(needs, {dir}, index, /*use_env=*/false);
    return r;
  }
};

PluginState state_of(const Registry& r, const std::string& name) {
  for (const auto& p : r.plugins())
    if (p.name == name) return p.state;
  ADD_FAILURE() << "no plugin " << name << ": " << r.describe_sources();
  return PluginState::LoadError;
}

const PluginNeeds kNeedsAdd{{"test.add"}, {}};

}  // namespace

TEST(PluginIndex, WithoutAnIndexEveryPluginIsOpenedAndIndexed) {
  TwoPlugins p;
  const Registry r = p.load(kNeedsAdd);
  EXPECT_EQ(state_of(r, "testnodes"), PluginState::Loaded);
  EXPECT_EQ(state_of(r, "other-types"), PluginState::Loaded);
  ASSERT_TRUE(fs::exists(p.index));
  const std::string text = read_file(p.index);
  EXPECT_NE(text.find("test.other"), std::string::npos) << text;
  EXPECT_NE(text.find("\"other\""), std::string::npos) << text;
}

TEST(PluginIndex, WithAnIndexOnlyThePluginsNeededAreOpened) {
  TwoPlugins p;
  p.load(kNeedsAdd);
  const Registry r = p.load(kNeedsAdd);
  EXPECT_EQ(state_of(r, "testnodes"), PluginState::Loaded);
  EXPECT_EQ(state_of(r, "other-types"), PluginState::NotOpened);
  EXPECT_NE(r.find("test.add"), nullptr);
  EXPECT_EQ(r.find("test.other"), nullptr);
  for (const auto& s : r.plugins()) {
    if (s.state == PluginState::NotOpened) {
      EXPECT_EQ(s.node_types, std::vector<std::string>{"test.other"});
    }
  }
  EXPECT_NE(r.describe_sources().find("other-types (not opened"), std::string::npos) << r.describe_sources();

  // A command is found through the index as a node type is.
  const Registry c = p.load(PluginNeeds{{}, {"other"}});
  EXPECT_EQ(state_of(c, "testnodes"), PluginState::NotOpened);
  ASSERT_NE(c.find_command("other"), nullptr);
  // Needing nothing opens nothing the index knows.
  const Registry none = p.load(PluginNeeds{});
  EXPECT_TRUE(none.types().empty());
}

TEST(PluginIndex, APluginRebuiltSinceItWasIndexedIsOpenedAgain) {
  TwoPlugins p;
  p.load(kNeedsAdd);
  // A rebuild writes a new file: a new inode and times, whatever its size.
  fs::remove(p.dir / "other_types.so");
  fs::copy_file(kOther / "other_types.so", p.dir / "other_types.so");
  const Registry r = p.load(kNeedsAdd);
  EXPECT_EQ(state_of(r, "other-types"), PluginState::Loaded);
  EXPECT_EQ(state_of(p.load(kNeedsAdd), "other-types"), PluginState::NotOpened);  // indexed again
}

TEST(PluginIndex, AWrongIndexOpensEveryPluginRatherThanLoseAType) {
  TwoPlugins p;
  p.load(kNeedsAdd);
  // The index says other_types.so provides nothing, with its stamp intact.
  std::string text = read_file(p.index);
  const auto at = text.find("\"test.other\"");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("\"test.other\"").size(), "\"test.gone\"");
  write_file_atomic(p.index, text);
  const Registry r = p.load(PluginNeeds{{"test.other"}, {}});
  EXPECT_EQ(state_of(r, "other-types"), PluginState::Loaded);
  EXPECT_NE(r.find("test.other"), nullptr);
  EXPECT_NE(read_file(p.index).find("\"test.other\""), std::string::npos);  // corrected

  // An unknown type opens everything, so its error lists every plugin.
  const Registry u = p.load(PluginNeeds{{"test.unknown"}, {}});
  for (const auto& s : u.plugins()) EXPECT_EQ(s.state, PluginState::Loaded) << s.name;
}

TEST(PluginIndex, ACorruptOrUnwritableIndexIsOnlySlower) {
  TwoPlugins p;
  for (const std::string bad : {"not json", "{\"ibrflow_plugin_index\": 1, \"plugins\": {\"x\": 3}}", "[]", ""}) {
    write_file_atomic(p.index, bad);
    const Registry r = p.load(kNeedsAdd);
    EXPECT_EQ(state_of(r, "other-types"), PluginState::Loaded) << bad;
    EXPECT_EQ(state_of(p.load(kNeedsAdd), "other-types"), PluginState::NotOpened) << bad;  // rewritten
  }
  // A folder where the index should be: nothing written, nothing thrown.
  fs::remove(p.index);
  fs::create_directories(p.index);
  const Registry r = p.load(kNeedsAdd);
  EXPECT_EQ(state_of(r, "other-types"), PluginState::Loaded);
  EXPECT_TRUE(fs::is_directory(p.index));
  // No index file at all: every plugin, as load_plugins.
  Registry all;
  all.load_plugins_for(kNeedsAdd, {p.dir}, fs::path(), false);
  EXPECT_NE(all.find("test.other"), nullptr);
}

TEST(PluginIndex, PluginsThatFailToLoadAreNeverIndexedSoAlwaysReported) {
  TwoPlugins p;
  { std::ofstream(p.dir / "junk.so") << "not an ELF file"; }
  p.load(kNeedsAdd);
  const Registry r = p.load(kNeedsAdd);
  EXPECT_EQ(state_of(r, "junk"), PluginState::LoadError);
  EXPECT_EQ(read_file(p.index).find("junk"), std::string::npos);
}

TEST(PluginIndex, DefaultLocationFollowsTheEnvironment) {
  ::setenv("IBRFLOW_PLUGIN_INDEX", "/x/index.json", 1);
  EXPECT_EQ(default_plugin_index(), fs::path("/x/index.json"));
  ::setenv("IBRFLOW_PLUGIN_INDEX", "off", 1);
  EXPECT_TRUE(default_plugin_index().empty());
  ::unsetenv("IBRFLOW_PLUGIN_INDEX");
  ::setenv("XDG_CACHE_HOME", "/c", 1);
  EXPECT_EQ(default_plugin_index(), fs::path("/c/ibrflow-plugins.json"));
  ::unsetenv("XDG_CACHE_HOME");
}
