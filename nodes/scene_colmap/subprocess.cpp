#include "subprocess.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace ibrflow::scene_colmap {

std::filesystem::path find_executable(const std::string& name) {
  namespace fs = std::filesystem;
  if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? fs::path(name) : fs::path();
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const fs::path p = fs::path(dir.empty() ? "." : dir) / name;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  return {};
}

StepResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& log,
                       const std::function<bool()>& cancelled) {
  if (argv.empty()) throw std::runtime_error("run_process: empty command");
  const std::filesystem::path exe = find_executable(argv[0]);
  if (exe.empty()) throw std::runtime_error("program '" + argv[0] + "' not found in PATH");
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open log '" + log.string() + "': " + std::strerror(errno));
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fd);
    throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  }
  if (pid == 0) {
    // Own process group, so cancelling stops the tool and anything it starts.
    ::setpgid(0, 0);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, 0);
    ::execv(exe.c_str(), args.data());
    ::_exit(127);
  }
  ::close(fd);
  ::setpgid(pid, pid);
  StepResult r;
  auto deadline = std::chrono::steady_clock::time_point::max();
  for (;;) {
    int status = 0;
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) {
      r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return r;
    }
    if (w < 0 && errno != EINTR) throw std::runtime_error(std::string("waitpid failed: ") + std::strerror(errno));
    if (!r.cancelled && cancelled && cancelled()) {
      r.cancelled = true;
      ::kill(-pid, SIGTERM);
      deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    }
    if (r.cancelled && std::chrono::steady_clock::now() > deadline) {
      ::kill(-pid, SIGKILL);
      deadline = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

}  // namespace ibrflow::scene_colmap
