// The editor's panel around a node's interactive view (ibrflow/view.h): the
// view comes from the node type's descriptor in the registry, is fed the
// artifacts linked to the node's inputs and its resolved params, and is
// flown with the same controller and keys as `ibrflow view` while the panel
// is hovered (ibrflow/view/controller.h). The view draws into the editor's
// GL context; a frame is rendered only when the camera or a switch changed.
#pragma once

#include "ibrflow/view.h"
#include "ibrflow/view/controller.h"

#include <array>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <string>

namespace ibrflow::editor {

class ViewPanel {
 public:
  ViewPanel() = default;
  ~ViewPanel();
  ViewPanel(const ViewPanel&) = delete;
  ViewPanel& operator=(const ViewPanel&) = delete;

  // Builds the view in the background (`factory` reads the inputs: port ->
  // artifact folder, as linked_input_artifacts gives them); its GL objects
  // are made on the next draw. `mode`: one of the view's modes, empty for
  // its own. The same node, inputs and params again keep the view (and what
  // it prepared) and only switch the mode. `path_file`: where the recorded
  // camera path is saved (empty: the graph is not saved yet).
  void open(const ViewFactory& factory, ViewRequest request, const std::map<std::string, std::filesystem::path>& inputs,
            const std::string& mode = "", std::filesystem::path path_file = {});
  void close();
  bool is_open() const { return open_; }
  const std::string& node() const { return request_.node; }
  // Draws the panel (a floating window, first placed at x, y) and renders a
  // frame when needed.
  void draw(float x, float y);
  // Frames to come without input: the view loading, a key held, a switch.
  bool busy() const { return open_ && (loading() || active_ || dirty_); }

  // For scripts and tests: frames rendered since open(), the error that
  // stopped the panel (inputs unreadable, GL), whether it still loads.
  int frames_rendered() const { return frames_; }
  const std::string& error() const { return error_; }
  bool loading() const { return loading_.valid(); }
  // The panel and its image in screen pixels (x0, y0, x1, y1); empty when closed.
  std::map<std::string, std::array<float, 4>> rects() const { return rects_; }
  // The recorded path's keyframes (K or the panel's button).
  std::size_t keyframes() const { return camera_ ? camera_->path().keys.size() : 0; }
  void save_path();  // throws std::runtime_error naming the file
  // The last frame as the view rendered it (its size, row 0 on top), RGB PNG.
  void save_frame(const std::filesystem::path& png) const;

 private:
  void controls();
  void image();
  void keys(float dt);

  bool open_ = false;
  ViewRequest request_;  // node, type, params (inputs opened by the loader)
  std::map<std::string, std::filesystem::path> input_dirs_;
  std::string mode_, error_, message_;
  std::filesystem::path path_file_;
  std::future<std::unique_ptr<NodeView>> loading_;
  std::unique_ptr<NodeView> view_;
  std::unique_ptr<view::CameraController> camera_;
  ViewFrame last_;
  int frames_ = 0;
  bool dirty_ = true;    // render on the next draw
  bool active_ = false;  // the camera moved this frame (keys, drag)
  std::map<std::string, std::array<float, 4>> rects_;
};

}  // namespace ibrflow::editor
