#include "ibrflow/fsutil.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <random>
#include <sstream>
#include <stdexcept>

namespace ibrflow {
namespace fs = std::filesystem;
namespace {

std::string type_of(mode_t m) {
  if (S_ISREG(m)) return "regular file";
  if (S_ISDIR(m)) return "folder";
  if (S_ISFIFO(m)) return "FIFO";
  if (S_ISCHR(m)) return "character device";
  if (S_ISBLK(m)) return "block device";
  if (S_ISSOCK(m)) return "socket";
  if (S_ISLNK(m)) return "symbolic link";
  return "special file";
}

std::string article(const std::string& noun) {
  return (noun[0] == 'a' || noun[0] == 'e' || noun[0] == 'i' || noun[0] == 'o' || noun[0] == 'u' ? "an " : "a ") + noun;
}

std::string errno_problem(int err) {
  if (err == ENOENT) return "does not exist";
  if (err == ELOOP) return "is a symbolic link loop";
  if (err == ENOTDIR) return "does not exist (a part of the path is not a folder)";
  return std::strerror(err);
}

std::string stat_problem(const struct stat& st, std::uintmax_t max_bytes) {
  if (!S_ISREG(st.st_mode)) return "is " + article(type_of(st.st_mode)) + ", not a regular file";
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes)
    return "is " + human_bytes(static_cast<std::uintmax_t>(st.st_size)) + ", more than the " + human_bytes(max_bytes) +
           " ibrflow reads";
  return {};
}

// Where writing `file` must happen: symlinks are followed (to a target that
// may not exist yet), so the link itself is never replaced.
fs::path write_target(const fs::path& file) {
  fs::path p = file;
  for (int hops = 0; hops < 40; ++hops) {
    struct stat st {};
    if (::lstat(p.c_str(), &st) != 0 || !S_ISLNK(st.st_mode)) return p;
    std::error_code ec;
    const fs::path to = fs::read_symlink(p, ec);
    if (ec) throw std::runtime_error("cannot write '" + file.string() + "': " + ec.message());
    p = to.is_absolute() ? to : p.parent_path() / to;
  }
  throw std::runtime_error("cannot write '" + file.string() + "': it is a symbolic link loop");
}

}  // namespace

std::string file_type_name(const fs::path& p) {
  struct stat st {};
  if (::lstat(p.c_str(), &st) != 0) return "missing file";
  return type_of(st.st_mode);
}

std::string regular_file_problem(const fs::path& file, std::uintmax_t max_bytes) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return errno_problem(errno);
  return stat_problem(st, max_bytes);
}

void require_regular_file(const fs::path& file, std::uintmax_t max_bytes) {
  if (const std::string p = regular_file_problem(file, max_bytes); !p.empty())
    throw std::runtime_error("cannot read '" + file.string() + "': " + p);
}

RegularFile::RegularFile(const fs::path& file, std::uintmax_t max_bytes) : file_(file) {
  // O_NONBLOCK: opening a FIFO without a writer would block; on a regular
  // file the flag changes nothing.
  fd_ = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd_ < 0) throw std::runtime_error("cannot read '" + file.string() + "': " + errno_problem(errno));
  struct stat st {};
  std::string problem = ::fstat(fd_, &st) != 0 ? std::strerror(errno) : stat_problem(st, max_bytes);
  if (!problem.empty()) {
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("cannot read '" + file.string() + "': " + problem);
  }
  size_ = static_cast<std::uintmax_t>(st.st_size);
}

RegularFile::~RegularFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t RegularFile::read(void* buf, std::size_t n) {
  for (;;) {
    const ssize_t r = ::read(fd_, buf, n);
    if (r >= 0) return static_cast<std::size_t>(r);
    if (errno == EINTR) continue;
    throw std::runtime_error("error reading '" + file_.string() + "': " + std::strerror(errno));
  }
}

std::size_t RegularFile::read_at(std::uintmax_t offset, void* buf, std::size_t n) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd_, static_cast<char*>(buf) + got, n - got, static_cast<off_t>(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw std::runtime_error("error reading '" + file_.string() + "': " + std::strerror(errno));
    if (r == 0) break;  // the end (or the file shrank while we read)
    got += static_cast<std::size_t>(r);
  }
  return got;
}

std::string file_stamp(const std::filesystem::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) return {};
  return std::to_string(st.st_size) + ":" + std::to_string(st.st_ino) + ":" + std::to_string(st.st_ctim.tv_sec) + "." +
         std::to_string(st.st_ctim.tv_nsec);
}

void link_or_copy_file(const std::filesystem::path& from, const std::filesystem::path& to) {
  std::error_code ec;
  std::filesystem::remove(to, ec);
  std::filesystem::create_hard_link(from, to, ec);
  if (ec) std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
}

std::string unique_name(const std::string& prefix) {
  static std::atomic<unsigned> counter{0};
  thread_local std::mt19937_64 rng{std::random_device{}()};
  std::ostringstream o;
  o << prefix << "-" << ::getpid() << "-" << counter++ << "-" << std::hex << (rng() & 0xffffffu);
  return o.str();
}

void write_file_atomic(const fs::path& file, const std::string& data, bool sync) {
  const fs::path target = write_target(file);
  if (struct stat st{}; ::stat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw std::runtime_error("cannot write '" + file.string() + "': it is " + article(type_of(st.st_mode)) +
                             ", not a regular file (ibrflow replaces only regular files)");
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const fs::path tmp = dir / ("." + target.filename().string() + "." + unique_name("tmp"));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write '" + file.string() + "': " + std::strerror(errno));
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write '" + file.string() + "': " + err);
    }
    done += static_cast<std::size_t>(n);
  }
  if ((sync && ::fsync(fd) != 0) || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write '" + file.string() + "': " + std::strerror(errno));
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot replace '" + file.string() + "': " + err);
  }
}

std::string read_file(const fs::path& file, std::uintmax_t max_bytes) {
  RegularFile f(file, max_bytes);
  std::string s(static_cast<std::size_t>(f.size()), '\0');
  std::size_t got = 0;
  while (got < s.size()) {
    const std::size_t n = f.read(s.data() + got, s.size() - got);
    if (n == 0) break;  // shrank while we read: what is there
    got += n;
  }
  s.resize(got);
  return s;
}

std::string printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

std::string human_bytes(std::uintmax_t n) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  double v = static_cast<double>(n);
  int u = 0;
  while (v >= 1024 && u < 6) {
    v /= 1024;
    ++u;
  }
  char buf[32];
  if (u == 0)
    std::snprintf(buf, sizeof buf, "%ju B", n);
  else
    std::snprintf(buf, sizeof buf, "%.1f %s", v, units[u]);
  return buf;
}

}  // namespace ibrflow
