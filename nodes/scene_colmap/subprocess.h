// Running an external tool as a node step: output to a log file, cancellable
// (the whole process group is stopped), with the exit status checked.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace ibrflow::scene_colmap {

struct StepResult {
  int exit_code = 0;
  bool cancelled = false;
};

// Runs argv[0] (looked up in PATH when it has no '/') with stdout and stderr
// appended to `log`. `cancelled` is polled every 50 ms; when it turns true
// the process group gets SIGTERM, then SIGKILL after 2 s. Throws
// std::runtime_error if the program cannot be started.
StepResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& log,
                       const std::function<bool()>& cancelled);

// Full path of an executable in PATH, or empty.
std::filesystem::path find_executable(const std::string& name);

}  // namespace ibrflow::scene_colmap
