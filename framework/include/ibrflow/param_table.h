// Params named once (Meshroom's descriptors as the single source of truth):
// a ParamTable binds each param to a field of a node family's options struct,
// so the default is the struct's own, and reading the checked JSON values
// back into the struct is generated, never written by hand.
//
//   const ParamTable<PlaneParams>& table() {
//     static const auto t = ParamTable<PlaneParams>()
//         .number("sigma", &PlaneParams::sigma, 0.0, 1e6, "fraction of depth", "tau of Eq. 3.6")
//         .choice("prior", [](auto& o) -> auto& { return o.prior; },
//                 {{"uniform", Prior::Uniform}, {"beta", Prior::Beta}}, "planarity prior");
//     return t;
//   }
//   builder.params(table());                      // declares them
//   const PlaneParams p = table().read(ctx.params());
//
// A field is a member pointer or a callable returning a reference into the
// struct (for nested members).
//
// Path fields hold the param's text as written in the graph: resolving it
// against the graph file's folder is the runtime's (NodeContext::resolve_path),
// so reading stays a function of the JSON alone.
#pragma once

#include "ibrflow/params.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace ibrflow {

template <class O>
class ParamTable {
  template <class F>
  using field_type = std::remove_cvref_t<std::invoke_result_t<F, O&>>;

 public:
  // int, unsigned, 64-bit (seeds) or floating-point fields.
  template <class F>
  ParamTable& number(std::string name, F field, std::optional<double> min, std::optional<double> max, std::string unit,
                     std::string doc) {
    using T = field_type<F>;
    static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, "number() takes a numeric field");
    ParamSpec s = spec(std::move(name), std::is_integral_v<T> ? ParamKind::Int : ParamKind::Float, std::move(doc));
    s.min = min, s.max = max, s.unit = std::move(unit);
    s.default_value = json(std::invoke(field, defaults()));
    add(
        std::move(s), [field](O& o, const json& v) { std::invoke(field, o) = v.get<T>(); },
        [field](const O& o) { return json(std::invoke(field, const_cast<O&>(o))); });
    return *this;
  }
  template <class F>
  ParamTable& flag(std::string name, F field, std::string doc) {
    static_assert(std::is_same_v<field_type<F>, bool>, "flag() takes a bool field");
    ParamSpec s = spec(std::move(name), ParamKind::Bool, std::move(doc));
    s.default_value = std::invoke(field, defaults());
    add(
        std::move(s), [field](O& o, const json& v) { std::invoke(field, o) = v.get<bool>(); },
        [field](const O& o) { return json(std::invoke(field, const_cast<O&>(o))); });
    return *this;
  }
  template <class F>
  ParamTable& text(std::string name, F field, std::string doc) {
    ParamSpec s = spec(std::move(name), ParamKind::String, std::move(doc));
    s.default_value = std::invoke(field, defaults());
    add(
        std::move(s), [field](O& o, const json& v) { std::invoke(field, o) = v.get<std::string>(); },
        [field](const O& o) { return json(std::invoke(field, const_cast<O&>(o))); });
    return *this;
  }
  // An enum field shown as the given words; the struct's default must be one of them.
  template <class F>
  ParamTable& choice(std::string name, F field, std::vector<std::pair<std::string, field_type<F>>> words,
                     std::string doc) {
    using T = field_type<F>;
    ParamSpec s = spec(std::move(name), ParamKind::Enum, std::move(doc));
    const T def = std::invoke(field, defaults());
    for (const auto& [w, v] : words) {
      s.choices.push_back(w);
      if (v == def) s.default_value = w;
    }
    if (s.default_value.is_null())
      throw std::logic_error("param '" + s.name + "': the struct's default is none of its choices");
    add(
        std::move(s),
        [field, words, n = s.name](O& o, const json& v) {
          for (const auto& [w, x] : words)
            if (v.is_string() && w == v.template get<std::string>()) {
              std::invoke(field, o) = x;
              return;
            }
          throw std::invalid_argument("param '" + n + "': " + v.dump() + " is not one of its choices");
        },
        [field, words](const O& o) {
          for (const auto& [w, x] : words)
            if (x == std::invoke(field, const_cast<O&>(o))) return json(w);
          return json();
        });
    return *this;
  }

  // A file or folder (std::string or std::filesystem::path field); an input's
  // content goes into the cache key, an output's (is_input false) never.
  template <class F>
  ParamTable& path(std::string name, F field, std::string doc, bool is_input = true) {
    ParamSpec s = spec(std::move(name), ParamKind::Path, std::move(doc));
    s.path_is_input = is_input;
    return text_like(std::move(s), field);
  }
  // ';'-separated input files in a std::string field (split_path_list).
  template <class F>
  ParamTable& path_list(std::string name, F field, std::string doc) {
    static_assert(std::is_same_v<field_type<F>, std::string>, "path_list() takes a std::string field");
    ParamSpec s = spec(std::move(name), ParamKind::String, std::move(doc));
    s.path_list = true;
    return text_like(std::move(s), field);
  }
  // A 2- or 3-vector of doubles: any field with size() and operator[]
  // (Eigen::Vector3d, std::array<double, 3>); min and max bound each component.
  template <class F>
  ParamTable& vec(std::string name, F field, std::optional<double> min, std::optional<double> max, std::string unit,
                  std::string doc) {
    const auto& def = std::invoke(field, defaults());
    const auto n = static_cast<std::size_t>(def.size());
    if (n != 2 && n != 3) throw std::logic_error("param '" + name + "': vec() takes 2 or 3 components");
    ParamSpec s = spec(std::move(name), n == 2 ? ParamKind::Vec2 : ParamKind::Vec3, std::move(doc));
    s.min = min, s.max = max, s.unit = std::move(unit);
    auto write = [field, n](const O& o) {
      const auto& v = std::invoke(field, const_cast<O&>(o));
      json j = json::array();
      for (std::size_t i = 0; i < n; ++i) j.push_back(static_cast<double>(v[static_cast<decltype(v.size())>(i)]));
      return j;
    };
    s.default_value = write(defaults());
    add(
        std::move(s),
        [field, n](O& o, const json& v) {
          auto& f = std::invoke(field, o);
          for (std::size_t i = 0; i < n; ++i) f[static_cast<decltype(f.size())>(i)] = v.at(i).template get<double>();
        },
        write);
    return *this;
  }

  // Presentation of the param added last (see ParamSpec).
  ParamTable& label(std::string l) {
    return last([&](ParamSpec& s) { s.label = std::move(l); });
  }
  ParamTable& step(double v) {
    return last([&](ParamSpec& s) { s.step = v; });
  }
  ParamTable& group(std::string g) {
    return last([&](ParamSpec& s) { s.group = std::move(g); });
  }
  ParamTable& advanced() {
    return last([](ParamSpec& s) { s.advanced = true; });
  }
  ParamTable& no_invalidate() {
    return last([](ParamSpec& s) { s.invalidates = false; });
  }
  // The last path or path-list param's files name other files (an OBJ its
  // MTL and textures): their content goes into the cache key too.
  ParamTable& references(ParamSpec::References f) {
    return last([&](ParamSpec& s) { s.references = std::move(f); });
  }
  // The last path param names a file of strokes drawn over the images of
  // `input`, each labelled one of `labels` (ParamSpec::strokes_over).
  ParamTable& strokes(std::string input, std::vector<std::string> labels) {
    return last([&](ParamSpec& s) {
      s.strokes_over = std::move(input);
      s.stroke_labels = std::move(labels);
    });
  }
  ParamTable& enabled_if(std::string param, std::vector<json> values) {
    return last([&](ParamSpec& s) {
      s.enabled_if_param = std::move(param);
      s.enabled_if_values = std::move(values);
    });
  }

  // Every param of `sub`, bound to the member `field` of O (a callable
  // returning a reference to the S inside an O), named `prefix` + its name,
  // in `group` when one is given: a family reuses another's declarations
  // instead of naming them twice. Defaults are O's own (its S member may
  // differ from S{}); enabled_if conditions get the prefix too.
  template <class S, class F>
  ParamTable& embed(const ParamTable<S>& sub, F field, const std::string& prefix, const std::string& group = {}) {
    for (std::size_t i = 0; i < sub.specs().size(); ++i) {
      ParamSpec s = sub.specs()[i];
      s.name = prefix + s.name;
      if (!group.empty()) s.group = group;
      if (!s.enabled_if_param.empty()) s.enabled_if_param = prefix + s.enabled_if_param;
      auto r = sub.reader(i);
      auto w = sub.writer(i);
      auto write = [field, w](const O& o) { return w(std::invoke(field, const_cast<O&>(o))); };
      s.default_value = write(defaults());
      add(
          std::move(s), [field, r](O& o, const json& v) { r(std::invoke(field, o), v); }, write);
    }
    return *this;
  }

  const std::vector<ParamSpec>& specs() const { return specs_; }
  // The reader and writer of param i (embed).
  const std::function<void(O&, const json&)>& reader(std::size_t i) const { return read_.at(i); }
  const std::function<json(const O&)>& writer(std::size_t i) const { return write_.at(i); }
  // The struct from a node's checked params (defaults filled in); fields
  // without a param keep the struct's defaults.
  O read(const json& params) const {
    O o{};
    for (std::size_t i = 0; i < specs_.size(); ++i) read_[i](o, params.at(specs_[i].name));
    return o;
  }
  // The params of a struct, as a node's params object.
  json write(const O& o) const {
    json j = json::object();
    for (std::size_t i = 0; i < specs_.size(); ++i) j[specs_[i].name] = write_[i](o);
    return j;
  }

 private:
  static O& defaults() {
    static O d{};
    return d;
  }
  static ParamSpec spec(std::string name, ParamKind k, std::string doc) {
    ParamSpec s;
    s.name = std::move(name);
    s.kind = k;
    s.doc = std::move(doc);
    return s;
  }
  void add(ParamSpec s, std::function<void(O&, const json&)> r, std::function<json(const O&)> w) {
    specs_.push_back(std::move(s));
    read_.push_back(std::move(r));
    write_.push_back(std::move(w));
  }
  template <class F>
  ParamTable& text_like(ParamSpec s, F field) {
    using T = field_type<F>;
    static_assert(std::is_same_v<T, std::string> || std::is_same_v<T, std::filesystem::path>,
                  "a path takes a std::string or std::filesystem::path field");
    auto write = [field](const O& o) {
      if constexpr (std::is_same_v<T, std::string>)
        return json(std::invoke(field, const_cast<O&>(o)));
      else
        return json(std::invoke(field, const_cast<O&>(o)).string());
    };
    s.default_value = write(defaults());
    add(
        std::move(s), [field](O& o, const json& v) { std::invoke(field, o) = T(v.get<std::string>()); }, write);
    return *this;
  }
  template <class Edit>
  ParamTable& last(Edit e) {
    if (specs_.empty()) throw std::logic_error("ParamTable: no param to describe yet");
    e(specs_.back());
    return *this;
  }

  std::vector<ParamSpec> specs_;
  std::vector<std::function<void(O&, const json&)>> read_;
  std::vector<std::function<json(const O&)>> write_;
};

}  // namespace ibrflow
