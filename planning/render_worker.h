#pragma once
// The protocol's pictures drawn beside the planner (issue 17): jobs run in
// the order posted on one render thread that lives as long as the process,
// so every GL call of the planner's views is made on the thread the shared
// OSMesa context (render/gl_context.h) is current on. With `threaded` false
// (one thread, or a process that renders on its own thread too) a job runs
// inline on the caller when posted: the same jobs in the same order, so the
// same pictures either way.
#include <functional>
#include <future>
#include <vector>

namespace endoguide {

class RenderWorker {
 public:
  explicit RenderWorker(bool threaded) : threaded_(threaded) {}
  // Waits for every job posted (their exceptions are dropped: wait() them
  // first to see them), so no job outlives what it refers to.
  ~RenderWorker();
  RenderWorker(const RenderWorker&) = delete;
  RenderWorker& operator=(const RenderWorker&) = delete;

  // Queues `job`; the future holds its exception, if any. Inline: run now.
  std::shared_future<void> post(std::function<void()> job);
  // Waits for every job posted so far; rethrows the first exception.
  void wait();
  bool threaded() const { return threaded_; }

 private:
  bool threaded_;
  std::vector<std::shared_future<void>> posted_;
};

}  // namespace endoguide
