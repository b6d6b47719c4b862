#include "ibrflow/data/superpixels.h"

#include "artifact_json.h"
#include "ibrflow/data/npy.h"

#include <opencv2/imgcodecs.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace ibrflow::data {

using detail::describe;
using detail::field;
using detail::index_views;
using detail::int_field;
using detail::is_int_valued;
using detail::read_listed_npy;
using detail::string_field;
using detail::view_file;

namespace {

constexpr const char* kSuperpixelIndex = "superpixels.json";
constexpr const char* kSampleIndex = "depth_samples.json";
constexpr const char* kPlaneIndex = "planes.json";
constexpr int kSampleCols = 6;
constexpr int kPlaneCols = 8;
constexpr int kMaxFlags = 7;  // every defined flag bit set

// The shortest decimal that reads back as the same float, so histograms
// round-trip exactly without 17-digit noise in the JSON.
json json_float(float f) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof b, f);
  return std::strtod(std::string(b, r.ptr).c_str(), nullptr);
}

std::vector<double> numbers(const json& j, const char* key, std::size_t n, const std::string& where) {
  const json& v = field(j, key, where);
  if (!v.is_array() || (n != 0 && v.size() != n))
    throw DataError(where + ": '" + key + "' must be an array" +
                    (n ? " of " + std::to_string(n) + " numbers" : std::string(" of numbers")));
  std::vector<double> out;
  out.reserve(v.size());
  for (const auto& x : v) {
    if (!x.is_number()) throw DataError(where + ": '" + key + "' holds a non-number " + x.dump());
    out.push_back(x.get<double>());
  }
  return out;
}

const json& view_entry(const Artifact& a, const char* index_file, int i, std::shared_ptr<const json>& holder) {
  holder = detail::read_json_shared(a, index_file);
  const std::string where = describe(a.dir()) + ": file '" + index_file + "'";
  const json& views = index_views(*holder, where);
  if (i < 0 || static_cast<std::size_t>(i) >= views.size())
    throw DataError(describe(a.dir()) + ": view " + std::to_string(i) + " requested, " + index_file + " has " +
                    std::to_string(views.size()));
  return views[static_cast<std::size_t>(i)];
}

// ---- superpixels -------------------------------------------------------------

void check_view(const SuperpixelView& v, const std::string& where) {
  const cv::Mat& L = v.labels;
  if (L.empty() || L.dims != 2 || L.type() != CV_32S)
    throw DataError(where + ": labels must be a non-empty CV_32S image");
  const int k = static_cast<int>(v.superpixels.size());
  if (k == 0)
    throw DataError(where + ": no superpixels for a " + std::to_string(L.cols) + "x" + std::to_string(L.rows) +
                    " label map");
  for (int y = 0; y < L.rows; ++y) {
    const int* row = L.ptr<int>(y);
    for (int x = 0; x < L.cols; ++x)
      if (row[x] < 0 || row[x] >= k)
        throw DataError(where + ": pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") has superpixel id " +
                        std::to_string(row[x]) + ", outside 0.." + std::to_string(k - 1));
  }
  for (int i = 0; i < k; ++i) {
    const Superpixel& s = v.superpixels[static_cast<std::size_t>(i)];
    const std::string sp = where + ": superpixel " + std::to_string(i);
    if (s.id != i) throw DataError(sp + " has id " + std::to_string(s.id) + "; ids must equal positions");
    if (!s.centroid.allFinite() || !s.mean_lab.allFinite()) throw DataError(sp + " has a non-finite feature");
    for (float h : s.hist)
      if (!std::isfinite(h)) throw DataError(sp + " has a non-finite histogram bin");
    for (int n : s.neighbours)
      if (n < 0 || n >= k || n == i)
        throw DataError(sp + " has neighbour " + std::to_string(n) + " (self or outside 0.." + std::to_string(k - 1) +
                        ")");
  }
}

json superpixel_json(const Superpixel& s) {
  json hist = json::array();
  for (float h : s.hist) hist.push_back(json_float(h));
  return {{"id", s.id},
          {"pixels", s.pixels},
          {"centroid", {s.centroid.x(), s.centroid.y()}},
          {"bbox", {s.bbox.x, s.bbox.y, s.bbox.x + s.bbox.width - 1, s.bbox.y + s.bbox.height - 1}},
          {"mean_lab", {s.mean_lab.x(), s.mean_lab.y(), s.mean_lab.z()}},
          {"hist", hist},
          {"neighbours", s.neighbours}};
}

Superpixel superpixel_of(const json& j, int index, int count, const std::string& where) {
  const std::string w = where + ": superpixel " + std::to_string(index);
  Superpixel s;
  s.id = int_field(j, "id", index, index, w);
  s.pixels = int_field(j, "pixels", 0, std::numeric_limits<int>::max(), w);
  const auto c = numbers(j, "centroid", 2, w);
  s.centroid = {c[0], c[1]};
  const auto b = numbers(j, "bbox", 4, w);
  for (double x : b)
    if (!is_int_valued(x, 0, 1 << 30)) throw DataError(w + ": 'bbox' holds " + std::to_string(x));
  if (b[2] < b[0] || b[3] < b[1]) throw DataError(w + ": 'bbox' is empty or inverted");
  s.bbox = cv::Rect(static_cast<int>(b[0]), static_cast<int>(b[1]), static_cast<int>(b[2] - b[0]) + 1,
                    static_cast<int>(b[3] - b[1]) + 1);
  const auto m = numbers(j, "mean_lab", 3, w);
  s.mean_lab = {m[0], m[1], m[2]};
  for (double h : numbers(j, "hist", 0, w)) s.hist.push_back(static_cast<float>(h));
  for (double n : numbers(j, "neighbours", 0, w)) {
    if (!is_int_valued(n, 0, count - 1) || static_cast<int>(n) == index)
      throw DataError(w + ": neighbour " + std::to_string(n) + " is self or outside 0.." + std::to_string(count - 1));
    s.neighbours.push_back(static_cast<int>(n));
  }
  return s;
}

}  // namespace

void SuperpixelWriter::add(const SuperpixelView& v, const cv::Mat& boundaries) {
  const std::size_t i = views_.size();
  const std::string where = describe(out_.dir()) + ": superpixel view " + std::to_string(i) + " ('" + v.name + "')";
  if (finished_) throw DataError(where + " added after finish()");
  if (out_.type() != DataType::Superpixels)
    throw DataError(describe(out_.dir()) + " is a " + std::string(to_string(out_.type())) + " output, not superpixels");
  check_view(v, where);
  const std::string labels = view_file(i, "labels.npy"), info = view_file(i, "json");
  cv::Mat L = v.labels.isContinuous() ? v.labels : v.labels.clone();
  write_npy<std::int32_t>(out_.path(labels), {static_cast<std::size_t>(L.rows), static_cast<std::size_t>(L.cols)},
                          L.ptr<std::int32_t>());
  // One superpixel per line: small enough to read, and grep finds an id.
  std::string text = "{\"superpixels\": [\n";
  for (std::size_t k = 0; k < v.superpixels.size(); ++k)
    text += superpixel_json(v.superpixels[k]).dump() + (k + 1 < v.superpixels.size() ? ",\n" : "\n");
  text += "]}\n";
  out_.write_text(info, text);
  json entry = {{"name", v.name},   {"width", L.cols}, {"height", L.rows}, {"count", v.superpixels.size()},
                {"labels", labels}, {"info", info}};
  if (!boundaries.empty()) {
    if (boundaries.size() != L.size() || boundaries.depth() != CV_8U)
      throw DataError(where + ": boundary image must be 8-bit and the size of the labels");
    const std::string png = view_file(i, "boundaries.png");
    if (!cv::imwrite(out_.path(png).string(), boundaries, {cv::IMWRITE_PNG_COMPRESSION, 3}))
      throw DataError(where + ": cannot write '" + png + "'");
    entry["boundaries"] = png;
  }
  views_.push_back(std::move(entry));
}

void SuperpixelWriter::finish() {
  if (finished_) throw DataError(describe(out_.dir()) + ": superpixels finish() called twice");
  finished_ = true;
  out_.write_json(kSuperpixelIndex, json{{"views", views_}});
  long long total = 0;
  for (const auto& v : views_) total += v["count"].get<long long>();
  out_.meta()["views"] = views_.size();
  out_.meta()["superpixels"] = total;
}

int superpixel_view_count(const Artifact& a) {
  detail::expect_type(a, DataType::Superpixels);
  const auto j = detail::read_json_shared(a, kSuperpixelIndex);
  return static_cast<int>(index_views(*j, describe(a.dir()) + ": file '" + kSuperpixelIndex + "'").size());
}

namespace {

struct ViewEntry {
  SuperpixelViewInfo info;
  std::string labels, features;  // files
};

ViewEntry superpixel_entry(const Artifact& a, int index) {
  detail::expect_type(a, DataType::Superpixels);
  std::shared_ptr<const json> holder;
  const json& e = view_entry(a, kSuperpixelIndex, index, holder);
  const std::string where = describe(a.dir()) + ": file '" + kSuperpixelIndex + "' view " + std::to_string(index);
  ViewEntry v;
  v.info.name = string_field(e, "name", where);
  v.info.width = int_field(e, "width", 1, 1 << 20, where);
  v.info.height = int_field(e, "height", 1, 1 << 20, where);
  v.info.count = int_field(e, "count", 1, std::numeric_limits<int>::max(), where);
  v.labels = string_field(e, "labels", where);
  v.features = string_field(e, "info", where);
  return v;
}

cv::Mat read_labels(const Artifact& a, const ViewEntry& e) {
  const SuperpixelViewInfo& v = e.info;
  const std::string& rel = e.labels;
  const std::string where = describe(a.dir()) + ": file '" + rel + "'";
  const NpyArray arr = read_listed_npy(a, rel);
  if (arr.dtype != "<i4") throw DataError(where + ": dtype '" + arr.dtype + "', expected int32 '<i4'");
  if (arr.shape.size() != 2 || arr.shape[0] != static_cast<std::size_t>(v.height) ||
      arr.shape[1] != static_cast<std::size_t>(v.width)) {
    std::string sh;
    for (auto s : arr.shape) sh += (sh.empty() ? "" : "x") + std::to_string(s);
    throw DataError(where + ": shape [" + sh + "] does not match " + kSuperpixelIndex + "'s " +
                    std::to_string(v.height) + "x" + std::to_string(v.width) + " (height x width)");
  }
  cv::Mat L(v.height, v.width, CV_32S);
  std::memcpy(L.data, arr.bytes.data(), arr.bytes.size());
  std::vector<char> seen(static_cast<std::size_t>(v.count), 0);
  for (int y = 0; y < L.rows; ++y)
    for (int x = 0; x < L.cols; ++x) {
      const int id = L.at<int>(y, x);
      if (id < 0 || id >= v.count)
        throw DataError(where + ": pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") has superpixel id " +
                        std::to_string(id) + ", outside 0.." + std::to_string(v.count - 1));
      seen[static_cast<std::size_t>(id)] = 1;
    }
  for (std::size_t k = 0; k < seen.size(); ++k)
    if (!seen[k])
      throw DataError(where + ": superpixel " + std::to_string(k) + " has no pixel; ids must be contiguous");
  return L;
}

}  // namespace

SuperpixelViewInfo superpixel_view_info(const Artifact& a, int index) { return superpixel_entry(a, index).info; }

std::map<std::string, int> superpixel_view_index(const Artifact& a) {
  std::map<std::string, int> out;
  const int n = superpixel_view_count(a);
  for (int i = 0; i < n; ++i) out[superpixel_view_info(a, i).name] = i;
  return out;
}

cv::Mat read_superpixel_labels(const Artifact& a, int index) { return read_labels(a, superpixel_entry(a, index)); }

SuperpixelView read_superpixel_view(const Artifact& a, int index) {
  const ViewEntry e = superpixel_entry(a, index);
  const SuperpixelViewInfo& info = e.info;
  SuperpixelView v;
  v.name = info.name;
  v.labels = read_labels(a, e);
  const std::string& rel = e.features;
  const std::string where = describe(a.dir()) + ": file '" + rel + "'";
  const json j = detail::read_json(a, rel);
  const json& list = field(j, "superpixels", where);
  if (!list.is_array() || list.size() != static_cast<std::size_t>(info.count))
    throw DataError(where + ": count mismatch: " + kSuperpixelIndex + " says " + std::to_string(info.count) +
                    " superpixels, 'superpixels' has " +
                    (list.is_array() ? std::to_string(list.size()) : std::string("no array")));
  v.superpixels.reserve(list.size());
  for (std::size_t k = 0; k < list.size(); ++k)
    v.superpixels.push_back(superpixel_of(list[k], static_cast<int>(k), info.count, where));
  return v;
}

// ---- per-view tables (depth samples, planes) --------------------------------

namespace {

struct TableView {
  std::string name;
  json entry;
  std::vector<double> rows;  // row-major, `cols` wide
};

void expect_output_type(const ArtifactWriter& out, DataType type) {
  if (out.type() != type)
    throw DataError(describe(out.dir()) + " is a " + std::string(to_string(out.type())) + " output, not " +
                    std::string(to_string(type)));
}

// Writes view i's table and returns its index entry.
json write_table(ArtifactWriter& out, std::size_t i, const char* key, const char* suffix, int cols,
                 const TableView& view) {
  const std::string rel = view_file(i, suffix);
  const std::size_t n = view.rows.size() / static_cast<std::size_t>(cols);
  const double none = 0;  // write_npy wants a valid pointer even for no rows
  write_npy<double>(out.path(rel), {n, static_cast<std::size_t>(cols)}, n ? view.rows.data() : &none);
  json e = {{"name", view.name}, {key, rel}, {"count", n}};
  for (const auto& [k, v] : view.entry.items()) e[k] = v;
  return e;
}

void finish_tables(ArtifactWriter& out, const char* index_file, const char* key, const json& list) {
  std::size_t total = 0;
  for (const auto& e : list) total += e.at("count").get<std::size_t>();
  out.write_json(index_file, json{{"views", list}});
  out.meta()["views"] = list.size();
  out.meta()[std::string(key) + "_total"] = total;
}

void write_tables(ArtifactWriter& out, DataType type, const char* index_file, const char* key, const char* suffix,
                  int cols, const std::vector<TableView>& views) {
  expect_output_type(out, type);
  json list = json::array();
  for (std::size_t i = 0; i < views.size(); ++i) list.push_back(write_table(out, i, key, suffix, cols, views[i]));
  finish_tables(out, index_file, key, list);
}

// Views [first, last) of the index (last < 0: to the end); `views` gets how many it lists.
std::vector<TableView> read_tables(const Artifact& a, DataType type, const char* index_file, const char* key, int cols,
                                   int first = 0, int last = -1, int* views = nullptr) {
  detail::expect_type(a, type);
  const json j = detail::read_json(a, index_file);
  const std::string where = describe(a.dir()) + ": file '" + index_file + "'";
  const json& list = index_views(j, where);
  const int n = static_cast<int>(list.size());
  if (last < 0) last = n;
  if (first < 0 || first > last || last > n)
    throw DataError(where + ": views [" + std::to_string(first) + ", " + std::to_string(last) + ") asked of " +
                    std::to_string(n));
  if (views) *views = n;
  std::vector<TableView> out;
  for (int i = first; i < last; ++i) {
    const json& e = list[static_cast<std::size_t>(i)];
    const std::string w = where + " view " + std::to_string(i);
    TableView t;
    t.name = string_field(e, "name", w);
    t.entry = e;
    const std::string rel = string_field(e, key, w);
    const int count = int_field(e, "count", 0, std::numeric_limits<int>::max(), w);
    const NpyArray arr = read_listed_npy(a, rel);
    const std::string fw = describe(a.dir()) + ": file '" + rel + "'";
    if (arr.dtype != "<f8") throw DataError(fw + ": dtype '" + arr.dtype + "', expected float64 '<f8'");
    if (arr.shape.size() != 2 || arr.shape[1] != static_cast<std::size_t>(cols))
      throw DataError(fw + ": expected shape [N, " + std::to_string(cols) + "]");
    if (arr.shape[0] != static_cast<std::size_t>(count))
      throw DataError(fw + ": count mismatch: " + std::to_string(arr.shape[0]) + " rows, " + index_file + " says " +
                      std::to_string(count));
    t.rows.assign(arr.as<double>(), arr.as<double>() + arr.count());
    out.push_back(std::move(t));
  }
  return out;
}

// `where()` names the row for an error: built only then, since a string per
// row was most of the time of reading a thousand views' samples.
template <class Where>
void check_sample(const DepthSample& s, int superpixels, const Where& where) {
  const double hi = superpixels > 0 ? superpixels - 1 : std::numeric_limits<int>::max();
  if (s.superpixel < 0 || s.superpixel > hi)
    throw DataError(where() + ": superpixel id " + std::to_string(s.superpixel) + " is outside 0.." +
                    std::to_string(static_cast<long long>(hi)));
  if (!s.xy.allFinite() || !std::isfinite(s.depth) || !(s.depth > 0))
    throw DataError(where() + ": position or depth is not finite and positive");
  if (!std::isfinite(s.weight) || s.weight < 0) throw DataError(where() + ": weight must be finite and >= 0");
  if (s.flags < 0 || s.flags > kMaxFlags) throw DataError(where() + ": unknown flags " + std::to_string(s.flags));
}

template <class Where>
int int_cell(double v, double lo, double hi, const Where& where, const char* what) {
  if (!is_int_valued(v, lo, hi))
    throw DataError(where() + ": " + what + " " + std::to_string(v) + " is not an integer in range");
  return static_cast<int>(v);
}

}  // namespace

DepthSampleWriter::DepthSampleWriter(ArtifactWriter& out) : out_(out) {
  expect_output_type(out, DataType::DepthSamples);
}

void DepthSampleWriter::add(const DepthSampleView& v) {
  if (finished_) throw DataError(describe(out_.dir()) + ": depth samples added after finish()");
  const std::size_t i = views_.size();
  TableView t{v.name, {{"superpixels", v.superpixels}}, {}};
  t.rows.reserve(v.samples.size() * kSampleCols);
  for (std::size_t k = 0; k < v.samples.size(); ++k) {
    const DepthSample& s = v.samples[k];
    check_sample(s, v.superpixels, [&] {
      return describe(out_.dir()) + ": view " + std::to_string(i) + " ('" + v.name + "') sample " + std::to_string(k);
    });
    t.rows.insert(t.rows.end(), {static_cast<double>(s.superpixel), s.xy.x(), s.xy.y(), s.depth, s.weight,
                                 static_cast<double>(s.flags)});
  }
  views_.push_back(write_table(out_, i, "samples", "samples.npy", kSampleCols, t));
}

void DepthSampleWriter::finish() {
  if (finished_) return;
  finish_tables(out_, kSampleIndex, "samples", views_);
  finished_ = true;
}

void write_depth_samples(ArtifactWriter& out, const std::vector<DepthSampleView>& views) {
  DepthSampleWriter w(out);
  for (const auto& v : views) w.add(v);
  w.finish();
}

std::vector<DepthSampleView> read_depth_samples(const Artifact& a) { return read_depth_samples(a, 0, -1, nullptr); }

std::vector<DepthSampleView> read_depth_samples(const Artifact& a, int first, int last, int* views) {
  std::vector<DepthSampleView> out;
  for (auto& t : read_tables(a, DataType::DepthSamples, kSampleIndex, "samples", kSampleCols, first, last, views)) {
    DepthSampleView v;
    v.name = t.name;
    const json& sp = t.entry.contains("superpixels") ? t.entry["superpixels"] : json(0);
    v.superpixels = sp.is_number_integer() && sp.get<long long>() > 0 ? sp.get<int>() : 0;
    const std::string rel = t.entry["samples"].get<std::string>();
    const std::size_t n = t.rows.size() / kSampleCols;
    v.samples.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double* r = &t.rows[k * kSampleCols];
      const auto where = [&] { return describe(a.dir()) + ": file '" + rel + "' row " + std::to_string(k); };
      DepthSample s;
      s.superpixel = int_cell(r[0], 0, std::numeric_limits<int>::max(), where, "superpixel id");
      s.xy = {r[1], r[2]};
      s.depth = r[3];
      s.weight = r[4];
      s.flags = int_cell(r[5], 0, kMaxFlags, where, "flags");
      check_sample(s, v.superpixels, where);
      v.samples.push_back(s);
    }
    out.push_back(std::move(v));
  }
  return out;
}

namespace {

template <class Where>
void check_plane(const SuperpixelPlane& p, const Where& where) {
  if (!p.n.allFinite() || !std::isfinite(p.d) || !std::isfinite(p.median_depth) || !std::isfinite(p.stability))
    throw DataError(where() + ": a value is not finite");
  if ((p.flags & kPlaneValid) && std::abs(p.n.norm() - 1.0) > 1e-6)
    throw DataError(where() + ": a valid plane needs a unit normal (|n| = " + std::to_string(p.n.norm()) + ")");
  if (p.median_depth < 0 || p.inliers < 0) throw DataError(where() + ": negative median depth or inlier count");
  if (p.flags < 0 || p.flags > kMaxFlags) throw DataError(where() + ": unknown flags " + std::to_string(p.flags));
}

}  // namespace

void write_planes(ArtifactWriter& out, const std::vector<PlaneView>& views) {
  std::vector<TableView> tables;
  for (std::size_t i = 0; i < views.size(); ++i) {
    TableView t{views[i].name, json::object(), {}};
    for (std::size_t k = 0; k < views[i].planes.size(); ++k) {
      const SuperpixelPlane& p = views[i].planes[k];
      check_plane(p, [&] {
        return describe(out.dir()) + ": view " + std::to_string(i) + " ('" + views[i].name + "') superpixel " +
               std::to_string(k);
      });
      t.rows.insert(t.rows.end(), {p.n.x(), p.n.y(), p.n.z(), p.d, p.median_depth, static_cast<double>(p.inliers),
                                   p.stability, static_cast<double>(p.flags)});
    }
    tables.push_back(std::move(t));
  }
  write_tables(out, DataType::Planes, kPlaneIndex, "planes", "planes.npy", kPlaneCols, tables);
}

std::vector<PlaneView> read_planes(const Artifact& a) { return read_planes(a, 0, -1, nullptr); }

std::vector<PlaneView> read_planes(const Artifact& a, int first, int last, int* views) {
  std::vector<PlaneView> out;
  for (auto& t : read_tables(a, DataType::Planes, kPlaneIndex, "planes", kPlaneCols, first, last, views)) {
    PlaneView v;
    v.name = t.name;
    const std::string rel = t.entry["planes"].get<std::string>();
    for (std::size_t k = 0; k < t.rows.size() / kPlaneCols; ++k) {
      const double* r = &t.rows[k * kPlaneCols];
      const auto where = [&] { return describe(a.dir()) + ": file '" + rel + "' row " + std::to_string(k); };
      SuperpixelPlane p;
      p.n = {r[0], r[1], r[2]};
      p.d = r[3];
      p.median_depth = r[4];
      p.inliers = int_cell(r[5], 0, std::numeric_limits<int>::max(), where, "inliers");
      p.stability = r[6];
      p.flags = int_cell(r[7], 0, kMaxFlags, where, "flags");
      check_plane(p, where);
      v.planes.push_back(p);
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace ibrflow::data
