// `ibrflow run-chunk`, `run --chunk-size` and `submit --dry-run`, without a
// cluster: one job against the cache, its exit codes, the job scripts and
// dependency chain a submission would send, and a clear error where SLURM's
// commands are missing. (The real cluster: tests/slurm/slurm_e2e.sh.)
#include "cli_harness.h"

namespace ibrflow::clitest {
namespace {

using ::testing::HasSubstr;

constexpr const char* kItems = R"({"ibrflow_graph": 1, "id": "items",
  "nodes": {"n": {"type": "test.const", "params": {"value": 7}},
            "sq": {"type": "test.items"},
            "plus": {"type": "test.add", "version": 2, "params": {"bias": 1}}},
  "links": ["n.out -> sq.n", "sq.out -> plus.a"]})";

class Jobs : public CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    write("g.json", kItems);
  }
  Result job(const std::string& args) const { return cli("run-chunk g.json --cache " + quote(cache()) + " " + args); }
};

TEST_F(Jobs, RunChunkRunsOneJobAndSaysWhatIsMissing) {
  const Result early = job("--node sq --chunk 0");
  EXPECT_EQ(early.code, 6) << early.err;
  EXPECT_THAT(early.err, HasSubstr("needs upstream node 'n'"));
  ASSERT_EQ(job("--node n").code, 0);
  EXPECT_EQ(job("--node sq --merge").code, 6) << "no chunk yet";
  for (int i = 0; i < 3; ++i) ASSERT_EQ(job("--node sq --chunk " + std::to_string(i)).code, 0);
  const Result past = job("--node sq --chunk 9 --json");
  EXPECT_EQ(past.code, 0);
  EXPECT_THAT(past.out_json().at("note").get<std::string>(), HasSubstr("nothing to do"));
  const Result again = job("--node sq --chunk 1 --json");
  EXPECT_EQ(again.out_json().at("state"), "cached");
  ASSERT_EQ(job("--node sq --merge").code, 0);
  ASSERT_EQ(job("--node plus").code, 0);
  EXPECT_EQ(job("--node n --chunk 0").code, 1) << "not chunked";
  EXPECT_EQ(job("--node ghost").code, 1);
  EXPECT_EQ(job("--node sq --chunk 0 --merge").code, 1);
  // The graph run finds it all; the whole run on a fresh cache gives the same value.
  const json r = run_json("g.json");
  EXPECT_TRUE(node_ids(r, false).empty()) << r.dump(2);
  EXPECT_EQ(json::parse(read_text(dir() / "out/items/plus/out/value.json")).at("value"), 92);
}

TEST_F(Jobs, RunWithAChunkSizeGivesTheWholeRunsResult) {
  const json r = run_json("g.json", "--chunk-size 2");
  EXPECT_EQ(json::parse(read_text(dir() / "out/items/plus/out/value.json")).at("value"), 92);
  EXPECT_EQ(cli("run g.json --cache " + quote(dir() / "c2") + " --chunk-size -1").code, 1);
}

TEST_F(Jobs, DryRunPrintsTheJobsAndTheirChainWithoutACluster) {
  // Nothing computed: the chunks of sq wait for n, so a continuation plans them.
  const Result first = cli("submit g.json --engine slurm --dry-run --cache " + quote(cache()), "PATH=/nonexistent");
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_THAT(first.out, HasSubstr("# job n: sbatch --parsable"));
  EXPECT_THAT(first.out, HasSubstr("--dependency=afterok:<n> --kill-on-invalid-dep=yes"));
  EXPECT_THAT(first.out, HasSubstr("# planned when their inputs are computed (by job continue-1): [\"sq\",\"plus\"]"));
  EXPECT_THAT(first.out, HasSubstr("run-chunk"));
  EXPECT_THAT(first.out, HasSubstr("#SBATCH --cpus-per-task="));
  // With n computed, the chunks are a job array, then the merge, then plus.
  ASSERT_EQ(job("--node n").code, 0);
  ASSERT_EQ(job("--node sq --chunk 1").code, 0);
  const Result second = cli("submit g.json --dry-run --cache " + quote(cache()));
  ASSERT_EQ(second.code, 0) << second.err;
  EXPECT_THAT(second.out, HasSubstr("already cached: [\"n\"]"));
  EXPECT_THAT(second.out, HasSubstr("#SBATCH --array=0,2")) << "chunk 1 is cached";
  EXPECT_THAT(second.out, HasSubstr("'--chunk' \"$SLURM_ARRAY_TASK_ID\""));
  EXPECT_THAT(second.out, HasSubstr("# job sq.merge: sbatch --parsable --dependency=afterok:<sq.chunks>"));
  EXPECT_THAT(second.out, HasSubstr("# job plus: sbatch --parsable --dependency=afterok:<sq.merge>"));
  EXPECT_THAT(second.out, ::testing::Not(HasSubstr("continue-")));
}

// pp has sq's items (Chunking::same_items_as): its chunks are planned with
// sq's, waiting for sq's merge and for e, not in a round after sq has run.
constexpr const char* kSameItems = R"({"ibrflow_graph": 1, "id": "same",
  "nodes": {"n": {"type": "test.const", "params": {"value": 7}},
            "sq": {"type": "test.items"},
            "e": {"type": "test.add", "version": 2},
            "pp": {"type": "test.items_plus"}},
  "links": ["n.out -> sq.n", "n.out -> e.a", "sq.out -> pp.in", "e.out -> pp.extra"]})";

TEST_F(Jobs, ANodeWithAnUpstreamNodesItemsIsPlannedInItsRound) {
  write("same.json", kSameItems);
  ASSERT_EQ(cli("run-chunk same.json --node n --cache " + quote(cache())).code, 0);
  const Result r = cli("submit same.json --dry-run --cache " + quote(cache()));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("# job pp.chunks: sbatch --parsable --dependency=afterok:<sq.merge>:<e>"));
  EXPECT_THAT(r.out, HasSubstr("# job pp.merge: sbatch --parsable --dependency=afterok:<pp.chunks>"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("continue-")));
  // The jobs in that order give the whole run's value: (i^2 + 1 + 7) over 7 items.
  for (const std::string j :
       {"--node sq --chunk 0", "--node sq --chunk 1", "--node sq --chunk 2", "--node sq --merge", "--node e",
        "--node pp --chunk 0", "--node pp --chunk 1", "--node pp --chunk 2", "--node pp --merge"})
    ASSERT_EQ(cli("run-chunk same.json --cache " + quote(cache()) + " " + j).code, 0) << j;
  const Result whole = cli("run same.json --json --cache " + quote(dir() / "whole"));
  ASSERT_EQ(whole.code, 0) << whole.err;
  EXPECT_FALSE(node_ids(whole.out_json(), false).empty());
  EXPECT_EQ(json::parse(read_text(dir() / "out/same/pp/out/value.json")).at("value"), 147);
  const json chunked = run_json("same.json");
  EXPECT_TRUE(node_ids(chunked, false).empty()) << "every job was cached: " << chunked.dump(2);
  EXPECT_EQ(json::parse(read_text(dir() / "out/same/pp/out/value.json")).at("value"), 147);
}

// A renderer's job asks for a GPU only where the cluster has one: sinfo
// and sbatch are stand-ins here, printing what SLURM's would.
constexpr const char* kGpu = R"({"ibrflow_graph": 1, "id": "gpu",
  "nodes": {"n": {"type": "test.const", "params": {"value": 7}},
            "r": {"type": "test.gpu"}},
  "links": ["n.out -> r.a"]})";

TEST_F(Jobs, ARenderJobAsksForAGpuOnlyWhereTheClusterHasOne) {
  write("gpu.json", kGpu);
  ASSERT_EQ(cli("run-chunk gpu.json --node n --cache " + quote(cache())).code, 0);
  const Result dry = cli("submit gpu.json --dry-run --cache " + quote(cache()), "PATH=/nonexistent");
  ASSERT_EQ(dry.code, 0) << dry.err;
  EXPECT_THAT(dry.out, HasSubstr("#SBATCH --gres=gpu:1"));
  EXPECT_THAT(dry.out, HasSubstr("# 1 job asks for a GPU (--gpus auto: kept if the cluster has one"));
  const Result no = cli("submit gpu.json --dry-run --gpus no --cache " + quote(cache()));
  ASSERT_EQ(no.code, 0) << no.err;
  EXPECT_THAT(no.out, ::testing::Not(HasSubstr("--gres")));
  EXPECT_THAT(no.out, HasSubstr("--gpus no, so they render on the CPU (EGL)"));
  EXPECT_NE(cli("submit gpu.json --dry-run --gpus maybe --cache " + quote(cache())).code, 0);

  const fs::path bin = dir() / "fake-slurm";
  fs::create_directories(bin);
  write("fake-slurm/sbatch", "#!/bin/sh\necho 42\n");
  auto submit_with = [&](const std::string& sinfo, const std::string& sub) {
    write("fake-slurm/sinfo", "#!/bin/sh\n" + sinfo + "\n");
    for (const char* f : {"sbatch", "sinfo"})
      fs::permissions(bin / f, fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
    return cli("submit gpu.json --cache " + quote(cache()) + " --dir " + quote(dir() / sub),
               "PATH=" + bin.string() + ":/usr/bin:/bin");
  };
  const Result none = submit_with("echo '(null)'", "s1");
  ASSERT_EQ(none.code, 0) << none.err;
  EXPECT_THAT(none.err, HasSubstr("the cluster has no GPU (sinfo lists no gpu GRES)"));
  EXPECT_THAT(read_text(dir() / "s1" / "jobs" / "r.sh"), ::testing::Not(HasSubstr("--gres")));
  const Result some = submit_with("echo '(null)'; echo 'gpu:a100:4(S:0-1)'", "s2");
  ASSERT_EQ(some.code, 0) << some.err;
  EXPECT_THAT(read_text(dir() / "s2" / "jobs" / "r.sh"), HasSubstr("#SBATCH --gres=gpu:1"));
  const Result down = submit_with("echo 'Unable to contact slurm controller' >&2; exit 1", "s3");
  EXPECT_EQ(down.code, 7) << down.err;
  EXPECT_THAT(down.err, HasSubstr("sinfo failed (exit 1): Unable to contact slurm controller"));
  EXPECT_THAT(down.err, HasSubstr("--gpus yes or --gpus no skips the check"));
  EXPECT_FALSE(fs::exists(dir() / "s3" / "submission.json")) << "a refused submission left a record";

  const json d = cli("describe test.gpu --json").out_json();
  EXPECT_EQ(d.at("resources").at("gpus"), 1);
  EXPECT_THAT(cli("describe test.gpu").out, HasSubstr("cluster job: 1 CPU, 1 GB, 5 min, 1 GPU"));
}

TEST_F(Jobs, WithoutSlurmSubmitNamesSbatchAndStatusItsSubmission) {
  const Result r =
      cli("submit g.json --cache " + quote(cache()) + " --dir " + quote(dir() / "sub"), "PATH=/nonexistent");
  EXPECT_EQ(r.code, 7) << r.err;
  EXPECT_THAT(r.err, HasSubstr("sbatch is not on PATH"));
  EXPECT_THAT(r.err, HasSubstr("slurm-client"));
  EXPECT_TRUE(fs::exists(dir() / "sub" / "jobs" / "n.sh")) << "the script is kept for a look";
  EXPECT_EQ(cli("submit g.json --engine pbs --cache " + quote(cache())).code, 1);
  const Result none = cli("status " + quote(dir() / "nothing"));
  EXPECT_EQ(none.code, 1);
  EXPECT_THAT(none.err, HasSubstr("cannot read submission"));
}

}  // namespace
}  // namespace ibrflow::clitest
