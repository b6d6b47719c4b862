// One thread that owns a GL context and runs the GL work of every caller, so
// node code on any pool thread can render without ever making a context
// current itself (and without two threads fighting over one context).
//
//   gl::RenderThread& rt = gl::RenderThread::shared();
//   PixelBuffer px = rt.run([&] { fbo.bind(); draw(); return fbo.read(0); });
//
// run() blocks until the job is done and passes its result or exception back.
// Jobs run one at a time in submission order. GL objects made in a job
// belong to that thread's context: create, use and delete them in jobs.
#pragma once

#include "ibrflow/gl/context.h"

#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <type_traits>

namespace ibrflow::gl {

class RenderThread {
 public:
  // Starts the thread and creates its context there; throws GlError (from
  // Context::create) when no context can be had.
  explicit RenderThread(const ContextOptions& options = {});
  // Finishes queued jobs, destroys the context on its thread and joins.
  ~RenderThread();
  RenderThread(const RenderThread&) = delete;
  RenderThread& operator=(const RenderThread&) = delete;

  // The process-wide render thread of this library copy, made on first use.
  // When no context can be made, every call throws the same GlError (and
  // tries again), so a missing driver is a clear node error, not a crash.
  // Never destroyed: tearing a context down during exit races with the GL
  // driver's own exit handlers; the idle thread ends with the process.
  static RenderThread& shared();

  const ContextInfo& info() const { return info_; }
  bool on_this_thread() const { return std::this_thread::get_id() == thread_.get_id(); }

  template <class F>
  std::invoke_result_t<F&> run(F&& f) {
    using R = std::invoke_result_t<F&>;
    // A job that calls run() again would wait on itself.
    if (on_this_thread()) return f();
    std::packaged_task<R()> task([&f]() -> R { return f(); });
    std::future<R> done = task.get_future();
    post([&task] { task(); });
    return done.get();
  }

 private:
  void post(std::function<void()> job);
  void loop(const ContextOptions& options, std::promise<void>& started);

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  ContextInfo info_;
  std::thread thread_;
};

}  // namespace ibrflow::gl
