#include "ibrflow/detect_cars/detector.h"

#include "ibrflow/data/npy.h"

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <cstring>
#include <fstream>
#include <mutex>

namespace ibrflow::detect_cars {

using cad_database::HogMap;
using cad_database::kHogDims;

void write_detector(ArtifactWriter& out, const DetectorModel& m) {
  json comps = json::array();
  for (std::size_t k = 0; k < m.components.size(); ++k) {
    const Component& c = m.components[k];
    const std::string file = "component_" + std::to_string(k) + ".npy";
    data::write_npy<float>(out.path(file),
                           {std::size_t(c.filter_rows()), std::size_t(c.filter_cols()), std::size_t(kHogDims)},
                           c.w.data());
    comps.push_back({{"name", c.name},
                     {"sin_min", c.sin_min},
                     {"sin_max", c.sin_max},
                     {"rows", c.rows},
                     {"cols", c.cols},
                     {"pad", c.pad},
                     {"bias", c.bias},
                     {"calibration", {{"a", c.calibration.a}, {"b", c.calibration.b}}},
                     {"weights", file}});
  }
  out.write_json("model.json", {{"ibrflow_model", 1},
                                {"kind", "hog-svm-components"},
                                {"cell", m.cell},
                                {"hog_dims", kHogDims},
                                {"components", comps},
                                {"training", m.training}});
  out.meta()["kind"] = "hog-svm-components";
  out.meta()["components"] = m.components.size();
}

DetectorModel read_detector(const Artifact& a) {
  const std::string where = "detector model '" + a.dir().string() + "'";
  if (a.type() != DataType::TrainedModel) throw data::DataError(where + ": not a trained_model artifact");
  if (!a.has_file("model.json")) throw data::DataError(where + ": missing model.json");
  DetectorModel m;
  try {
    const json j = json::parse(std::ifstream(a.file("model.json")));
    if (j.value("kind", std::string()) != "hog-svm-components")
      throw data::DataError(where + ": model.json kind is '" + j.value("kind", std::string()) +
                            "', not the HOG detector's 'hog-svm-components'");
    if (j.value("hog_dims", 0) != kHogDims) throw data::DataError(where + ": HOG cells of another size");
    m.cell = j.at("cell").get<int>();
    m.training = j.value("training", json::object());
    for (const auto& c : j.at("components")) {
      Component x;
      x.name = c.at("name").get<std::string>();
      x.sin_min = c.value("sin_min", 0.0);
      x.sin_max = c.value("sin_max", 1.0);
      x.rows = c.at("rows").get<int>();
      x.cols = c.at("cols").get<int>();
      x.pad = c.at("pad").get<int>();
      x.bias = c.at("bias").get<double>();
      x.calibration.a = c.at("calibration").at("a").get<double>();
      x.calibration.b = c.at("calibration").at("b").get<double>();
      if (x.rows < 1 || x.cols < 1 || x.pad < 0 || x.rows > 200 || x.cols > 200)
        throw data::DataError(where + ": component '" + x.name + "' has a bad size");
      const std::string file = c.at("weights").get<std::string>();
      if (!a.has_file(file)) throw data::DataError(where + ": missing " + file);
      const data::NpyArray n = data::read_npy(a.file(file));
      const std::vector<std::size_t> shape{std::size_t(x.filter_rows()), std::size_t(x.filter_cols()),
                                           std::size_t(kHogDims)};
      if (n.dtype != "<f4" || n.shape != shape)
        throw data::DataError(where + ": " + file + " is not float32 [" + std::to_string(x.filter_rows()) + ", " +
                              std::to_string(x.filter_cols()) + ", " + std::to_string(kHogDims) + "]");
      x.w.resize(n.bytes.size() / sizeof(float));
      std::memcpy(x.w.data(), n.bytes.data(), n.bytes.size());
      m.components.push_back(std::move(x));
    }
  } catch (const json::exception& e) {
    throw data::DataError(where + ": malformed model.json: " + e.what());
  }
  if (m.components.empty() || m.cell < 2) throw data::DataError(where + ": no components");
  return m;
}

cv::Mat filter_response(const HogMap& map, const Component& c, int border) {
  const int fr = c.filter_rows(), fc = c.filter_cols();
  const int pr = map.rows + 2 * border, pc = map.cols + 2 * border;
  const int out_r = pr - fr + 1, out_c = pc - fc + 1;
  if (out_r <= 0 || out_c <= 0) return {};
  // The map with `border` zero cells around it, so each filter row meets one
  // contiguous run of fc cells.
  std::vector<float> padded(static_cast<std::size_t>(pr) * pc * kHogDims, 0.0f);
  for (int r = 0; r < map.rows; ++r)
    std::memcpy(padded.data() + ((static_cast<std::size_t>(r + border) * pc) + border) * kHogDims, map.at(r, 0),
                sizeof(float) * map.cols * kHogDims);
  cv::Mat out(out_r, out_c, CV_32F);
  const std::size_t span = static_cast<std::size_t>(fc) * kHogDims;
  for (int r = 0; r < out_r; ++r) {
    float* o = out.ptr<float>(r);
    for (int col = 0; col < out_c; ++col) {
      double s = c.bias;
      for (int i = 0; i < fr; ++i) {
        const float* a = padded.data() + ((static_cast<std::size_t>(r + i) * pc) + col) * kHogDims;
        const float* w = c.w.data() + static_cast<std::size_t>(i) * span;
        float acc = 0;
        for (std::size_t k = 0; k < span; ++k) acc += a[k] * w[k];
        s += acc;
      }
      o[col] = static_cast<float>(s);
    }
  }
  return out;
}

std::vector<data::Detection> detect(const cv::Mat& bgr, const DetectorModel& m, const DetectOptions& o) {
  if (bgr.empty() || bgr.type() != CV_8UC3) throw std::invalid_argument("detect: an 8-bit BGR image is needed");
  if (m.components.empty()) return {};
  // Scales: the largest makes a min_height_px car fill the smallest filter's
  // rows; each next level is 2^(-1/levels) smaller, down to where the
  // shortest filter spans the image.
  int min_rows = m.components.front().rows;
  for (const auto& c : m.components) min_rows = std::min(min_rows, c.rows);
  const double top = std::min(2.0, std::max(min_rows * m.cell / std::max(o.min_height_px, 1.0), 1e-3));
  const double step = std::pow(2.0, -1.0 / std::max(o.levels_per_octave, 1));
  std::vector<double> scales;
  for (double s = top; s * std::min(bgr.cols, bgr.rows) >= min_rows * m.cell * 0.5 && scales.size() < 200; s *= step)
    scales.push_back(s);
  std::vector<data::Detection> all;
  std::mutex lock;
  tbb::parallel_for(std::size_t(0), scales.size(), [&](std::size_t li) {
    const double s = scales[li];
    cv::Mat img;
    const cv::Size size(std::max(1, static_cast<int>(std::lround(bgr.cols * s))),
                        std::max(1, static_cast<int>(std::lround(bgr.rows * s))));
    cv::resize(bgr, img, size, 0, 0, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    const HogMap map = cad_database::hog(img, m.cell);
    if (map.rows == 0) return;
    // The scale actually applied per axis (sizes are rounded).
    const double sx = static_cast<double>(img.cols) / bgr.cols, sy = static_cast<double>(img.rows) / bgr.rows;
    std::vector<data::Detection> found;
    for (std::size_t k = 0; k < m.components.size(); ++k) {
      const Component& c = m.components[k];
      const cv::Mat resp = filter_response(map, c, o.border_cells);
      for (int r = 0; r < resp.rows; ++r) {
        const float* row = resp.ptr<float>(r);
        for (int col = 0; col < resp.cols; ++col) {
          const double margin = row[col];
          double score = margin;
          if (o.raw) {
            if (margin < o.raw_threshold) continue;
          } else {
            if (margin < -3.0) continue;  // far below any calibrated threshold worth the exp
            score = c.calibration.probability(margin);
            if (score < o.threshold) continue;
          }
          data::Detection d;
          const double cx0 = col - o.border_cells + c.pad, cy0 = r - o.border_cells + c.pad;
          // Cell k covers pixels [k cell, (k + 1) cell) of the level.
          d.box = {cx0 * m.cell / sx, cy0 * m.cell / sy, (cx0 + c.cols) * m.cell / sx, (cy0 + c.rows) * m.cell / sy};
          d.score = score;
          d.component = static_cast<int>(k);
          found.push_back(d);
        }
      }
    }
    // Keep each level's candidates small before the global suppression.
    std::vector<data::Detection> kept;
    for (int i : data::non_maximum_suppression(found, o.nms_iou)) kept.push_back(found[static_cast<std::size_t>(i)]);
    std::lock_guard<std::mutex> g(lock);
    all.insert(all.end(), kept.begin(), kept.end());
  });
  // Levels finish in any order: sort so the result does not depend on it.
  std::sort(all.begin(), all.end(), [](const data::Detection& a, const data::Detection& b) {
    return std::tie(b.score, a.box.x0, a.box.y0, a.box.x1, a.component) <
           std::tie(a.score, b.box.x0, b.box.y0, b.box.x1, b.component);
  });
  std::vector<data::Detection> out;
  for (int i : data::non_maximum_suppression(all, o.nms_iou)) {
    data::Detection d = all[static_cast<std::size_t>(i)];
    d.truncated = data::touches_border(d.box, bgr.cols, bgr.rows);
    d.box = data::clip(d.box, bgr.cols, bgr.rows);
    if (d.box.empty()) continue;
    // A window on part of a car (its cabin, a door) scores too: drop boxes
    // lying mostly inside a better one, which IoU alone keeps.
    const data::Box& a = d.box;
    const bool inside = std::any_of(out.begin(), out.end(), [&](const data::Detection& k) {
      const data::Box both{std::max(a.x0, k.box.x0), std::max(a.y0, k.box.y0), std::min(a.x1, k.box.x1),
                           std::min(a.y1, k.box.y1)};
      return both.area() > o.containment * a.area();
    });
    if (inside) continue;
    out.push_back(d);
    if (static_cast<int>(out.size()) >= o.max_detections) break;
  }
  return out;
}

}  // namespace ibrflow::detect_cars
