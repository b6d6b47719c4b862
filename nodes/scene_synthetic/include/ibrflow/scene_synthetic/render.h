// Renders a SceneModel from pinhole cameras with OpenGL (headless EGL):
// colour and the ground truth per pixel. Follows the Scene conventions
// exactly: pixel (i, j) is the ray through (i + 0.5, j + 0.5), row 0 is the
// top, depth is camera-space Z.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/gl/context.h"
#include "ibrflow/scene_synthetic/model.h"

#include <opencv2/core.hpp>

#include <memory>

namespace ibrflow::gl {
class RenderThread;
}

namespace ibrflow::scene_synthetic {

struct ViewRender {
  cv::Mat rgb;       // CV_8UC3, BGR, sRGB-encoded, no antialiasing
  cv::Mat depth;     // CV_32F, camera-space Z in scene units; 0 where no surface
  cv::Mat normal;    // CV_32FC3, world-space unit normal (x, y, z), turned towards the
                     // camera (surfaces are two-sided); (0, 0, 0) where no surface
  cv::Mat material;  // CV_8U, Material ids (model.h)
  cv::Mat instance;  // CV_16U, MeshPart::instance of the surface seen; 0 = none
};

class Renderer {
 public:
  // Uploads the model to the GL context of `thread` (gl::RenderThread::shared()
  // when null); throws gl::GlError when there is no context or a shader fails.
  explicit Renderer(const SceneModel& model, gl::RenderThread* thread = nullptr);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Renders one view and reads it back (so it has finished on the GPU when
  // this returns). Safe from any thread; calls are serialised on the render
  // thread. Throws gl::GlError for an image larger than the GL allows.
  ViewRender render(const data::Camera& camera);
  // Draws one view and waits for it (glFinish) without reading it back: the
  // GL cost alone, for benchmarks.
  void draw(const data::Camera& camera);
  const gl::ContextInfo& gl_info() const;

 private:
  struct Gpu;
  gl::RenderThread* thread_;
  std::unique_ptr<Gpu> gpu_;  // touched only on the render thread
};

}  // namespace ibrflow::scene_synthetic
