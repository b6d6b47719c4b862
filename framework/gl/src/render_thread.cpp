#include "ibrflow/gl/render_thread.h"

#include <EGL/egl.h>

#include <memory>

namespace ibrflow::gl {

RenderThread::RenderThread(const ContextOptions& options) {
  std::promise<void> started;
  std::future<void> ready = started.get_future();
  thread_ = std::thread([this, options, &started] { loop(options, started); });
  try {
    ready.get();
  } catch (...) {
    thread_.join();  // the loop has returned after reporting the error
    throw;
  }
}

RenderThread::~RenderThread() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void RenderThread::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void RenderThread::loop(const ContextOptions& options, std::promise<void>& started) {
  Context ctx;
  try {
    ctx = Context::create(options);
    ctx.make_current();
    info_ = ctx.info();
  } catch (...) {
    started.set_exception(std::current_exception());
    return;
  }
  started.set_value();  // `started` is gone after this line
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
      if (jobs_.empty()) break;  // stop_ and nothing left
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    job();  // a packaged_task: exceptions go to the caller's future
  }
  ctx = Context();
  eglReleaseThread();
}

RenderThread& RenderThread::shared() {
  static std::mutex m;
  static RenderThread* instance = nullptr;  // deliberately leaked, see header
  std::lock_guard lock(m);
  if (!instance) instance = new RenderThread();
  return *instance;
}

}  // namespace ibrflow::gl
