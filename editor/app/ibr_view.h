// The embedded selective-IBR viewer: a panel around nodes/render_ibr's
// Renderer, fed by the artifacts linked to an ibr.render.* node's inputs.
// Fly with WASD/QE and the arrows (Shift: faster) or drag on the image while
// the panel is hovered; switch method and solver, snap to the input views.
// The Renderer draws into its own framebuffer in the editor's GL context; a
// frame is rendered only when the camera or a switch changed.
#pragma once

#include "ibrflow/render_ibr/node_params.h"

#include <array>
#include <filesystem>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace ibrflow::editor {

class IbrView {
 public:
  IbrView();
  ~IbrView();
  IbrView(const IbrView&) = delete;
  IbrView& operator=(const IbrView&) = delete;

  // Reads the source views in the background (port -> artifact folder, as
  // linked_input_artifacts gives them); the renderer is built on the next
  // draw. `method`: FPLAN, PLAN, SWARP, Selective or ULR (empty: Selective
  // when labels are linked, else FPLAN). Throws std::runtime_error naming a
  // missing input or an unknown method.
  // `params`: the node's params as options; the panel renders with them
  // (views, ring, z-test, proxy, solver), as the node would.
  void open(const std::string& node, const std::map<std::string, std::filesystem::path>& inputs,
            const std::string& method = "", const render_ibr::NodeParams& params = {});
  void close();
  bool is_open() const { return open_; }
  const std::string& node() const { return node_; }
  // Draws the panel (a floating window, first placed at x, y) and renders a
  // frame when needed.
  void draw(float x, float y);
  // Frames to come without input: sources loading, a key held, a switch.
  bool busy() const { return open_ && (loading() || active_ || dirty_); }

  // For scripts and tests: frames rendered since open(), the error that
  // stopped the panel (sources unreadable, no GL 4.5), whether it still loads.
  int frames_rendered() const { return frames_; }
  const std::string& error() const { return error_; }
  bool loading() const;
  // The panel and its image in screen pixels (x0, y0, x1, y1); empty when closed.
  std::map<std::string, std::array<float, 4>> rects() const { return rects_; }

  struct State;  // renderer, camera and switches (ibr_view.cpp)

 private:
  void build_renderer();
  void controls();
  void image();
  void fly(float dt);

  bool open_ = false;
  std::string node_, error_;
  std::future<std::shared_ptr<State>> loading_;
  std::shared_ptr<State> s_;
  int frames_ = 0;
  bool dirty_ = true;    // render on the next draw
  bool active_ = false;  // the camera moved this frame (keys, drag)
  std::map<std::string, std::array<float, 4>> rects_;
};

}  // namespace ibrflow::editor
