#include "ibrflow/detect_dnn/dnn.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::detect_dnn {

namespace {

std::string shape_text(const cv::Mat& m) {
  std::string s = "[";
  for (int i = 0; i < m.dims; ++i) s += (i ? ", " : "") + std::to_string(m.size[i]);
  return s + "]";
}

// The tensor as a 2-D float matrix, a batch of one dropped.
cv::Mat as_matrix(const cv::Mat& out) {
  if (out.dims > 3 || (out.dims == 3 && out.size[0] != 1))
    throw std::invalid_argument("output " + shape_text(out) + " is neither [N, K] nor [1, N, K] nor [1, K, N]");
  const int rows = out.dims == 3 ? out.size[1] : out.rows, cols = out.dims == 3 ? out.size[2] : out.cols;
  if (out.total() == 0) return cv::Mat(std::max(rows, 0), std::max(cols, 0), CV_32F);
  if (out.depth() != CV_32F || out.channels() != 1)
    throw std::invalid_argument("output " + shape_text(out) + " is not a float32 tensor");
  const cv::Mat c = out.isContinuous() ? out : out.clone();
  return c.dims == 2 ? c : c.reshape(1, std::vector<int>{rows, cols});
}

// Attributes per candidate that fit `known` classes (any count when 0).
bool fits_attributes(int k, int known) { return known > 0 ? (k == known + 4 || k == known + 5) : k >= 5; }

}  // namespace

std::string OutputLayout::name() const {
  std::string attrs = objectness ? "5+C" : "4+C";
  std::string s = attributes_first ? "[" + attrs + ", N]" : "[N, " + attrs + "]";
  s += " C=" + std::to_string(classes);
  if (scores_have_objectness) s += ", scores x objectness";
  switch (coords) {
    case Coords::Normalised:
      return s + ", normalised";
    case Coords::Pixels:
      return s + ", input pixels";
    case Coords::Detect:
      return s + ", input pixels or normalised";
  }
  return s;
}

OutputLayout darknet_layout(const cv::Mat& out) {
  const cv::Mat m = as_matrix(out);
  if (m.cols < 6)
    throw std::invalid_argument("Darknet output " + shape_text(out) +
                                " is not [N, 5 + C] rows of a [yolo] or [region] layer");
  OutputLayout l;
  l.objectness = true;
  l.scores_have_objectness = true;
  l.coords = OutputLayout::Coords::Normalised;
  l.classes = m.cols - 5;
  return l;
}

OutputLayout onnx_layout(const cv::Mat& out, int known_classes) {
  const cv::Mat m = as_matrix(out);
  const bool rows_fit = fits_attributes(m.cols, known_classes), first_fit = fits_attributes(m.rows, known_classes);
  if (!rows_fit && !first_fit)
    throw std::invalid_argument("ONNX output " + shape_text(out) + " is neither [1, N, 5 + C] nor [1, 4 + C, N]" +
                                (known_classes > 0 ? " for " + std::to_string(known_classes) + " classes" : ""));
  OutputLayout l;
  l.coords = OutputLayout::Coords::Detect;
  // Real exports have far more candidates than attributes.
  l.attributes_first = first_fit && (!rows_fit || m.rows < m.cols);
  const int k = l.attributes_first ? m.rows : m.cols;
  l.objectness = known_classes > 0 ? k == known_classes + 5 : (!l.attributes_first && k >= 6);
  l.classes = k - (l.objectness ? 5 : 4);
  return l;
}

std::vector<Candidate> decode_output(const cv::Mat& out, const OutputLayout& l, cv::Size input, double min_score) {
  const cv::Mat m = as_matrix(out);
  if (m.empty()) return {};
  const int first_class = l.objectness ? 5 : 4;
  const int k = l.attributes_first ? m.rows : m.cols, n = l.attributes_first ? m.cols : m.rows;
  if (k != first_class + l.classes)
    throw std::invalid_argument("output " + shape_text(out) + " does not hold the " +
                                std::to_string(first_class + l.classes) + " attributes of " + l.name());
  auto at = [&](int i, int a) { return l.attributes_first ? m.at<float>(a, i) : m.at<float>(i, a); };
  bool normalised = l.coords == OutputLayout::Coords::Normalised;
  if (l.coords == OutputLayout::Coords::Detect) {
    normalised = true;
    for (int i = 0; i < n && normalised; ++i) normalised = at(i, 0) <= 1.0001f && at(i, 1) <= 1.0001f;
  }
  const double sx = normalised ? input.width : 1.0, sy = normalised ? input.height : 1.0;
  std::vector<Candidate> found;
  for (int i = 0; i < n; ++i) {
    const double obj = l.objectness ? at(i, 4) : 1.0;
    // The score is at most the objectness unless the two are multiplied already.
    if (!l.scores_have_objectness && !(obj >= min_score)) continue;
    int best = 0;
    for (int c = 1; c < l.classes; ++c)
      if (at(i, first_class + c) > at(i, first_class + best)) best = c;
    const double p = at(i, first_class + best);
    const double score = l.scores_have_objectness ? p : obj * p;
    if (!(score >= min_score)) continue;  // also drops NaN
    const double cx = at(i, 0) * sx, cy = at(i, 1) * sy, w = at(i, 2) * sx, h = at(i, 3) * sy;
    if (!std::isfinite(cx) || !std::isfinite(cy) || !std::isfinite(w) || !std::isfinite(h)) continue;
    found.push_back({{cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2}, best, score});
  }
  return found;
}

}  // namespace ibrflow::detect_dnn
