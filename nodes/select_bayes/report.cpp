#include "ibrflow/select_bayes/report.h"

#include "ibrflow/select_bayes/bayes.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace ibrflow::select_bayes {
namespace {

std::size_t slot(int label) { return label >= 0 && label < 3 ? static_cast<std::size_t>(label) : 3; }

long long sum(const LabelCounts& c) { return c[0] + c[1] + c[2] + c[3]; }

double percent(long long part, long long whole) {
  return whole > 0 ? 100.0 * static_cast<double>(part) / static_cast<double>(whole) : 0.0;
}

json percents(const LabelCounts& c) {
  json j = json::object();
  for (std::size_t l = 0; l < kLabelNames.size(); ++l) j[kLabelNames[l]] = percent(c[l], sum(c));
  return j;
}

}  // namespace

LabelCounts count_labels(const data::LabelView& v) {
  LabelCounts c{};
  for (const auto& l : v.labels) ++c[slot(l.label)];
  return c;
}

json proportions_json(const std::vector<data::LabelView>& views) {
  json per_view = json::array();
  std::array<double, 4> mean{}, sq{};
  LabelCounts total{};
  long long fallback = 0, no_real = 0, scored = 0;
  for (const auto& v : views) {
    const LabelCounts c = count_labels(v);
    json row = percents(c);
    row["view"] = v.name;
    row["superpixels"] = v.labels.size();
    per_view.push_back(std::move(row));
    for (std::size_t l = 0; l < 4; ++l) {
      const double p = percent(c[l], sum(c));
      mean[l] += p, sq[l] += p * p, total[l] += c[l];
    }
    for (const auto& l : v.labels) {
      fallback += (l.flags & kFlagFallback) != 0;
      no_real += (l.flags & kFlagNoRealSamples) != 0;
      scored += l.views;
    }
  }
  json jm = json::object(), js = json::object(), counts = json::object();
  const double n = static_cast<double>(views.size());
  for (std::size_t l = 0; l < 4; ++l) {
    const double m = n > 0 ? mean[l] / n : 0.0;
    jm[kLabelNames[l]] = m;
    js[kLabelNames[l]] = n > 0 ? std::sqrt(std::max(0.0, sq[l] / n - m * m)) : 0.0;
    counts[kLabelNames[l]] = total[l];
  }
  counts["fallback"] = fallback;
  counts["no_real_samples"] = no_real;
  counts["superpixels"] = sum(total);
  return {{"per_view", per_view},
          {"mean", jm},
          {"std", js},
          {"counts", counts},
          {"mean_views_scored", sum(total) > 0 ? double(scored) / double(sum(total)) : 0.0}};
}

MaterialTruth read_material_truth(const Artifact& truth) {
  MaterialTruth out;
  try {
    data::Truth t = data::read_truth(truth, data::TruthParts::materials_only());
    out.names = std::move(t.materials);
    for (auto& v : t.views) out.by_view[v.name] = std::move(v.material);
  } catch (const std::runtime_error& e) {  // DataError, or the manifest's own
    throw std::invalid_argument("input 'truth': " + std::string(e.what()));
  }
  return out;
}

std::vector<int> majority_material(const cv::Mat& segmentation, int superpixels, const cv::Mat& material) {
  std::vector<std::array<int, 256>> hist(static_cast<std::size_t>(superpixels));
  for (auto& h : hist) h.fill(0);
  for (int y = 0; y < segmentation.rows; ++y) {
    const int* id = segmentation.ptr<int>(y);
    const std::uint8_t* m = material.ptr<std::uint8_t>(y);
    for (int x = 0; x < segmentation.cols; ++x)
      if (id[x] >= 0 && id[x] < superpixels) ++hist[static_cast<std::size_t>(id[x])][m[x]];
  }
  std::vector<int> out(static_cast<std::size_t>(superpixels), 0);
  for (std::size_t s = 0; s < hist.size(); ++s)
    out[s] = static_cast<int>(std::max_element(hist[s].begin(), hist[s].end()) - hist[s].begin());
  return out;
}

void add_material_counts(MaterialCounts& acc, const data::LabelView& v, const std::vector<int>& material,
                         const std::map<int, std::string>& names) {
  for (std::size_t s = 0; s < v.labels.size() && s < material.size(); ++s) {
    const auto it = names.find(material[s]);
    const std::string name = it != names.end() ? it->second : "material_" + std::to_string(material[s]);
    ++acc[name][slot(v.labels[s].label)];
  }
}

json materials_json(const MaterialCounts& c) {
  json j = json::object();
  for (const auto& [name, counts] : c) {
    json m = percents(counts);
    m["superpixels"] = sum(counts);
    j[name] = std::move(m);
  }
  return j;
}

std::string materials_csv(const MaterialCounts& c) {
  std::string out = "material,superpixels,FPLAN %,PLAN %,SWARP %,none %\n";
  for (const auto& [name, counts] : c) {
    char b[160];
    std::snprintf(b, sizeof b, "%lld,%.3f,%.3f,%.3f,%.3f\n", sum(counts), percent(counts[0], sum(counts)),
                  percent(counts[1], sum(counts)), percent(counts[2], sum(counts)), percent(counts[3], sum(counts)));
    out += name + "," + b;
  }
  return out;
}

}  // namespace ibrflow::select_bayes
