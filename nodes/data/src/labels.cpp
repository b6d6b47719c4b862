#include "ibrflow/data/labels.h"

#include "artifact_json.h"
#include "ibrflow/data/npy.h"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <limits>
#include <sstream>

namespace ibrflow::data {

using detail::describe;

namespace {

constexpr const char* kIndex = "labels.json";
constexpr int kCols = 8;
constexpr int kLabelCount = 3;
const char* const kNames[kLabelCount] = {"FPLAN", "PLAN", "SWARP"};

// Percent of superpixels per label; index 3 = none. All zeros for an empty view.
std::array<double, 4> proportions(const LabelView& v) {
  std::array<double, 4> p{0, 0, 0, 0};
  for (const auto& l : v.labels) p[l.label >= 0 && l.label < kLabelCount ? l.label : 3] += 1;
  const double n = static_cast<double>(v.labels.size());
  if (n > 0)
    for (double& x : p) x *= 100.0 / n;
  return p;
}

struct MeanStd {
  double mean = 0, std = 0;
};
MeanStd mean_std(const std::vector<double>& x) {
  MeanStd r;
  if (x.empty()) return r;
  for (double v : x) r.mean += v;
  r.mean /= static_cast<double>(x.size());
  for (double v : x) r.std += (v - r.mean) * (v - r.mean);
  r.std = std::sqrt(r.std / static_cast<double>(x.size()));
  return r;
}

double stored_log(double v) { return std::isfinite(v) ? v : kLogZero; }

void check_label(const SuperpixelLabel& l, const std::string& where) {
  if (l.label < kLabelNone || l.label >= kLabelCount)
    throw DataError(where + ": label " + std::to_string(l.label) + " is not -1, 0, 1 or 2");
  if (!std::isfinite(l.probability) || l.probability < 0 || l.probability > 1 + 1e-9)
    throw DataError(where + ": probability " + std::to_string(l.probability) + " is not in [0, 1]");
  if (l.views < 0 || l.real_samples < 0) throw DataError(where + ": negative count");
  for (double x : l.log_likelihood)
    if (std::isnan(x) || x == std::numeric_limits<double>::infinity())
      throw DataError(where + ": log-likelihood is NaN or +inf");
}

std::string fixed(double v) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << v;
  return s.str();
}

}  // namespace

cv::Vec3b label_colour(int label) {
  switch (label) {
    case 0:
      return {0, 0, 128};  // FPLAN: dark red
    case 1:
      return {40, 40, 220};  // PLAN: medium red
    case 2:
      return {200, 80, 0};  // SWARP: blue
    default:
      return {0, 0, 0};
  }
}

cv::Mat label_image(const cv::Mat& ids, const LabelView& v) {
  if (ids.empty() || ids.type() != CV_32S)
    throw DataError("label image of view '" + v.name + "': superpixel ids must be CV_32S");
  cv::Mat out(ids.size(), CV_8UC3);
  const int n = static_cast<int>(v.labels.size());
  for (int y = 0; y < ids.rows; ++y) {
    const int* in = ids.ptr<int>(y);
    auto* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < ids.cols; ++x) {
      const int s = in[x];
      if (s < 0 || s >= n)
        throw DataError("label image of view '" + v.name + "': superpixel id " + std::to_string(s) + " has no label (" +
                        std::to_string(n) + " labels)");
      o[x] = label_colour(v.labels[static_cast<std::size_t>(s)].label);
    }
  }
  return out;
}

void write_labels(ArtifactWriter& out, const std::vector<LabelView>& views, const std::vector<cv::Mat>& segmentations) {
  const std::string where = describe(out.dir());
  if (out.type() != DataType::Labels) throw DataError(where + " is not a labels output");
  if (segmentations.size() != views.size())
    throw DataError(where + ": " + std::to_string(views.size()) + " label views but " +
                    std::to_string(segmentations.size()) + " segmentations");
  json jviews = json::array();
  std::array<std::vector<double>, 4> per_label;
  std::string csv = "view,FPLAN,PLAN,SWARP,none\n";
  for (std::size_t i = 0; i < views.size(); ++i) {
    const LabelView& v = views[i];
    std::vector<double> rows;
    rows.reserve(v.labels.size() * kCols);
    for (std::size_t k = 0; k < v.labels.size(); ++k) {
      const SuperpixelLabel& l = v.labels[k];
      check_label(l, where + ": view '" + v.name + "' superpixel " + std::to_string(k));
      rows.insert(rows.end(),
                  {static_cast<double>(l.label), l.probability, stored_log(l.log_likelihood[0]),
                   stored_log(l.log_likelihood[1]), stored_log(l.log_likelihood[2]), static_cast<double>(l.views),
                   static_cast<double>(l.real_samples), static_cast<double>(l.flags)});
    }
    const std::string npy = detail::view_file(i, "labels.npy");
    const std::string png = detail::view_file(i, "png");
    write_npy(out.path(npy), {v.labels.size(), static_cast<std::size_t>(kCols)}, rows.data());
    if (!cv::imwrite(out.path(png).string(), label_image(segmentations[i], v)))
      throw DataError(where + ": cannot write " + png);
    const auto p = proportions(v);
    for (int c = 0; c < 4; ++c) per_label[static_cast<std::size_t>(c)].push_back(p[static_cast<std::size_t>(c)]);
    csv += v.name + "," + fixed(p[0]) + "," + fixed(p[1]) + "," + fixed(p[2]) + "," + fixed(p[3]) + "\n";
    jviews.push_back({{"name", v.name},
                      {"labels", npy},
                      {"count", v.labels.size()},
                      {"image", png},
                      {"proportions", {p[0], p[1], p[2]}}});
  }
  json summary = json::object();
  std::string mean_row = "mean", std_row = "std";
  for (int c = 0; c < 4; ++c) {
    const MeanStd m = mean_std(per_label[static_cast<std::size_t>(c)]);
    summary[c < kLabelCount ? kNames[c] : "none"] = {{"mean", m.mean}, {"std", m.std}};
    mean_row += "," + fixed(m.mean);
    std_row += "," + fixed(m.std);
  }
  csv += mean_row + "\n" + std_row + "\n";
  out.write_text("proportions.csv", csv);
  out.write_json(kIndex, {{"methods", {kNames[0], kNames[1], kNames[2]}}, {"views", jviews}, {"proportions", summary}});
  out.meta()["label_proportions"] = summary;
}

std::vector<LabelView> read_labels(const Artifact& a) {
  detail::expect_type(a, DataType::Labels);
  const json j = detail::read_json(a, kIndex);
  const std::string where = describe(a.dir()) + ": file '" + kIndex + "'";
  std::vector<LabelView> out;
  for (const json& e : detail::index_views(j, where)) {
    const std::string w = where + " view " + std::to_string(out.size());
    LabelView v;
    v.name = detail::string_field(e, "name", w);
    const std::string rel = detail::string_field(e, "labels", w);
    const int count = detail::int_field(e, "count", 0, std::numeric_limits<int>::max(), w);
    const NpyArray arr = detail::read_listed_npy(a, rel);
    const std::string fw = describe(a.dir()) + ": file '" + rel + "'";
    if (arr.dtype != "<f8" || arr.shape.size() != 2 || arr.shape[1] != kCols ||
        arr.shape[0] != static_cast<std::size_t>(count))
      throw DataError(fw + ": expected float64 [" + std::to_string(count) + ", " + std::to_string(kCols) + "]");
    const double* r = arr.as<double>();
    for (int k = 0; k < count; ++k, r += kCols) {
      const std::string rw = fw + " row " + std::to_string(k);
      for (int c : {0, 5, 6, 7})
        if (!detail::is_int_valued(r[c], -1, std::numeric_limits<int>::max()))
          throw DataError(rw + ": column " + std::to_string(c) + " is not an integer");
      SuperpixelLabel l;
      l.label = static_cast<int>(r[0]);
      l.probability = r[1];
      l.log_likelihood = {r[2], r[3], r[4]};
      l.views = static_cast<int>(r[5]);
      l.real_samples = static_cast<int>(r[6]);
      l.flags = static_cast<int>(r[7]);
      check_label(l, rw);
      v.labels.push_back(l);
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace ibrflow::data
