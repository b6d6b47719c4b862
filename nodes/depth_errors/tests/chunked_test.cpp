// The selective preprocessing chunked over the views (ibrflow run
// --chunk-size, cluster job arrays): superpixels, samples, synthesis and
// planes equal the whole run's file for file, meta included. Here because
// this street fixture has the whole chain.
#include "errors_street.h"

#include <gtest/gtest.h>

using namespace ibrflow;

TEST(Chunked, ThePreprocessingSplitIntoChunksEqualsTheWholeRun) {
  test::ErrorsStreet s;
  const Graph g = s.graph();
  const std::vector<std::string> to = {"planes"};
  const RunResult whole = s.rt.run(g, to);
  ASSERT_TRUE(whole.ok());
  Cache cache(s.rt.dir() / "chunked");
  RunOptions o;
  o.targets = to;
  o.chunk_size = 3;  // 8 training views: chunks of 3, 3 and 2
  const RunResult split = Executor(s.rt.registry(), cache).run(g, o);
  ASSERT_TRUE(split.ok()) << split.find("planes")->error;
  for (const auto& [n, port] : {std::pair{"slic", "superpixels"}, std::pair{"samples", "depth_samples"},
                                std::pair{"synthesis", "depth_samples"}, std::pair{"planes", "planes"}}) {
    const Artifact a = Artifact::open(whole.find(n)->outputs.at(port)),
                   b = Artifact::open(split.find(n)->outputs.at(port));
    EXPECT_EQ(a.files(), b.files()) << n;
    json ma = a.meta(), mb = b.meta();
    ma.erase("producer"), mb.erase("producer");
    EXPECT_EQ(ma, mb) << n;
    EXPECT_EQ(b.meta().at("producer").at("chunks").at("count"), 3) << n;
  }
}
