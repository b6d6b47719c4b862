// The editor's document: edits, undo/redo, link checks, clipboard, save/load.
#include "ibrflow/editor/document.h"

#include "ibrflow/fsutil.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"
#include "testnodes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ibrflow::editor {
namespace {

using test::error_of;
using ::testing::HasSubstr;

class DocumentTest : public ::testing::Test {
 protected:
  DocumentTest() { testnodes::register_all(reg_); }
  Registry reg_;
  test::TempDir tmp_;
};

TEST_F(DocumentTest, AddNodeNamesItFromTheTypeAndUndoRemovesIt) {
  Document d(reg_);
  EXPECT_EQ(d.add_node("test.const", {10, 20}), "const");
  EXPECT_EQ(d.add_node("test.const", {10, 90}), "const_2");
  EXPECT_EQ(d.graph().nodes.size(), 2u);
  EXPECT_EQ(d.position("const_2"), (Vec2{10, 90}));
  EXPECT_EQ(d.graph().nodes[0].version, 1);
  EXPECT_TRUE(d.dirty());
  EXPECT_EQ(d.undo_label(), "add const_2");
  ASSERT_TRUE(d.undo());
  EXPECT_EQ(d.graph().nodes.size(), 1u);
  EXPECT_FALSE(d.graph().ui.contains("const_2"));
  ASSERT_TRUE(d.undo());
  EXPECT_FALSE(d.dirty()) << "undo back to the loaded state is clean";
  EXPECT_FALSE(d.undo());
  ASSERT_TRUE(d.redo());
  ASSERT_TRUE(d.redo());
  EXPECT_EQ(d.graph().nodes.size(), 2u);
  EXPECT_FALSE(d.redo());
}

TEST_F(DocumentTest, UnknownTypeAndBadIdsAreRefused) {
  Document d(reg_);
  EXPECT_THAT(error_of<EditError>([&] { d.add_node("test.nope", {}); }), HasSubstr("test.nope"));
  EXPECT_THAT(error_of<EditError>([&] { d.add_node("test.const", {}, "a b"); }), HasSubstr("a b"));
  d.add_node("test.const", {}, "a");
  EXPECT_THAT(error_of<EditError>([&] { d.add_node("test.const", {}, "a"); }), HasSubstr("already"));
  EXPECT_EQ(d.graph().nodes.size(), 1u);
}

TEST_F(DocumentTest, IncompatibleAndDuplicateLinksAreRefusedWithTheRuntimeReason) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  d.add_node("test.add", {}, "b");
  d.add_node("test.file", {}, "f");
  const Link good{{"a", "out"}, {"b", "a"}};
  EXPECT_TRUE(d.check_link(good).ok) << d.check_link(good).reason;
  d.connect(good);
  EXPECT_THAT(d.check_link(good).reason, HasSubstr("already linked"));
  const LinkCheck port = d.check_link({{"a", "out"}, {"b", "nope"}});
  EXPECT_FALSE(port.ok);
  EXPECT_THAT(port.reason, HasSubstr("unknown input port 'nope'"));
  const LinkCheck cycle = d.check_link({{"b", "out"}, {"b", "b"}});
  EXPECT_FALSE(cycle.ok);
  EXPECT_THAT(cycle.reason, HasSubstr("cycle"));
  const std::size_t links = d.graph().links.size();
  EXPECT_THROW(d.connect({{"b", "out"}, {"b", "b"}}), EditError);
  EXPECT_EQ(d.graph().links.size(), links);
}

// Our test nodes all carry Value; a type mismatch needs two port types, so
// the check is made against a registry with one more node.
TEST_F(DocumentTest, TypeMismatchNamesBothTypes) {
  reg_.add(NodeTypeBuilder("test.images", 1)
               .output("images", DataType::ImageSet, "some images")
               .run([](NodeContext&) {})
               .build());
  Document d(reg_);
  d.add_node("test.images", {}, "img");
  d.add_node("test.add", {}, "b");
  const LinkCheck c = d.check_link({{"img", "images"}, {"b", "a"}});
  EXPECT_FALSE(c.ok);
  EXPECT_THAT(c.reason, HasSubstr("incompatible types"));
  EXPECT_THAT(c.reason, HasSubstr("images"));
  EXPECT_THAT(c.reason, HasSubstr("value"));
}

TEST_F(DocumentTest, LinkingAnOccupiedInputReplacesItsLinkInOneStep) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  d.add_node("test.const", {}, "c");
  d.add_node("test.add", {}, "b");
  d.connect({{"a", "out"}, {"b", "a"}});
  const LinkCheck c = d.check_link({{"c", "out"}, {"b", "a"}});
  ASSERT_TRUE(c.ok) << c.reason;
  ASSERT_TRUE(c.replaces.has_value());
  EXPECT_EQ(c.replaces->from.node, "a");
  d.connect({{"c", "out"}, {"b", "a"}});
  ASSERT_EQ(d.graph().links.size(), 1u);
  EXPECT_EQ(d.graph().links[0].from.node, "c");
  d.undo();
  ASSERT_EQ(d.graph().links.size(), 1u);
  EXPECT_EQ(d.graph().links[0].from.node, "a");
}

TEST_F(DocumentTest, MultiInputsTakeSeveralLinks) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  d.add_node("test.const", {}, "c");
  d.add_node("test.sum", {}, "s");
  d.connect({{"a", "out"}, {"s", "in"}});
  const LinkCheck c = d.check_link({{"c", "out"}, {"s", "in"}});
  EXPECT_TRUE(c.ok);
  EXPECT_FALSE(c.replaces.has_value());
  d.connect({{"c", "out"}, {"s", "in"}});
  EXPECT_EQ(d.graph().links.size(), 2u);
}

TEST_F(DocumentTest, DeletingNodesDropsTheirLinksUiAndSelection) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  d.add_node("test.add", {}, "b");
  d.connect({{"a", "out"}, {"b", "a"}});
  d.select({"a", "b"});
  d.remove_nodes({"a"});
  EXPECT_EQ(d.graph().nodes.size(), 1u);
  EXPECT_TRUE(d.graph().links.empty());
  EXPECT_FALSE(d.graph().ui.contains("a"));
  EXPECT_EQ(d.selection(), (std::set<std::string>{"b"}));
  d.undo();
  EXPECT_EQ(d.graph().links.size(), 1u);
  EXPECT_TRUE(d.graph().ui.contains("a"));
  EXPECT_THROW(d.remove_nodes({"zz"}), EditError);
}

TEST_F(DocumentTest, ADragIsOneUndoStep) {
  Document d(reg_);
  d.add_node("test.const", {0, 0}, "a");
  for (int i = 0; i < 10; ++i) d.move_nodes({"a"}, {1, 2}, true);
  d.close_merge();
  d.move_nodes({"a"}, {5, 5}, true);
  EXPECT_EQ(d.position("a"), (Vec2{15, 25}));
  d.undo();
  EXPECT_EQ(d.position("a"), (Vec2{10, 20}));
  d.undo();
  EXPECT_EQ(d.position("a"), (Vec2{0, 0}));
  d.set_positions({{"a", {7.6, -3.2}}});
  EXPECT_EQ(d.position("a"), (Vec2{8, -3})) << "positions are whole pixels in the file";
}

TEST_F(DocumentTest, ParamsAreCheckedAgainstTheirSpecAndResetToDefault) {
  Document d(reg_);
  d.add_node("test.add", {}, "b");
  d.set_param("b", "bias", 2.5);
  EXPECT_EQ(d.graph().nodes[0].params["bias"], 2.5);
  EXPECT_THAT(error_of<EditError>([&] { d.set_param("b", "bias", 1e9); }), HasSubstr("range"));
  EXPECT_THAT(error_of<EditError>([&] { d.set_param("b", "nope", 1); }), HasSubstr("nope"));
  EXPECT_THAT(error_of<EditError>([&] { d.set_param("b", "bias", "x"); }), HasSubstr("bias"));
  EXPECT_THAT(error_of<EditError>([&] { d.bind_param("b", "bias", "missing"); }),
              HasSubstr("unknown graph input 'missing'"));
  d.reset_param("b", "bias");
  EXPECT_FALSE(d.graph().nodes[0].params.contains("bias"));
  d.undo();
  EXPECT_EQ(d.graph().nodes[0].params["bias"], 2.5);
}

TEST_F(DocumentTest, GraphInputsBindToParamsAndCannotBeRemovedWhileUsed) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  d.add_input({"v", ParamKind::Float, 3.0, "the value"});
  d.bind_param("a", "value", "v");
  EXPECT_EQ(d.graph().nodes[0].params["value"], (json{{"input", "v"}}));
  EXPECT_THAT(error_of<EditError>([&] { d.remove_input("v"); }), HasSubstr("'a'"));
  d.set_input_value("v", 4.0);
  EXPECT_EQ(d.graph().inputs[0].default_value, 4.0);
  EXPECT_TRUE(d.validate().ok()) << d.validate().summary();
  d.reset_param("a", "value");
  d.remove_input("v");
  EXPECT_TRUE(d.graph().inputs.empty());
}

TEST_F(DocumentTest, PasteRenamesKeepsInternalLinksAndOffsets) {
  Document d(reg_);
  d.add_node("test.const", {0, 0}, "a");
  d.add_node("test.add", {100, 0}, "b");
  d.add_node("test.const", {0, 100}, "c");
  d.connect({{"a", "out"}, {"b", "a"}});
  d.connect({{"c", "out"}, {"b", "b"}});
  d.set_param("a", "value", 7.0);
  const std::string clip = d.copy({"a", "b"});
  const auto added = d.paste(clip, {10, 10});
  EXPECT_EQ(added, (std::vector<std::string>{"a_2", "b_2"}));
  EXPECT_EQ(d.selection(), (std::set<std::string>{"a_2", "b_2"}));
  EXPECT_EQ(d.graph().find_node("a_2")->params["value"], 7.0);
  EXPECT_EQ(d.position("b_2"), (Vec2{110, 10}));
  ASSERT_EQ(d.graph().links.size(), 3u) << "only the link between copied nodes comes along";
  EXPECT_EQ(to_string(d.graph().links[2]), "a_2.out -> b_2.a");
  d.undo();
  EXPECT_EQ(d.graph().nodes.size(), 3u);
  EXPECT_THAT(error_of<EditError>([&] { d.paste("not json", {}); }), HasSubstr("clipboard"));
  EXPECT_EQ(d.duplicate({"c"}).at(0), "c_2");
}

TEST_F(DocumentTest, SaveLoadRoundTripsByteForByte) {
  // A file written by a different formatter keeps its bytes until it is edited.
  const std::string odd =
      "{\"ibrflow_graph\": 1, \"nodes\": {\"a\": {\"type\": \"test.const\", \"version\": 1}},"
      " \"links\": []}\n";
  const fs::path f = tmp_ / "g.json";
  write_file_atomic(f, odd);
  Document d(reg_);
  d.load_file(f);
  EXPECT_FALSE(d.dirty());
  d.save(tmp_ / "copy.json");
  EXPECT_EQ(read_file(tmp_ / "copy.json"), odd);
  d.move_nodes({"a"}, {3, 4});
  EXPECT_TRUE(d.dirty());
  d.save(f);
  EXPECT_FALSE(d.dirty());
  const std::string saved = read_file(f);
  EXPECT_EQ(saved, serialize_graph(parse_graph(saved, "x")));
  Document e(reg_);
  e.load_file(f);
  EXPECT_EQ(e.position("a"), (Vec2{3, 4}));
  e.save(tmp_ / "again.json");
  EXPECT_EQ(read_file(tmp_ / "again.json"), saved);
}

TEST_F(DocumentTest, ShippedGraphsRoundTripThroughTheSerializer) {
  for (const char* name : {"demo.json", "selective_preprocess.json", "selective_ibr.json"}) {
    const fs::path f = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / name;
    const std::string text = read_file(f);
    Document d(reg_);
    d.load_file(f);
    d.move_nodes({d.graph().nodes.at(0).id}, {0, 0});  // an edit: the serializer writes it
    ASSERT_TRUE(d.dirty());
    EXPECT_EQ(d.serialize(), text) << name;
  }
}

TEST_F(DocumentTest, ExportsAreEditedInFileOrderUndoneAndDroppedWithTheirNode) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  d.add_node("test.add", {}, "b");
  d.set_exported("b", true);
  d.set_exported("a", true);
  EXPECT_EQ(d.graph().exports, (std::vector<std::string>{"b", "a"})) << "appended, not sorted";
  const auto rev = d.revision();
  d.set_exported("a", true);
  EXPECT_EQ(d.revision(), rev) << "exporting an exported node is no edit";
  EXPECT_TRUE(d.exported("a"));
  EXPECT_EQ(d.undo_label(), "export a");
  d.undo();
  EXPECT_FALSE(d.exported("a"));
  d.redo();
  d.remove_nodes({"b"});
  EXPECT_EQ(d.graph().exports, (std::vector<std::string>{"a"}));
  EXPECT_TRUE(d.validate().ok()) << d.validate().summary();
  d.set_exported("a", false);
  EXPECT_TRUE(d.graph().exports.empty());
  EXPECT_THAT(error_of<EditError>([&] { d.set_exported("zz", true); }), HasSubstr("zz"));
  d.set_exported("a", true);
  d.save(tmp_ / "e.json");
  EXPECT_EQ(load_graph_file(tmp_ / "e.json").exports, (std::vector<std::string>{"a"}));
}

TEST_F(DocumentTest, LoadingGarbageThrowsAndKeepsTheDocument) {
  Document d(reg_);
  d.add_node("test.const", {}, "a");
  EXPECT_THROW(d.load_text("{oops", "bad.json"), GraphParseError);
  EXPECT_THROW(d.load_file(tmp_ / "missing.json"), GraphParseError);
  EXPECT_EQ(d.graph().nodes.size(), 1u);
}

}  // namespace
}  // namespace ibrflow::editor
