// Background runs through the real executor and cache.
#include "ibrflow/editor/run_controller.h"

#include "ibrflow/editor/document.h"
#include "ibrflow_test/temp_dir.h"
#include "testnodes.h"

#include <gtest/gtest.h>

#include <memory>

namespace ibrflow::editor {
namespace {

using namespace std::chrono_literals;

class RunControllerTest : public ::testing::Test {
 protected:
  RunControllerTest() : doc_(reg_) {
    testnodes::register_all(reg_);
    doc_.add_node("test.const", {}, "a");
    doc_.set_param("a", "value", 2.0);
    doc_.add_node("test.add", {}, "b");
    doc_.connect({{"a", "out"}, {"b", "a"}});
  }
  Registry reg_;
  test::TempDir tmp_;
  Document doc_;
};

TEST_F(RunControllerTest, RunMarksNodesDoneThenARefreshSeesThemCached) {
  RunController rc(reg_, tmp_ / "cache", 2);
  rc.refresh(doc_.graph());
  ASSERT_TRUE(rc.wait(10s));
  EXPECT_EQ(rc.states().at("a").state, ViewState::Stale);
  ASSERT_TRUE(rc.start(doc_.graph(), {}));
  ASSERT_TRUE(rc.wait(10s));
  auto s = rc.states();
  EXPECT_EQ(s.at("a").state, ViewState::Done);
  EXPECT_EQ(s.at("b").state, ViewState::Done);
  EXPECT_GE(s.at("b").wall_s, 0.0);
  ASSERT_TRUE(s.at("b").outputs.count("out"));
  EXPECT_DOUBLE_EQ(testnodes::read_value(s.at("b").outputs.at("out")), 2.0);

  // A second controller on the same cache (the editor restarted) finds them cached.
  RunController again(reg_, tmp_ / "cache", 2);
  again.refresh(doc_.graph());
  ASSERT_TRUE(again.wait(10s));
  EXPECT_EQ(again.states().at("b").state, ViewState::Cached);

  // An edit makes the edited node and its downstream stale.
  doc_.set_param("b", "bias", 1.0);
  again.refresh(doc_.graph());
  ASSERT_TRUE(again.wait(10s));
  EXPECT_EQ(again.states().at("a").state, ViewState::Cached);
  EXPECT_EQ(again.states().at("b").state, ViewState::Stale);
}

// A probe asked for before a run describes an older graph: it goes first, so
// it cannot relabel the run's results stale afterwards.
TEST_F(RunControllerTest, AProbeOfAnOlderGraphDoesNotOverwriteALaterRun) {
  RunController rc(reg_, tmp_ / "cache", 2);
  const Graph before = doc_.graph();
  doc_.set_param("a", "value", 5.0);
  for (int i = 0; i < 20; ++i) {
    rc.refresh(before);
    ASSERT_TRUE(rc.start(doc_.graph(), {}));
    ASSERT_TRUE(rc.wait(10s));
    const auto s = rc.states();
    ASSERT_NE(s.at("b").state, ViewState::Stale) << "try " << i;
    ASSERT_TRUE(s.at("b").outputs.count("out"));
    EXPECT_DOUBLE_EQ(testnodes::read_value(s.at("b").outputs.at("out")), 5.0);
  }
}

// A run of a cached graph needs only its last nodes; the ones before are
// still reported cached, with their outputs.
TEST_F(RunControllerTest, NodesTheRunDidNotNeedAreReportedCached) {
  {
    RunController first(reg_, tmp_ / "cache", 2);
    ASSERT_TRUE(first.start(doc_.graph(), {}));
    ASSERT_TRUE(first.wait(10s));
  }
  RunController rc(reg_, tmp_ / "cache", 2);
  ASSERT_TRUE(rc.start(doc_.graph(), {}));
  ASSERT_TRUE(rc.wait(10s));
  const auto s = rc.states();
  EXPECT_EQ(s.at("b").state, ViewState::Cached);
  ASSERT_EQ(s.at("a").state, ViewState::Cached);
  ASSERT_TRUE(s.at("a").outputs.count("out"));
  EXPECT_DOUBLE_EQ(testnodes::read_value(s.at("a").outputs.at("out")), 2.0);
  EXPECT_EQ(linked_input_artifacts(doc_.graph(), s, "b").count("a"), 1u);
}

TEST_F(RunControllerTest, RunUpToANodeRunsOnlyItsAncestors) {
  RunController rc(reg_, tmp_ / "cache", 2);
  ASSERT_TRUE(rc.start(doc_.graph(), {"a"}));
  ASSERT_TRUE(rc.wait(10s));
  EXPECT_EQ(rc.states().at("a").state, ViewState::Done);
  EXPECT_FALSE(rc.states().count("b"));
}

TEST_F(RunControllerTest, FailureCarriesTheNodeMessage) {
  doc_.add_node("test.fail", {}, "f");
  doc_.set_param("f", "message", "no disk");
  RunController rc(reg_, tmp_ / "cache", 2);
  ASSERT_TRUE(rc.start(doc_.graph(), {"f"}));
  ASSERT_TRUE(rc.wait(10s));
  EXPECT_EQ(rc.states().at("f").state, ViewState::Failed);
  EXPECT_NE(rc.states().at("f").message.find("no disk"), std::string::npos);
}

TEST_F(RunControllerTest, CancelStopsARunningNodeAndTheUiIsNotBlocked) {
  doc_.add_node("test.wait", {}, "w");
  doc_.set_param("w", "seconds", 30.0);
  RunController rc(reg_, tmp_ / "cache", 2);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(rc.start(doc_.graph(), {"w"}));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 1s) << "start() returns at once";
  while (!rc.states().count("w") || rc.states().at("w").state != ViewState::Running) std::this_thread::sleep_for(1ms);
  std::string why;
  EXPECT_FALSE(rc.start(doc_.graph(), {}, &why));
  EXPECT_NE(why.find("in progress"), std::string::npos);
  rc.cancel();
  ASSERT_TRUE(rc.wait(10s));
  EXPECT_EQ(rc.states().at("w").state, ViewState::Cancelled);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
}

TEST_F(RunControllerTest, AnInvalidGraphIsReportedNotRun) {
  doc_.disconnect({{"a", "out"}, {"b", "a"}});
  RunController rc(reg_, tmp_ / "cache", 2);
  ASSERT_TRUE(rc.start(doc_.graph(), {}));
  ASSERT_TRUE(rc.wait(10s));
  EXPECT_NE(rc.last_error().find("required input 'a'"), std::string::npos) << rc.last_error();
}

TEST_F(RunControllerTest, LinkedInputArtifactsComeFromTheUpstreamResultsOrNameWhatIsMissing) {
  RunController rc(reg_, tmp_ / "cache", 2);
  try {
    linked_input_artifacts(doc_.graph(), rc.states(), "b");
    ADD_FAILURE() << "no run yet, no artifacts";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("input 'a' (from 'a.out') has no result yet"), std::string::npos) << e.what();
  }
  ASSERT_TRUE(rc.start(doc_.graph(), {}));
  ASSERT_TRUE(rc.wait(10s));
  const auto in = linked_input_artifacts(doc_.graph(), rc.states(), "b");
  ASSERT_EQ(in.size(), 1u) << "the unlinked input 'b' is left out";
  EXPECT_EQ(in.at("a"), rc.states().at("a").outputs.at("out"));
  EXPECT_TRUE(linked_input_artifacts(doc_.graph(), rc.states(), "a").empty());
  EXPECT_THROW(linked_input_artifacts(doc_.graph(), rc.states(), "zz"), std::runtime_error);
}

}  // namespace
}  // namespace ibrflow::editor

namespace ibrflow::editor {
namespace {

// Run > Re-time renders: a timed node cached by an earlier run (another
// editor session) runs again, with what it feeds; a plain run reuses it.
TEST(RunControllerRetime, RetimeRunsTimedNodesOfOtherRunsAgain) {
  Registry reg;
  testnodes::register_all(reg);
  Document doc(reg);
  doc.add_node("test.const", {}, "a");
  doc.add_node("test.timed", {}, "t");
  doc.add_node("test.add", {}, "s");
  doc.connect({{"a", "out"}, {"t", "a"}});
  doc.connect({{"t", "out"}, {"s", "a"}});
  test::TempDir tmp;
  const auto run = [&](RunController& c, bool retime) {
    ASSERT_TRUE(c.start(doc.graph(), {}, nullptr, retime));
    ASSERT_TRUE(c.wait(10s));
  };
  auto first = std::make_unique<RunController>(reg, tmp / "cache", 2);
  run(*first, false);
  first.reset();  // the earlier session ends
  RunController rc(reg, tmp / "cache", 2);
  run(rc, false);
  EXPECT_EQ(rc.states().at("t").state, ViewState::Cached);
  run(rc, true);
  const auto s = rc.states();
  EXPECT_EQ(s.at("a").state, ViewState::Cached);
  EXPECT_EQ(s.at("t").state, ViewState::Done);
  EXPECT_EQ(s.at("s").state, ViewState::Done);
}

}  // namespace
}  // namespace ibrflow::editor
