// JSON read from files a user or another program wrote: bounded nesting,
// linear time however many keys an object has, duplicate keys refused.
#pragma once

#include "ibrflow/params.h"  // json (ordered)

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace ibrflow {

struct JsonLimits {
  // Deeper documents are refused: copying, printing and destroying a json
  // value recurse once per level, so 100k levels overflow the stack.
  int max_depth = 256;
  // nlohmann keeps the last of duplicate keys silently; in a graph file that
  // hides a node, so they are an error.
  bool refuse_duplicate_keys = true;
};

// Thrown with "<where>: <what>": "malformed JSON at line 3, column 14: ...",
// "JSON nested deeper than 256 levels (at nodes.a.params)", "duplicate key
// 'blur' in nodes".
struct JsonError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

json parse_json(std::string_view text, const std::string& where, const JsonLimits& limits = {});
// read_file (regular files only, at most max_bytes) + parse_json, named by the file.
json read_json_file(const std::filesystem::path& file, const JsonLimits& limits = {},
                    std::uintmax_t max_bytes = std::uintmax_t(1) << 30);

}  // namespace ibrflow
