#include "ibrflow/fsutil.h"
#include "ibrflow/hash.h"
#include "test_util.h"

#include <gtest/gtest.h>

using namespace ibrflow;

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  // One million 'a', fed in uneven chunks to exercise the block buffer.
  Sha256 h;
  const std::string chunk(997, 'a');
  std::size_t left = 1000000;
  while (left > 0) {
    const std::size_t n = std::min(left, chunk.size());
    h.update(chunk.data(), n);
    left -= n;
  }
  EXPECT_EQ(h.hex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Files are hashed by OpenSSL, strings by Sha256: one digest, whatever the
// size (empty, under a block, across the 64 KiB read buffer).
TEST(Sha256, FilesHashAsTheirBytesDo) {
  test::TempDir t;
  std::string bytes;
  for (std::size_t n : {std::size_t{0}, std::size_t{3}, std::size_t{64}, std::size_t{65536}, std::size_t{200003}}) {
    bytes.resize(n);
    for (std::size_t i = 0; i < n; ++i) bytes[i] = static_cast<char>((i * 131 + n) % 251);
    write_file_atomic(t / "f.bin", bytes);
    EXPECT_EQ(sha256_file(t / "f.bin"), sha256_hex(bytes)) << n << " bytes";
  }
  write_file_atomic(t / "abc", "abc");
  EXPECT_EQ(sha256_file(t / "abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, TreeHashIgnoresLocationButNotContentOrNames) {
  test::TempDir t;
  for (const char* d : {"a", "b"}) {
    std::filesystem::create_directories(t / d / "sub");
    write_file_atomic(t / d / "x.txt", "hello");
    write_file_atomic(t / d / "sub" / "y.txt", "world");
  }
  EXPECT_EQ(sha256_tree(t / "a"), sha256_tree(t / "b"));
  write_file_atomic(t / "b" / "sub" / "y.txt", "World");
  EXPECT_NE(sha256_tree(t / "a"), sha256_tree(t / "b"));
  write_file_atomic(t / "b" / "sub" / "y.txt", "world");
  std::filesystem::rename(t / "b" / "x.txt", t / "b" / "z.txt");
  EXPECT_NE(sha256_tree(t / "a"), sha256_tree(t / "b"));
  EXPECT_THROW(sha256_tree(t / "missing"), std::runtime_error);
}

TEST(FsUtil, AtomicWriteReplacesAndLeavesNoTempFiles) {
  test::TempDir t;
  write_file_atomic(t / "f.json", "one");
  write_file_atomic(t / "f.json", "two");
  EXPECT_EQ(read_file(t / "f.json"), "two");
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(t.path())) (void)e, ++n;
  EXPECT_EQ(n, 1);
  EXPECT_THROW(write_file_atomic(t / "no-such-dir" / "f", "x"), std::runtime_error);
  EXPECT_THROW(read_file(t / "none"), std::runtime_error);
}
