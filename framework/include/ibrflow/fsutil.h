// Small filesystem helpers that keep the user's files whole.
#pragma once

#include <filesystem>
#include <string>

namespace ibrflow {

// Writes `data` to a temp file beside `file`, then renames over it, so a
// reader sees the old or the new file, never a partial one. `sync` also
// fsyncs first (survives power loss); the cache skips it because every read
// verifies checksums anyway.
void write_file_atomic(const std::filesystem::path& file, const std::string& data,
                       bool sync = true);
// Whole file as a string; throws std::runtime_error naming the file.
std::string read_file(const std::filesystem::path& file);
// A unique name: "<prefix>-<pid>-<counter>-<random>".
std::string unique_name(const std::string& prefix);

}  // namespace ibrflow
