// ibr.eval.plane_depth: on the street, the facades' planes are right and
// cover them; scored against another street's truth they are not; views the
// truth lacks are refused by name.
#include "errors_street.h"

#include "ibrflow/data/metrics.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using test::link;
using test::node;

TEST(PlaneDepth, TheStreetsFacadesAreRightAndAnotherStreetsTruthIsNot) {
  test::ErrorsStreet s;
  depth_errors::register_plane_depth_eval_node(s.rt.registry());
  Graph g = s.graph();
  g.nodes.push_back(node("other", "ibr.scene.synthetic",
                         {{"views", 10}, {"heldout_every", 5}, {"width", 320}, {"height", 240}, {"seed", 7}}));
  g.nodes.push_back(node("depth", "ibr.eval.plane_depth"));
  g.nodes.push_back(node("wrong", "ibr.eval.plane_depth"));
  for (const char* l :
       {"street.scene -> depth.scene", "slic.superpixels -> depth.superpixels", "planes.planes -> depth.planes",
        "street.truth -> depth.truth", "street.scene -> wrong.scene", "slic.superpixels -> wrong.superpixels",
        "planes.planes -> wrong.planes", "other.truth -> wrong.truth"})
    g.links.push_back(link(l));
  const RunResult r = s.rt.run(g, {"depth", "wrong"});
  ASSERT_TRUE(r.ok()) << (r.find("depth") ? r.find("depth")->error : "");
  const data::Metrics m = data::read_metrics(s.rt.output(r, "depth", "metrics"));
  const data::Metrics w = data::read_metrics(s.rt.output(r, "wrong", "metrics"));
  for (const char* k : {"facade_within", "ground_within", "all_within", "facade_covered"})
    std::printf("%s: %.3f (against another street's truth %.3f)\n", k, *m.get(k), w.get(k).value_or(-1));
  EXPECT_GT(*m.get("facade_within"), 0.85);
  EXPECT_GT(*m.get("facade_covered"), 0.95);
  EXPECT_LT(*w.get("all_within"), *m.get("all_within") - 0.1) << "the score follows the truth";
  EXPECT_EQ(*m.get("views"), 8);
  const auto* t = m.find_table("materials");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->rows.back().front(), "all");
  const json meta = s.rt.output(r, "depth", "metrics").meta().at("plane_depth");
  EXPECT_EQ(meta.at("facade_within").get<double>(), *m.get("facade_within"));
}
