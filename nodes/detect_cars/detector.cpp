#include "ibrflow/detect_cars/detector.h"

#include "ibrflow/data/npy.h"
#include "ibrflow/detect_cars/cnn.h"

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <tuple>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>

namespace ibrflow::detect_cars {

using cad_database::HogMap;
using cad_database::kHogDims;

void write_detector(ArtifactWriter& out, const DetectorModel& m) {
  const bool cnn = m.kind == "cnn";
  json comps = json::array();
  for (std::size_t k = 0; k < m.components.size(); ++k) {
    const Component& c = m.components[k];
    const std::string file = cnn ? "" : "component_" + std::to_string(k) + ".npy";
    if (!cnn)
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
  json j = {{"ibrflow_model", 1}, {"kind", m.kind}, {"cell", m.cell}, {"components", comps}, {"training", m.training}};
  if (cnn)
    write_cnn(out, m, j);
  else
    j["hog_dims"] = kHogDims;
  out.write_json("model.json", j);
  out.meta()["kind"] = m.kind;
  out.meta()["components"] = m.components.size();
}

DetectorModel read_detector(const Artifact& a) {
  const std::string where = "detector model '" + a.dir().string() + "'";
  if (a.type() != DataType::TrainedModel) throw data::DataError(where + ": not a trained_model artifact");
  if (!a.has_file("model.json")) throw data::DataError(where + ": missing model.json");
  DetectorModel m;
  try {
    const json j = json::parse(std::ifstream(a.file("model.json")));
    m.kind = j.value("kind", std::string());
    const bool cnn = m.kind == "cnn";
    if (m.kind != "hog-svm-components" && !cnn)
      throw data::DataError(where + ": model.json kind is '" + m.kind +
                            "', not one of ibr.detect.cars' 'hog-svm-components' or 'cnn'");
    if (!cnn && j.value("hog_dims", 0) != kHogDims) throw data::DataError(where + ": HOG cells of another size");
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
      if (cnn) {
        m.components.push_back(std::move(x));
        continue;
      }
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
    if (m.components.empty() || m.cell < 2) throw data::DataError(where + ": no components");
    if (cnn) {
      if (m.cell != 8) throw data::DataError(where + ": a CNN has 8-px cells, not " + std::to_string(m.cell));
      m.cnn = read_cnn(a, j, m.components);
    }
  } catch (const json::exception& e) {
    throw data::DataError(where + ": malformed model.json: " + e.what());
  }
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

bool local_maximum(const cv::Mat& m, int r, int c) {
  const float v = m.at<float>(r, c);
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc) {
      const int rr = r + dr, cc = c + dc;
      if ((dr || dc) && rr >= 0 && cc >= 0 && rr < m.rows && cc < m.cols && m.at<float>(rr, cc) > v) return false;
    }
  return true;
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
  const double min_log_odds = o.threshold <= 0   ? -std::numeric_limits<double>::infinity()
                              : o.threshold >= 1 ? std::numeric_limits<double>::infinity()
                                                 : std::log(o.threshold / (1 - o.threshold));
  const bool cnn = m.kind == "cnn";
  if (cnn && !m.cnn) throw std::invalid_argument("detect: a CNN model without its network");
  const auto level = [&](std::size_t li) {
    const double s = scales[li];
    cv::Mat img;
    const cv::Size size(std::max(1, static_cast<int>(std::lround(bgr.cols * s))),
                        std::max(1, static_cast<int>(std::lround(bgr.rows * s))));
    cv::resize(bgr, img, size, 0, 0, s < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    std::vector<cv::Mat> responses;
    if (cnn) {
      responses = cnn_responses(*m.cnn, img, o.border_cells);
    } else {
      const HogMap map = cad_database::hog(img, m.cell);
      if (map.rows == 0) return;
      for (const auto& c : m.components) responses.push_back(filter_response(map, c, o.border_cells));
    }
    // The scale actually applied per axis (sizes are rounded).
    const double sx = static_cast<double>(img.cols) / bgr.cols, sy = static_cast<double>(img.rows) / bgr.rows;
    std::vector<data::Detection> found;
    for (std::size_t k = 0; k < m.components.size(); ++k) {
      const Component& c = m.components[k];
      const cv::Mat& resp = responses[k];
      for (int r = 0; r < resp.rows; ++r) {
        const float* row = resp.ptr<float>(r);
        for (int col = 0; col < resp.cols; ++col) {
          const double margin = row[col];
          // Ranked by log-odds until the end: probabilities of confident
          // windows all round to 1.0, and a car's parts would tie with it.
          double score = margin;
          if (o.raw) {
            if (margin < o.raw_threshold) continue;
          } else {
            score = -(c.calibration.a * margin + c.calibration.b);
            if (!(score >= min_log_odds)) continue;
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
  };
  // libtorch spreads each level over its own threads.
  if (cnn)
    for (std::size_t li = 0; li < scales.size(); ++li) level(li);
  else
    tbb::parallel_for(std::size_t(0), scales.size(), level);
  // Levels finish in any order: sort so the result does not depend on it.
  std::sort(all.begin(), all.end(), [](const data::Detection& a, const data::Detection& b) {
    return std::tie(b.score, a.box.x0, a.box.y0, a.box.x1, a.component) <
           std::tie(a.score, b.box.x0, b.box.y0, b.box.x1, b.component);
  });
  std::vector<data::Detection> out;
  for (int i : data::non_maximum_suppression(all, o.nms_iou)) {
    data::Detection d = all[static_cast<std::size_t>(i)];
    d.truncated = data::touches_border(d.box, bgr.cols, bgr.rows);
    const double window = d.box.area();
    d.box = data::clip(d.box, bgr.cols, bgr.rows);
    // A window mostly past the border matches grey and a sliver of image:
    // as large as the whole view at coarse levels, it is no car.
    if (d.box.empty() || d.box.area() < o.min_visible * window) continue;
    // A window on part of a car (its cabin, a door) scores too: drop boxes
    // lying mostly inside a better one, which IoU alone keeps.
    const data::Box& a = d.box;
    const bool inside = std::any_of(out.begin(), out.end(), [&](const data::Detection& k) {
      const data::Box both{std::max(a.x0, k.box.x0), std::max(a.y0, k.box.y0), std::min(a.x1, k.box.x1),
                           std::min(a.y1, k.box.y1)};
      return both.area() > o.containment * a.area();
    });
    if (inside) continue;
    if (!o.raw) d.score = 1 / (1 + std::exp(-d.score));
    out.push_back(d);
    if (static_cast<int>(out.size()) >= o.max_detections) break;
  }
  return out;
}

}  // namespace ibrflow::detect_cars
