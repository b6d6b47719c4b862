// Small filesystem helpers that keep the user's files whole and never let a
// name the user typed make ibrflow block, read without end or write through
// something that is not a file.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace ibrflow {

// The most a file named by a user is read whole by default: a bound on memory
// (graph files, JSON, models, images). Callers with a smaller natural bound
// pass it.
inline constexpr std::uintmax_t kMaxReadBytes = std::uintmax_t(4) << 30;

// "regular file", "folder", "FIFO", "character device", "block device",
// "socket", "symbolic link" or "special file", for messages.
std::string file_type_name(const std::filesystem::path& p);

// Empty when `file` (symlinks followed) is a regular file of at most
// `max_bytes`; else why not, in words that go after the file name:
// "does not exist", "is a FIFO, not a regular file", "is 5.0 GiB, more than
// the 4.0 GiB this reads", "is a symbolic link loop", "permission denied".
// Never opens the file, so it never blocks.
std::string regular_file_problem(const std::filesystem::path& file, std::uintmax_t max_bytes = kMaxReadBytes);
// Throws std::runtime_error "cannot read '<file>': <problem>" unless
// regular_file_problem() is empty.
void require_regular_file(const std::filesystem::path& file, std::uintmax_t max_bytes = kMaxReadBytes);

// A read-only descriptor on a regular file. Opened O_NONBLOCK and checked
// with fstat before anything is read, so a FIFO or device swapped in after a
// check still never blocks or streams forever. Throws std::runtime_error
// naming the file.
class RegularFile {
 public:
  explicit RegularFile(const std::filesystem::path& file, std::uintmax_t max_bytes = kMaxReadBytes);
  ~RegularFile();
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;
  std::uintmax_t size() const { return size_; }
  // Up to `n` bytes; 0 at the end. Throws on a read error.
  std::size_t read(void* buf, std::size_t n);
  // Up to `n` bytes at `offset` (fewer only at the end of the file), without
  // moving the position read() uses. Throws on a read error.
  std::size_t read_at(std::uintmax_t offset, void* buf, std::size_t n);

 private:
  std::filesystem::path file_;
  int fd_ = -1;
  std::uintmax_t size_ = 0;
};

// Writes `data` to a temp file beside `file`, then renames over it, so a
// reader sees the old or the new file, never a partial one. `sync` also
// fsyncs first (survives power loss); the cache skips it because every read
// verifies checksums anyway. A symbolic link is written through (its target
// is replaced, the link stays); a target that exists and is not a regular
// file (a device, FIFO, folder) is refused, never replaced.
void write_file_atomic(const std::filesystem::path& file, const std::string& data, bool sync = true);
// Whole regular file as a string, at most `max_bytes`; throws
// std::runtime_error naming the file and the problem.
std::string read_file(const std::filesystem::path& file, std::uintmax_t max_bytes = kMaxReadBytes);
// "size:inode:ctime" of `file` without reading it, empty when it cannot be
// stat()ed. Any write, truncation, rename over or new link changes it (a
// link changes the inode's ctime): what tells an unchanged file.
std::string file_stamp(const std::filesystem::path& file);

// Hard-links `from` to `to`, replacing `to`; copies where linking fails
// (another file system). Throws std::filesystem_error when both fail.
void link_or_copy_file(const std::filesystem::path& from, const std::filesystem::path& to);

// A unique name: "<prefix>-<pid>-<counter>-<random>".
std::string unique_name(const std::string& prefix);

// `s` with control bytes (NUL among them) and DEL written as \xNN, so a name
// quoted in a message can neither cut it short nor garble a terminal.
std::string printable(std::string_view s);

// "1.5 GiB", "12 KiB", "300 B".
std::string human_bytes(std::uintmax_t n);

}  // namespace ibrflow
