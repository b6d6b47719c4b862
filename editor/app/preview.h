// The preview panel: an output's images (decoded in the background) shown as
// a GL texture with a view slider, and its JSON summary. With a StrokeEditor
// it is where a node's strokes are drawn over its input's images
// (ParamSpec::strokes_over): drag on the image to draw, one label at a time.
#pragma once

#include "ibrflow/editor/preview_data.h"
#include "ibrflow/editor/stroke_editor.h"

#include <array>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <string>

namespace ibrflow::editor {

class Preview {
 public:
  Preview() = default;
  ~Preview();
  Preview(const Preview&) = delete;
  Preview& operator=(const Preview&) = delete;

  void show(const std::filesystem::path& artifact_dir, std::string title);
  // Shows the artifact's images with `strokes` drawn over them, editable;
  // `saved` is called after each change is written.
  void show_strokes(const std::filesystem::path& artifact_dir, std::string title, std::unique_ptr<StrokeEditor> strokes,
                    std::function<void()> saved);
  void clear();
  bool empty() const { return title_.empty(); }
  const std::string& title() const { return title_; }
  // True once the data is decoded (or failed).
  bool ready() const { return !loading_.valid(); }
  void draw();

  // For scripts: the stroke editor (null when not drawing strokes), a whole
  // stroke on a view's image as the mouse would draw it, the image's screen
  // rectangle (x0, y0, x1, y1) last drawn.
  StrokeEditor* strokes() { return strokes_.get(); }
  void stroke(const std::string& view, int label, const std::vector<std::array<double, 2>>& points);
  bool undo_stroke(const std::string& view);
  const std::array<float, 4>& image_rect() const { return rect_; }

 private:
  void upload();
  void stroke_controls();
  void stroke_mouse(const PreviewImage& im);
  void stroke_overlay(const PreviewImage& im) const;
  void changed(bool saved);

  std::string title_, error_;
  std::future<PreviewData> loading_;
  PreviewData data_;
  int index_ = 0, uploaded_ = -1;
  unsigned texture_ = 0;
  std::unique_ptr<StrokeEditor> strokes_;
  std::function<void()> saved_;
  std::string stroke_error_;
  std::array<float, 4> rect_{0, 0, 0, 0};
};

}  // namespace ibrflow::editor
