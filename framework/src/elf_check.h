// Checks a shared library's ELF headers before dlopen maps it: a truncated
// file maps pages past its end and dies with SIGBUS on first touch, and a
// library for another machine gets glibc's misleading "No such file".
#pragma once

#include <filesystem>
#include <string>

namespace ibrflow::detail {

// Empty when `file` is a regular file holding a complete ELF shared object
// for this process's class, byte order and machine; else why not.
std::string elf_problem(const std::filesystem::path& file);

}  // namespace ibrflow::detail
