#include "ibrflow/json_io.h"

#include "ibrflow/fsutil.h"

#include <memory>
#include <unordered_set>
#include <vector>

namespace ibrflow {
namespace {

std::pair<std::size_t, std::size_t> line_col(std::string_view text, std::size_t byte) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

// Builds an ordered_json like nlohmann's own DOM parser, except that object
// members are appended without ordered_map's linear search for an existing
// key (n keys cost n², 100k keys took 9 s), duplicates are found in a hash
// set instead, and nesting stops at a limit.
class Builder {
 public:
  explicit Builder(const JsonLimits& l) : limits_(l) {}

  bool null() { return put(json(nullptr)); }
  bool boolean(bool v) { return put(json(v)); }
  bool number_integer(json::number_integer_t v) { return put(json(v)); }
  bool number_unsigned(json::number_unsigned_t v) { return put(json(v)); }
  bool number_float(json::number_float_t v, const std::string&) { return put(json(v)); }
  bool string(std::string& v) { return put(json(std::move(v))); }
  bool binary(json::binary_t& v) { return put(json(json::binary_t(std::move(v)))); }
  bool start_object(std::size_t) { return open(json::object()); }
  bool start_array(std::size_t) { return open(json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(std::string& k) {
    Level& l = stack_.back();
    if (limits_.refuse_duplicate_keys && !l.keys.insert(k).second) {
      error_ = "duplicate key '" + printable(k) + "'" + where(stack_.size() - 1) +
               " (each key may appear once in an object)";
      return false;
    }
    l.key = std::move(k);
    return true;
  }
  bool parse_error(std::size_t pos, const std::string&, const nlohmann::detail::exception& e) {
    error_pos_ = pos;
    parse_what_ = e.what();
    return false;
  }

  json result() { return std::move(root_); }
  const std::string& error() const { return error_; }
  std::size_t error_pos() const { return error_pos_; }
  const std::string& parse_what() const { return parse_what_; }

 private:
  struct Level {
    json* value;
    std::string key;  // of the member being read, objects only
    std::unordered_set<std::string> keys;
  };

  // " in nodes.blur.params", from the keys of the open containers (arrays
  // as [i]); a long path keeps its first and last parts.
  std::string where(std::size_t levels) const {
    std::vector<std::string> parts;
    for (std::size_t i = 0; i < levels; ++i) {
      const Level& l = stack_[i];
      parts.push_back(l.value->is_object() ? (i ? "." : "") + printable(l.key)
                                           : "[" + std::to_string(l.value->size() - 1) + "]");
    }
    if (parts.empty()) return " at the top level";
    std::string path;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts.size() > 12 && i == 6) {
        path += "...(" + std::to_string(parts.size() - 10) + " more)...";
        i = parts.size() - 4;
      }
      path += parts[i];
    }
    return " in " + path;
  }

  json* insert(json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Level& l = stack_.back();
    if (l.value->is_array()) {
      auto& a = l.value->get_ref<json::array_t&>();
      a.push_back(std::move(v));
      return &a.back();
    }
    auto& members = static_cast<json::object_t::Container&>(l.value->get_ref<json::object_t&>());
    members.emplace_back(l.key, std::move(v));  // the key stays for messages
    return &members.back().second;
  }
  bool put(json&& v) {
    insert(std::move(v));
    return true;
  }
  bool open(json&& container) {
    if (static_cast<int>(stack_.size()) >= limits_.max_depth) {
      error_ = "JSON nested deeper than " + std::to_string(limits_.max_depth) + " levels" + where(stack_.size());
      return false;
    }
    json* v = insert(std::move(container));
    stack_.push_back({v, {}, {}});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }

  JsonLimits limits_;
  json root_;
  std::vector<Level> stack_;
  std::string error_, parse_what_;
  std::size_t error_pos_ = 0;
};

}  // namespace

json parse_json(std::string_view text, const std::string& where, const JsonLimits& limits) {
  Builder b(limits);
  bool ok = false;
  try {
    ok = json::sax_parse(text.begin(), text.end(), &b);
  } catch (const json::exception& e) {
    throw JsonError(where + ": invalid JSON: " + e.what());
  }
  if (ok) return b.result();
  if (!b.error().empty()) throw JsonError(where + ": " + b.error());
  const auto [line, col] = line_col(text, b.error_pos() == 0 ? 0 : b.error_pos() - 1);
  const std::string& msg = b.parse_what();
  const auto p = msg.find("parse error");
  // A number too large for a double is well-formed text, still not valid JSON.
  const bool syntax = msg.find("out_of_range") == std::string::npos;
  throw JsonError(where + (syntax ? ": malformed JSON at line " : ": invalid JSON at line ") + std::to_string(line) +
                  ", column " + std::to_string(col) + ": " + (p == std::string::npos ? msg : msg.substr(p)));
}

json read_json_file(const std::filesystem::path& file, const JsonLimits& limits, std::uintmax_t max_bytes) {
  std::string text;
  try {
    text = read_file(file, max_bytes);
  } catch (const std::runtime_error& e) {
    throw JsonError(e.what());
  }
  return parse_json(text, file.string(), limits);
}

}  // namespace ibrflow
