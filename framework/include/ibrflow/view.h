// Interactive views of a node's results (Falcor's split of a render pass into
// execute and renderUI): a node type may register a ViewFactory with its
// descriptor. Given the node's resolved inputs and params, the factory builds
// a NodeView; the host (`ibrflow view`, the editor's panel) owns the window,
// the GL context and the camera (ibrflow/view/controller.h) and asks the view
// for frames. Hosts know views only through the registry, so a view shows
// exactly what its node computes, with the node's own params.
//
// The framework knows nothing of what is drawn: a view lists its modes
// (mutually exclusive ways of rendering), its switches (overlays, options)
// and its anchor cameras (the input views a user snaps to).
#pragma once

#include "ibrflow/artifact.h"

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow {

// A pinhole camera in the computer-vision convention: x right, y down, z
// forward; a world point X is at x_c = R X + t in the camera and at pixel
// (fx x_c/z_c + cx, fy y_c/z_c + cy). R is row-major.
struct ViewCamera {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  std::array<double, 9> R{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> t{0, 0, 0};

  std::array<double, 3> centre() const;  // -R^T t
  bool operator==(const ViewCamera&) const = default;
};

struct ViewMode {
  std::string name;  // "PLAN"
  std::string doc;
  bool available = true;
  std::string why_not;  // when not available: what is missing
};

struct ViewSwitch {
  std::string name;  // "labels"
  std::string doc;
  bool on = false;
  char key = 0;  // host shortcut ('L'); 0: none
};

// A frame in the host's GL context. Row 0 of the texture is the image's top
// row (hosts flip when blitting to a window, whose row 0 is the bottom).
struct ViewFrame {
  unsigned framebuffer = 0;
  unsigned texture = 0;
  int width = 0, height = 0;
  double ms = 0;       // time render() took
  std::string status;  // one line for the host's title or status bar
};

class NodeView {
 public:
  virtual ~NodeView() = default;
  virtual std::vector<ViewMode> modes() const = 0;
  virtual std::string mode() const = 0;
  // Throws std::invalid_argument naming the mode and why it is unknown or
  // not available.
  virtual void set_mode(const std::string& name) = 0;
  virtual std::vector<ViewSwitch> switches() const = 0;
  // Throws std::invalid_argument for an unknown switch.
  virtual void set_switch(const std::string& name, bool on) = 0;
  // The cameras a user snaps to (the node's input views); never empty.
  virtual std::vector<ViewCamera> anchors() const = 0;
  // Draws into the view's own framebuffer with the host's context current;
  // GL objects are made on the first call. Throws std::runtime_error.
  virtual ViewFrame render(const ViewCamera& camera) = 0;
};

struct ViewRequest {
  std::string node;                        // graph node id, for messages
  std::string type;                        // its type id
  std::map<std::string, Artifact> inputs;  // linked input port -> artifact
  json params = json::object();            // resolved: defaults filled in
};

// Builds a view from the node's results. May run off the host's GL thread
// (it reads files), so it must make no GL call. Throws std::runtime_error
// naming a missing input or a bad param.
using ViewFactory = std::function<std::unique_ptr<NodeView>(const ViewRequest&)>;

}  // namespace ibrflow
