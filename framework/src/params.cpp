#include "ibrflow/params.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <sstream>

namespace ibrflow {

std::string_view to_string(ParamKind k) {
  switch (k) {
    case ParamKind::Int:
      return "int";
    case ParamKind::Float:
      return "float";
    case ParamKind::Bool:
      return "bool";
    case ParamKind::Enum:
      return "enum";
    case ParamKind::String:
      return "string";
    case ParamKind::Path:
      return "path";
    case ParamKind::Vec2:
      return "vec2";
    case ParamKind::Vec3:
      return "vec3";
  }
  return "?";
}

namespace {

std::string range_text(const ParamSpec& s) {
  std::ostringstream o;
  o << "[" << (s.min ? std::to_string(*s.min) : std::string("-inf")) << ", "
    << (s.max ? std::to_string(*s.max) : std::string("inf")) << "]";
  return o.str();
}

std::optional<std::string> check_number(const ParamSpec& s, const json& v, bool integer) {
  if (integer ? !v.is_number_integer() : !v.is_number())
    return "param '" + s.name + "' must be " + (integer ? "an integer" : "a number") + ", got " + v.dump();
  // Beyond 2^53 integers stop being exact doubles, and nodes read ints
  // narrower still: a huge value must be refused, never wrapped.
  if (integer && (v.is_number_unsigned() ? v.get<std::uint64_t>() > (std::uint64_t(1) << 53)
                                         : (v.get<long long>() > (1LL << 53) || v.get<long long>() < -(1LL << 53))))
    return "param '" + s.name + "' = " + v.dump() + " is out of range " + range_text(s);
  const double x = v.get<double>();
  if (!std::isfinite(x)) return "param '" + s.name + "' must be finite, got " + v.dump();
  if ((s.min && x < *s.min) || (s.max && x > *s.max))
    return "param '" + s.name + "' = " + v.dump() + " is out of range " + range_text(s);
  return std::nullopt;
}

}  // namespace

std::optional<std::string> check_param(const ParamSpec& s, const json& v) {
  switch (s.kind) {
    case ParamKind::Int:
      return check_number(s, v, true);
    case ParamKind::Float:
      return check_number(s, v, false);
    case ParamKind::Bool:
      if (!v.is_boolean()) return "param '" + s.name + "' must be true or false, got " + v.dump();
      return std::nullopt;
    case ParamKind::Enum: {
      if (!v.is_string()) return "param '" + s.name + "' must be a string, got " + v.dump();
      for (const auto& c : s.choices)
        if (c == v.get<std::string>()) return std::nullopt;
      std::string list;
      for (const auto& c : s.choices) list += (list.empty() ? "" : ", ") + c;
      return "param '" + s.name + "' = " + v.dump() + " is not one of {" + list + "}";
    }
    case ParamKind::String:
    case ParamKind::Path:
      if (!v.is_string()) return "param '" + s.name + "' must be a string, got " + v.dump();
      return std::nullopt;
    case ParamKind::Vec2:
    case ParamKind::Vec3: {
      const std::size_t n = s.kind == ParamKind::Vec2 ? 2 : 3;
      if (!v.is_array() || v.size() != n)
        return "param '" + s.name + "' must be an array of " + std::to_string(n) + " numbers, got " + v.dump();
      for (const auto& c : v)
        if (auto e = check_number(s, c, false)) return e;
      return std::nullopt;
    }
  }
  return "param '" + s.name + "' has an unknown kind";
}

bool param_enabled(const ParamSpec& spec, const json& params) {
  if (spec.enabled_if_param.empty()) return true;
  if (!params.is_object() || !params.contains(spec.enabled_if_param)) return true;
  const json& v = params[spec.enabled_if_param];
  for (const auto& want : spec.enabled_if_values)
    if (v == want) return true;
  return false;
}

std::string canonical_param(const ParamSpec& s, const json& v) {
  // %.17g round-trips doubles, so 0.1 and 0.10000000000000001 hash alike
  // while any real change of value changes the key.
  auto num = [](const json& x) {
    if (x.is_number_integer()) return std::to_string(x.get<long long>());
    char b[64];
    std::snprintf(b, sizeof b, "%.17g", x.get<double>());
    return std::string(b);
  };
  switch (s.kind) {
    case ParamKind::Float:
      return num(v);
    case ParamKind::Vec2:
    case ParamKind::Vec3: {
      std::string o = "[";
      for (const auto& c : v) o += num(c) + ",";
      return o + "]";
    }
    default:
      return v.dump();
  }
}

}  // namespace ibrflow
