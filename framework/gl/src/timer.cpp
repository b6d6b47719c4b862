#include "ibrflow/gl/timer.h"

#include <stdexcept>

namespace ibrflow::gl {

GpuTimer::~GpuTimer() {
  if (!queries_.empty()) glDeleteQueries(static_cast<GLsizei>(queries_.size()), queries_.data());
}

void GpuTimer::begin() {
  if (open_) throw std::logic_error("GpuTimer::begin while a query is open");
  if (ended_ == queries_.size()) {
    GLuint q = 0;
    glCreateQueries(GL_TIME_ELAPSED, 1, &q);
    if (q == 0) throw GlError("cannot create a GL_TIME_ELAPSED query");
    queries_.push_back(q);
  }
  glBeginQuery(GL_TIME_ELAPSED, queries_[ended_]);
  open_ = true;
}

void GpuTimer::end() {
  if (!open_) throw std::logic_error("GpuTimer::end without begin");
  glEndQuery(GL_TIME_ELAPSED);
  open_ = false;
  ++ended_;
}

std::vector<double> GpuTimer::take_ms() {
  if (open_) throw std::logic_error("GpuTimer::take_ms while a query is open");
  std::vector<double> ms;
  ms.reserve(ended_);
  for (std::size_t i = 0; i < ended_; ++i) {
    GLuint64 ns = 0;
    // GL_QUERY_RESULT waits for the result: only the caller decides to stall.
    glGetQueryObjectui64v(queries_[i], GL_QUERY_RESULT, &ns);
    ms.push_back(static_cast<double>(ns) * 1e-6);
  }
  ended_ = 0;
  return ms;
}

}  // namespace ibrflow::gl
