// GPU time of GL work by GL_TIME_ELAPSED queries (GL 3.3 core), read back
// only when asked, so timing does not stall the pipeline between frames.
// Measures the time the GL spends executing the commands between begin() and
// end() on its own clock, not the CPU's wall time up to glFinish: the two
// differ whenever the CPU and the GPU overlap. Make, use and destroy it on the
// thread whose context it belongs to.
//
//   gl::GpuTimer timer;
//   for (...) { timer.begin(); draw(); timer.end(); }
//   std::vector<double> ms = timer.take_ms();  // one per begin/end, in order
#pragma once

#include "ibrflow/gl/gl.h"

#include <vector>

namespace ibrflow::gl {

class GpuTimer {
 public:
  GpuTimer() = default;
  ~GpuTimer();
  GpuTimer(const GpuTimer&) = delete;
  GpuTimer& operator=(const GpuTimer&) = delete;

  // Queries do not nest: begin() while one is open throws std::logic_error.
  void begin();
  void end();
  // Waits for every ended query, returns their times in ms in begin() order
  // and recycles the query objects. An unfinished begin() throws.
  std::vector<double> take_ms();
  // Queries ended and not taken yet.
  std::size_t pending() const { return ended_; }

 private:
  std::vector<GLuint> queries_;  // pool; [0, ended_) hold results in order
  std::size_t ended_ = 0;
  bool open_ = false;
};

}  // namespace ibrflow::gl
