#include "ibrflow/editor/stroke_editor.h"

#include <cmath>
#include <stdexcept>

namespace ibrflow::editor {

StrokeEditor::StrokeEditor(std::filesystem::path file, std::vector<std::string> labels)
    : file_(std::move(file)), labels_(std::move(labels)) {
  if (labels_.empty()) throw std::invalid_argument(file_.string() + ": strokes need at least one label");
  const bool existed = std::filesystem::exists(file_);
  strokes_ = read_strokes(file_, labels_);
  if (!existed) {
    try {
      save();
    } catch (const std::exception& e) {
      throw std::invalid_argument(e.what());
    }
  }
}

void StrokeEditor::set_label(int i) {
  if (i < 0 || i >= static_cast<int>(labels_.size()))
    throw std::invalid_argument("stroke label " + std::to_string(i) + " of " + std::to_string(labels_.size()));
  label_ = i;
}

void StrokeEditor::begin(const std::string& view) {
  drawing_ = true;
  view_ = view;
  points_.clear();
}

void StrokeEditor::extend(double x, double y) {
  if (!drawing_ || !std::isfinite(x) || !std::isfinite(y)) return;
  if (!points_.empty() && std::hypot(x - points_.back()[0], y - points_.back()[1]) < 1.0) return;
  points_.push_back({x, y});
}

bool StrokeEditor::end() {
  if (!drawing_) return false;
  drawing_ = false;
  if (points_.empty()) return false;
  strokes_.views[view_].push_back({labels_[static_cast<std::size_t>(label_)], std::move(points_)});
  points_.clear();
  save();
  return true;
}

bool StrokeEditor::remove(const std::string& view, bool all) {
  auto it = strokes_.views.find(view);
  if (it == strokes_.views.end() || it->second.empty()) return false;
  if (all)
    it->second.clear();
  else
    it->second.pop_back();
  save();
  return true;
}

void StrokeEditor::save() const { write_strokes(file_, strokes_); }

std::optional<std::array<double, 2>> image_pixel(const std::array<float, 4>& r, int width, int height, float x,
                                                 float y) {
  const float w = r[2] - r[0], h = r[3] - r[1];
  if (!(w > 0 && h > 0) || width <= 0 || height <= 0 || x < r[0] || y < r[1] || x >= r[2] || y >= r[3]) return {};
  return std::array<double, 2>{static_cast<double>(x - r[0]) / w * width, static_cast<double>(y - r[1]) / h * height};
}

std::array<float, 2> screen_point(const std::array<float, 4>& r, int width, int height, double px, double py) {
  const double sx = width > 0 ? (r[2] - r[0]) / static_cast<double>(width) : 0.0;
  const double sy = height > 0 ? (r[3] - r[1]) / static_cast<double>(height) : 0.0;
  return {static_cast<float>(r[0] + px * sx), static_cast<float>(r[1] + py * sy)};
}

}  // namespace ibrflow::editor
