// Drawing strokes over an input's images (ParamSpec::strokes_over, the
// floor's scribbles): the strokes file being edited and the stroke being
// drawn. No GL: the preview panel feeds it the mouse, tests drive it.
// Every finished stroke, undo and clear is written at once (atomically), so
// nothing drawn is lost when the editor closes.
#pragma once

#include "ibrflow/strokes.h"

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::editor {

class StrokeEditor {
 public:
  // Reads `file` (missing: no strokes yet, and an empty file is written so
  // the node can read it). Throws std::invalid_argument naming the file.
  StrokeEditor(std::filesystem::path file, std::vector<std::string> labels);

  const std::filesystem::path& file() const { return file_; }
  const std::vector<std::string>& labels() const { return labels_; }
  const StrokeFile& strokes() const { return strokes_; }
  // The label new strokes get: an index into labels().
  int label() const { return label_; }
  void set_label(int i);

  // A stroke on `view`'s image, in its pixels; points closer than a pixel
  // to the last are skipped. end() saves it; false when nothing was drawn.
  void begin(const std::string& view);
  void extend(double x, double y);
  bool end();
  bool drawing() const { return drawing_; }
  const std::string& drawing_view() const { return view_; }
  const std::vector<std::array<double, 2>>& points() const { return points_; }

  // The view's last stroke removed / all of them; saved. False: none there.
  bool undo(const std::string& view) { return remove(view, false); }
  bool clear(const std::string& view) { return remove(view, true); }

 private:
  bool remove(const std::string& view, bool all);
  void save() const;

  std::filesystem::path file_;
  std::vector<std::string> labels_;
  StrokeFile strokes_;
  int label_ = 0;
  bool drawing_ = false;
  std::string view_;
  std::vector<std::array<double, 2>> points_;
};

// Where screen point (x, y) falls on an image of width x height pixels drawn
// in `rect` (x0, y0, x1, y1): its pixel coordinates, or none outside it or
// for an empty rect or image.
std::optional<std::array<double, 2>> image_pixel(const std::array<float, 4>& rect, int width, int height, float x,
                                                 float y);
// The other way: pixel (px, py) of the image on the screen.
std::array<float, 2> screen_point(const std::array<float, 4>& rect, int width, int height, double px, double py);

}  // namespace ibrflow::editor
