// Autosave and recent files.
#include "ibrflow/editor/files.h"

#include "ibrflow/fsutil.h"
#include "ibrflow_test/temp_dir.h"
#include "testnodes.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <thread>

namespace ibrflow::editor {
namespace {

using namespace std::chrono_literals;

class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* v = std::getenv(name)) old_ = v;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(EditorFiles, ConfigDirFollowsXdgAndIgnoresARelativeValue) {
  test::TempDir t;
  {
    ScopedEnv x("XDG_CONFIG_HOME", t.path().string());
    EXPECT_EQ(config_dir(), t.path() / "ibrflow");
  }
  ScopedEnv x("XDG_CONFIG_HOME", "relative/dir");
  ScopedEnv h("HOME", (t.path() / "home").string());
  EXPECT_EQ(config_dir(), t.path() / "home" / ".config" / "ibrflow");
}

TEST(EditorFiles, AutosaveSitsBesideTheGraphAndIsRecoverableOnlyWhenNewer) {
  test::TempDir t;
  const fs::path g = t / "my.json";
  EXPECT_EQ(autosave_path(g), t.path() / ".my.json.autosave");
  Registry reg;
  testnodes::register_all(reg);
  Document d(reg);
  d.add_node("test.const", {}, "a");
  d.save(g);
  EXPECT_FALSE(recoverable_autosave(g));
  d.add_node("test.const", {}, "b");
  write_autosave(d, autosave_path(g));
  // mtime resolution: make sure the autosave is strictly newer.
  fs::last_write_time(g, fs::last_write_time(autosave_path(g)) - 2s);
  ASSERT_TRUE(recoverable_autosave(g));
  Document r(reg);
  r.load_file(*recoverable_autosave(g));
  EXPECT_EQ(r.graph().nodes.size(), 2u);
  fs::last_write_time(g, fs::last_write_time(autosave_path(g)) + 2s);
  EXPECT_FALSE(recoverable_autosave(g)) << "a graph saved after the autosave wins";
}

TEST(EditorFiles, AutosaveTimerWritesOncePerPeriodAndOnlyWhenChanged) {
  AutosaveTimer timer(60s);
  const auto t0 = AutosaveTimer::Clock::time_point{} + 1h;
  timer.reset(t0, 1);
  EXPECT_FALSE(timer.due(t0 + 30s, 2, true));
  EXPECT_TRUE(timer.due(t0 + 61s, 2, true));
  EXPECT_FALSE(timer.due(t0 + 61s, 1, true)) << "unchanged since the last write";
  EXPECT_FALSE(timer.due(t0 + 61s, 2, false)) << "a clean document needs no autosave";
  timer.written(t0 + 61s, 2);
  EXPECT_FALSE(timer.due(t0 + 90s, 3, true));
  EXPECT_TRUE(timer.due(t0 + 122s, 3, true));
}

TEST(EditorFiles, RecentFilesAreMostRecentFirstUniqueAndBounded) {
  test::TempDir t;
  RecentFiles r(t / "cfg" / "recent.json", 3);
  r.load();
  EXPECT_TRUE(r.items().empty());
  for (const char* f : {"a.json", "b.json", "c.json", "a.json", "d.json"}) r.add(t / f);
  ASSERT_EQ(r.items().size(), 3u);
  EXPECT_EQ(r.items()[0].filename(), "d.json");
  EXPECT_EQ(r.items()[1].filename(), "a.json");
  EXPECT_EQ(r.items()[2].filename(), "c.json");
  r.save();
  RecentFiles back(t / "cfg" / "recent.json", 3);
  back.load();
  EXPECT_EQ(back.items(), r.items());
  back.remove(t / "a.json");
  EXPECT_EQ(back.items().size(), 2u);
}

TEST(EditorFiles, ACorruptRecentListReadsAsEmptyWithAWarning) {
  test::TempDir t;
  write_file_atomic(t / "recent.json", "[1, 2");
  RecentFiles r(t / "recent.json");
  r.load();
  EXPECT_TRUE(r.items().empty());
  EXPECT_NE(r.warning().find("recent.json"), std::string::npos);
}

}  // namespace
}  // namespace ibrflow::editor
