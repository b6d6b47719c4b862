// 8000 x 6000 images where a node would make them: refused with a message
// naming the param and the limit, before any pixel is allocated. (1 x 1
// images through the whole chain: chain_test.cpp, OnePixelImages.)
#include "ibrflow/image/nodes.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow_test/runtime.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace ibrflow;
using ::testing::HasSubstr;

namespace {

// The message a one-node graph is refused or fails with ("" when it ran).
std::string refusal(test::Runtime& rt, const std::string& type, json params) {
  Graph g;
  g.id = "size";
  g.base_dir = rt.dir();
  g.nodes = {test::node("n", type, std::move(params))};
  try {
    const RunResult r = rt.run(g);
    const NodeStats* s = r.find("n");
    return s && s->state == NodeState::Failed ? s->error : std::string();
  } catch (const GraphInvalid& e) {
    return e.what();
  }
}

TEST(Sizes, SyntheticSceneOf8000x6000IsRefusedByItsSizeLimit) {
  test::Runtime rt;
  register_scene_synthetic_nodes(rt.registry());
  const std::string e = refusal(rt, "ibr.scene.synthetic", {{"width", 8000}, {"height", 6000}, {"views", 10}});
  EXPECT_THAT(e, HasSubstr("width"));
  EXPECT_THAT(e, HasSubstr("8000"));
  EXPECT_THAT(e, HasSubstr("4096"));
}

TEST(Sizes, PatternImagesOver256MPixelAreRefusedByThePixelBudget) {
  test::Runtime rt;
  register_image_nodes(rt.registry());
  const std::string e = refusal(rt, "ibr.image.pattern", {{"count", 8}, {"width", 8000}, {"height", 6000}});
  EXPECT_THAT(e, HasSubstr("8 images of 8000x6000 are 384 MPixel"));
  EXPECT_THAT(e, HasSubstr("limit of 256 MPixel"));
  EXPECT_THAT(e, HasSubstr("'count'"));
}

}  // namespace
