// The streamed district (ibr.scene.district) and the windowed MVS it uses:
// with a window over every view the stream gives simulate_mvs's points; the
// district's blocks lie 40 m apart with the street's views in each.
#include "fixture.h"

#include "ibrflow/data/npy.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/scene_synthetic/nodes.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

using namespace ibrflow;
using namespace ibrflow::scene_synthetic;

namespace {

std::vector<ViewRender> train_renders(const Generated& g) {
  std::vector<ViewRender> out;
  for (int i : g.train_views) out.push_back(g.renders[static_cast<std::size_t>(i)]);
  return out;
}

MvsResult streamed(const Generated& g, int window, std::size_t* most_held = nullptr) {
  StreamingMvs s(fixture::small_mvs(), window);
  const auto renders = train_renders(g);
  std::size_t held = 0;
  for (std::size_t i = 0; i < renders.size(); ++i) {
    s.add(g.train.cameras[i], renders[i]);
    held = std::max(held, s.held());
  }
  s.finish();
  if (most_held) *most_held = held;
  return s.result();
}

// 3 blocks of 10 views (2 and 7 of each held out), 64x48.
Graph small_district(const ibrflow::test::Runtime& rt) {
  Graph g;
  g.id = "district";
  g.base_dir = rt.dir();
  g.nodes.push_back(ibrflow::test::node(
      "d", "ibr.scene.district",
      {{"blocks", 3}, {"views", 10}, {"heldout_every", 5}, {"width", 64}, {"height", 48}, {"mvs_samples", 0.05}}));
  return g;
}

}  // namespace

TEST(StreamingMvs, AWindowOverEveryViewGivesTheWholeMatch) {
  const Generated& g = fixture::small_scene();
  const MvsResult whole = simulate_mvs(g.train.cameras, train_renders(g), fixture::small_mvs());
  const MvsResult s = streamed(g, static_cast<int>(g.train.cameras.size()));
  ASSERT_EQ(s.points.size(), whole.points.size());
  for (std::size_t i = 0; i < whole.points.size(); ++i) {
    EXPECT_EQ(s.points[i].X, whole.points[i].X) << i;
    ASSERT_EQ(s.points[i].track.size(), whole.points[i].track.size()) << i;
    for (std::size_t k = 0; k < whole.points[i].track.size(); ++k)
      EXPECT_EQ(s.points[i].track[k].view, whole.points[i].track[k].view);
    EXPECT_EQ(s.reference[i], whole.reference[i]);
  }
}

TEST(StreamingMvs, ANarrowWindowHoldsFewRendersAndTracksStayInIt) {
  const Generated& g = fixture::small_scene();
  std::size_t held = 0;
  const MvsResult s = streamed(g, 2, &held);
  EXPECT_LE(held, 5u) << "2 window + 1 renders at most";
  ASSERT_GT(s.points.size(), 100u);
  for (std::size_t i = 0; i < s.points.size(); ++i)
    for (const auto& o : s.points[i].track) EXPECT_LE(std::abs(o.view - s.reference[i]), 2) << i;
  const MvsResult whole = simulate_mvs(g.train.cameras, train_renders(g), fixture::small_mvs());
  EXPECT_LE(s.points.size(), whole.points.size()) << "fewer views to match can only keep fewer points";
  EXPECT_GT(s.points.size(), whole.points.size() / 2) << "neighbours see most of what a view sees";
  EXPECT_THROW(StreamingMvs(fixture::small_mvs(), 0), std::invalid_argument);
  StreamingMvs none(fixture::small_mvs(), 2);
  EXPECT_THROW(none.finish(), NodeError) << "no views: fewer than min_views";
}

TEST(District, BlocksLieAlongXWithTheStreetsViewsInEach) {
  ibrflow::test::Runtime rt;
  register_scene_synthetic_nodes(rt.registry());
  const Graph g = small_district(rt);
  const RunResult r = rt.run(g);
  ASSERT_TRUE(r.ok()) << r.nodes[0].error;
  const data::Scene train = data::read_scene(rt.output(r, "d", "scene"));
  const data::Scene held = data::read_scene(rt.output(r, "d", "heldout"));
  EXPECT_EQ(train.cameras.size(), 24u);  // per block views 2 and 7 are held out
  EXPECT_EQ(held.cameras.size(), 6u);
  EXPECT_EQ(train.cameras[0].name, "view_0000");
  EXPECT_EQ(held.cameras.back().name, "view_0027");
  // Block b's cameras walk x in [-6, 6] + 40 b.
  for (const auto& c : train.cameras) {
    const int k = std::stoi(c.name.substr(5));
    const double x = c.centre().x() - 40.0 * (k / 10);
    EXPECT_GT(x, -6.5) << c.name;
    EXPECT_LT(x, 6.5) << c.name;
  }
  ASSERT_GT(train.points.size(), 100u);
  // Points lie in the block of their reference view.
  const data::NpyArray labels = data::read_npy(rt.output(r, "d", "scene").file("mvs_points.npy"));
  std::size_t in_block = 0;
  for (std::size_t i = 0; i < train.points.size(); ++i) {
    const int ref = labels.as<std::int32_t>()[3 * i + 2];
    const double cx = train.cameras[static_cast<std::size_t>(ref)].centre().x();
    in_block += std::abs(train.points[i].X.x() - cx) < 20;
  }
  EXPECT_GT(in_block, train.points.size() * 95 / 100);
  const data::Truth truth = data::read_truth(rt.output(r, "d", "truth"), data::TruthParts::materials_only());
  EXPECT_EQ(truth.views.size(), 30u);
}

// Chunks of 7 views cut blocks (10 views) and MVS windows (4 either side):
// each chunk renders its references' neighbours, and the merge gives the
// whole run's files, meta included.
TEST(District, ChunksOfViewsMergeIntoTheWholeRunsOutputs) {
  ibrflow::test::Runtime rt;
  register_scene_synthetic_nodes(rt.registry());
  const Graph g = small_district(rt);
  const RunResult whole = rt.run(g);
  ASSERT_TRUE(whole.ok()) << whole.nodes[0].error;
  Cache cache(rt.dir() / "chunked");
  RunOptions o;
  o.chunk_size = 7;
  const RunResult split = Executor(rt.registry(), cache).run(g, o);
  ASSERT_TRUE(split.ok()) << split.find("d")->error;
  for (const char* port : {"scene", "heldout", "truth"}) {
    const Artifact a = Artifact::open(whole.find("d")->outputs.at(port)),
                   b = Artifact::open(split.find("d")->outputs.at(port));
    EXPECT_EQ(a.files(), b.files()) << port;
    json ma = a.meta(), mb = b.meta();
    ma.erase("producer"), mb.erase("producer");
    EXPECT_EQ(ma, mb) << port;
    EXPECT_EQ(b.meta().at("producer").at("chunks").at("count"), 5) << port;
  }
  ASSERT_GT(data::read_scene(Artifact::open(split.find("d")->outputs.at("scene"))).points.size(), 100u);
}

TEST(StreamingMvs, AChunksReferencesAreTheirShareOfTheWholeRun) {
  const Generated& g = fixture::small_scene();
  const auto renders = train_renders(g);
  const int n = static_cast<int>(renders.size()), w = 2;
  const MvsResult whole = streamed(g, w);
  MvsResult joined;
  for (int from = 0; from < n; from += 3) {
    const int to = std::min(n, from + 3), lo = std::max(0, from - w), hi = std::min(n, to + w);
    StreamingMvs s(fixture::small_mvs(), w, lo, from, to);
    for (int i = lo; i < hi; ++i)
      s.add(g.train.cameras[static_cast<std::size_t>(i)], renders[static_cast<std::size_t>(i)]);
    s.finish();
    for (std::size_t i = 0; i < s.result().points.size(); ++i) {
      joined.points.push_back(s.result().points[i]);
      joined.reference.push_back(s.result().reference[i]);
    }
  }
  ASSERT_EQ(joined.points.size(), whole.points.size());
  for (std::size_t i = 0; i < whole.points.size(); ++i) {
    EXPECT_EQ(joined.points[i].X, whole.points[i].X) << i;
    EXPECT_EQ(joined.reference[i], whole.reference[i]) << i;
    ASSERT_EQ(joined.points[i].track.size(), whole.points[i].track.size()) << i;
    for (std::size_t k = 0; k < whole.points[i].track.size(); ++k)
      EXPECT_EQ(joined.points[i].track[k].view, whole.points[i].track[k].view) << i;
  }
  EXPECT_THROW(StreamingMvs(fixture::small_mvs(), w, 3, 2, 4), std::invalid_argument)
      << "references before the first view";
}
