#include "ibrflow/cache.h"
#include "ibrflow/fsutil.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>

using namespace ibrflow;

namespace {

// Commits an entry with one Value output holding `text`.
std::map<std::string, Artifact> put(Cache& c, const std::string& key, const std::string& text, bool replace = false) {
  const auto staging = c.make_staging("t.node", key);
  ArtifactWriter w(staging / "outputs" / "out", DataType::Value);
  w.write_text("value.json", text);
  w.finish();
  return c.commit(staging, "t.node", key, json::object(), replace);
}

double now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

}  // namespace

TEST(Artifact, ManifestListsFilesAndVerifyCatchesChanges) {
  test::TempDir t;
  ArtifactWriter w(t / "a", DataType::ImageSet);
  w.write_text("images.json", "{}");
  w.write_text("sub/0000.png", "pixels");
  w.meta()["count"] = 1;
  Artifact a = w.finish();
  EXPECT_EQ(a.type(), DataType::ImageSet);
  EXPECT_TRUE(a.has_file("sub/0000.png"));
  EXPECT_EQ(a.meta().at("count"), 1);
  EXPECT_FALSE(a.verify());
  write_file_atomic(t / "a" / "sub" / "0000.png", "pixelz");  // same size, other bytes
  ASSERT_TRUE(a.verify());
  EXPECT_NE(a.verify()->find("checksum"), std::string::npos);
  std::filesystem::remove(t / "a" / "sub" / "0000.png");
  EXPECT_NE(a.verify()->find("missing"), std::string::npos);
  EXPECT_THROW(w.path("../escape"), std::invalid_argument);
  EXPECT_THROW(Artifact::open(t / "nowhere"), std::runtime_error);
}

// Merges share their chunks' bytes where they can (one cache, one file
// system) and copy where they cannot.
TEST(Fsutil, FilesAreLinkedOnOneFileSystemAndCopiedAcrossThem) {
  test::TempDir tmp;
  write_file_atomic(tmp / "a.bin", "chunk bytes");
  link_or_copy_file(tmp / "a.bin", tmp / "b.bin");
  EXPECT_EQ(read_file(tmp / "b.bin"), "chunk bytes");
  EXPECT_EQ(std::filesystem::hard_link_count(tmp / "a.bin"), 2u);
  write_file_atomic(tmp / "c.bin", "old");
  link_or_copy_file(tmp / "a.bin", tmp / "c.bin");  // an existing target is replaced
  EXPECT_EQ(read_file(tmp / "c.bin"), "chunk bytes");
  if (std::filesystem::is_directory("/dev/shm")) {  // tmpfs: another file system than the temp folder's
    const auto other = std::filesystem::path("/dev/shm") / unique_name("ibrflow-link-test");
    link_or_copy_file(tmp / "a.bin", other);
    EXPECT_EQ(read_file(other), "chunk bytes");
    EXPECT_EQ(std::filesystem::hard_link_count(other), 1u);
    std::filesystem::remove(other);
  }
  EXPECT_THROW(link_or_copy_file(tmp / "missing", tmp / "d.bin"), std::filesystem::filesystem_error);
}

// A linked file keeps its source's manifest line without being read: the
// source's hash is made wrong here, and the link still carries it. A file
// replaced after its link is hashed for what it holds.
TEST(Artifact, ALinkedFileTakesItsSourcesHashUnlessItChangedAfterTheLink) {
  test::TempDir t;
  ArtifactWriter src(t / "src", DataType::Value);
  src.write_text("big.bin", "chunk bytes");
  src.finish();
  json m = json::parse(read_file(t / "src" / "manifest.json"));
  const std::string wrong(64, 'a');
  m["files"]["big.bin"]["sha256"] = wrong;
  write_file_atomic(t / "src" / "manifest.json", m.dump(2) + "\n");
  const Artifact from = Artifact::open(t / "src");

  ArtifactWriter kept(t / "kept", DataType::Value);
  kept.link("sub/0001.bin", from, "big.bin");
  EXPECT_EQ(kept.finish().files().at("sub/0001.bin").second, wrong) << "a linked file was hashed again";
  EXPECT_EQ(std::filesystem::hard_link_count(t / "src" / "big.bin"), 2u);

  ArtifactWriter changed(t / "changed", DataType::Value);
  changed.link("0001.bin", from, "big.bin");
  write_file_atomic(t / "changed" / "0001.bin", "other bytes");
  const Artifact c = changed.finish();
  EXPECT_NE(c.files().at("0001.bin").second, wrong);
  EXPECT_FALSE(c.verify()) << *c.verify();
  EXPECT_EQ(read_file(t / "src" / "big.bin"), "chunk bytes") << "the source was written through its link";
}

// A commit trusts its writer's hashes of files unchanged since: the manifest
// is made wrong after finish(), and the commit still takes the entry without
// reading it. A file written after finish() is verified in full, and caught.
TEST(Cache, ACommitStampsWhatItsWriterHashedAndChecksWhatChangedSince) {
  test::TempDir t;
  Cache c(t / "cache");
  {
    const auto staging = c.make_staging("t.node", "k1");
    ArtifactWriter w(staging / "outputs" / "out", DataType::Value);
    w.write_text("value.json", "{\"value\": 1}");
    w.finish();
    json m = json::parse(read_file(staging / "outputs" / "out" / "manifest.json"));
    m["files"]["value.json"]["sha256"] = std::string(64, 'b');
    write_file_atomic(staging / "outputs" / "out" / "manifest.json", m.dump(2) + "\n");
    EXPECT_NO_THROW(c.commit(staging, "t.node", "k1", json::object(), false, {{"out", w.hashed_stamps()}}));
    EXPECT_TRUE(json::parse(read_file(c.entry_dir("t.node", "k1") / "verified.json")).contains("out"));
  }
  {
    const auto staging = c.make_staging("t.node", "k2");
    ArtifactWriter w(staging / "outputs" / "out", DataType::Value);
    w.write_text("value.json", "{\"value\": 1}");
    w.finish();
    write_file_atomic(staging / "outputs" / "out" / "value.json", "{\"value\": 9}");
    try {
      c.commit(staging, "t.node", "k2", json::object(), false, {{"out", w.hashed_stamps()}});
      ADD_FAILURE() << "a file changed after its hash was committed";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("did not verify"), std::string::npos) << e.what();
    }
  }
}

TEST(Cache, CommitThenLookupHits) {
  test::TempDir t;
  Cache c(t / "cache");
  put(c, "k1", "{\"value\": 1}");
  auto hit = c.lookup("t.node", "k1");
  ASSERT_TRUE(hit);
  EXPECT_EQ(read_file(hit->at("out").file("value.json")), "{\"value\": 1}");
  std::string why;
  EXPECT_FALSE(c.lookup("t.node", "k2", &why));
  EXPECT_EQ(why, "not cached");
}

// A hit hashes the files once and stamps their stat; a file rewritten in
// place at the same size (same inode, new ctime) is hashed again and caught.
TEST(Cache, AVerifiedEntryIsStampedAndARewriteInPlaceIsStillCaught) {
  test::TempDir t;
  Cache c(t / "cache");
  put(c, "k1", "{\"value\": 1}");
  ASSERT_TRUE(c.lookup("t.node", "k1"));
  const auto dir = c.entry_dir("t.node", "k1");
  const json stamps = json::parse(read_file(dir / "verified.json"));
  ASSERT_TRUE(stamps.contains("out")) << stamps.dump();
  EXPECT_TRUE(c.lookup("t.node", "k1")) << "a stamped entry still hits";
  {
    std::ofstream f(dir / "outputs" / "out" / "value.json", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(10);
    f << '9';
  }
  std::string why;
  EXPECT_FALSE(c.lookup("t.node", "k1", &why));
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
}

TEST(Cache, CorruptOrPartialEntriesAreDiscarded) {
  test::TempDir t;
  Cache c(t / "cache");
  put(c, "k1", "{\"value\": 1}");
  const auto dir = c.entry_dir("t.node", "k1");
  write_file_atomic(dir / "outputs" / "out" / "value.json", "{\"value\": 9}");
  std::string why;
  EXPECT_FALSE(c.lookup("t.node", "k1", &why));
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
  EXPECT_FALSE(std::filesystem::exists(dir)) << "corrupt entry left in place";

  put(c, "k2", "x");
  write_file_atomic(c.entry_dir("t.node", "k2") / "entry.json", "{trunc");
  EXPECT_FALSE(c.lookup("t.node", "k2", &why));
  EXPECT_NE(why.find("corrupt entry.json"), std::string::npos) << why;

  // A folder without entry.json (a crash mid-commit) is never used.
  std::filesystem::create_directories(c.entry_dir("t.node", "k3") / "outputs");
  EXPECT_FALSE(c.lookup("t.node", "k3"));
  EXPECT_FALSE(std::filesystem::exists(c.entry_dir("t.node", "k3")));
}

TEST(Cache, CommitOfAnExistingKeyKeepsTheValidEntry) {
  test::TempDir t;
  Cache c(t / "cache");
  put(c, "k", "first");
  auto second = put(c, "k", "second");
  EXPECT_EQ(read_file(second.at("out").file("value.json")), "first");
  int staged = 0;
  for (const auto& e : std::filesystem::directory_iterator(t / "cache" / ".staging")) (void)e, ++staged;
  EXPECT_EQ(staged, 0);
}

// A forced recompute must win over the entry it was forced past; keeping the
// old one made `--force` silently return stale outputs.
TEST(Cache, ReplacingCommitSupersedesTheExistingEntry) {
  test::TempDir t;
  Cache c(t / "cache");
  put(c, "k", "first");
  auto forced = put(c, "k", "second", true);
  EXPECT_EQ(read_file(forced.at("out").file("value.json")), "second");
  auto hit = c.lookup("t.node", "k");
  ASSERT_TRUE(hit);
  EXPECT_EQ(read_file(hit->at("out").file("value.json")), "second");
  for (const char* aside : {".staging", ".trash"}) {
    if (std::filesystem::exists(t / "cache" / aside)) {
      EXPECT_TRUE(std::filesystem::is_empty(t / "cache" / aside)) << aside;
    }
  }
}

TEST(Cache, StagingOfDeadRunsIsCleaned) {
  test::TempDir t;
  Cache c(t / "cache");
  const auto mine = c.make_staging("t.node", "0123456789abcdef0123");
  std::filesystem::create_directories(t / "cache" / ".staging" / "t.node-0123456789abcdef-999999999-0-abc");
  c.clean_staging();
  EXPECT_TRUE(std::filesystem::exists(mine));
  EXPECT_FALSE(std::filesystem::exists(t / "cache" / ".staging" / "t.node-0123456789abcdef-999999999-0-abc"));
}

TEST(Lease, LiveLeaseLocksAndIsReleased) {
  test::TempDir t;
  {
    Lease a(t.path());
    auto info = Lease::read(t.path());
    ASSERT_TRUE(info);
    EXPECT_EQ(info->pid, ::getpid());
    try {
      Lease b(t.path());
      FAIL() << "second lease taken while the first is live";
    } catch (const CacheLocked& e) {
      EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos);
      EXPECT_NE(std::string(e.what()).find("--force-unlock"), std::string::npos);
    }
    Lease forced(t.path(), true);  // --force-unlock
  }
  EXPECT_FALSE(std::filesystem::exists(t / "lease.json"));
}

TEST(Lease, LeaseOfACrashedRunIsTakenOver) {
  test::TempDir t;
  // A process that has exited: its pid is free.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  write_file_atomic(t / "lease.json", json{{"pid", child}, {"host", host_name()}, {"heartbeat", now()}}.dump());
  EXPECT_NO_THROW(Lease l(t.path()));
  // Another host's lease with an old heartbeat is stale too.
  write_file_atomic(t / "lease.json", json{{"pid", 1}, {"host", "elsewhere"}, {"heartbeat", now() - 3600}}.dump());
  EXPECT_NO_THROW(Lease l(t.path()));
  // ...but a fresh one from another host is respected.
  write_file_atomic(t / "lease.json", json{{"pid", 1}, {"host", "elsewhere"}, {"heartbeat", now()}}.dump());
  EXPECT_THROW(Lease l(t.path()), CacheLocked);
}
