#include "planning/render_worker.h"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

namespace endoguide {

namespace {

// The process's one render thread, started on first use; detached at exit
// (it holds no resources a static destructor needs).
class RenderThread {
 public:
  static RenderThread& instance() {
    static RenderThread* t = new RenderThread;  // never destroyed: no join at exit
    return *t;
  }
  void push(std::packaged_task<void()> job) {
    {
      std::lock_guard<std::mutex> lock(m_);
      jobs_.push_back(std::move(job));
    }
    cv_.notify_one();
  }

 private:
  RenderThread() : thread_([this] { run(); }) { thread_.detach(); }
  void run() {
    for (;;) {
      std::packaged_task<void()> job;
      {
        std::unique_lock<std::mutex> lock(m_);
        cv_.wait(lock, [this] { return !jobs_.empty(); });
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
      job();  // an exception goes into the job's future
    }
  }
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::packaged_task<void()>> jobs_;
  std::thread thread_;
};

}  // namespace

RenderWorker::~RenderWorker() {
  for (const std::shared_future<void>& f : posted_) f.wait();
}

std::shared_future<void> RenderWorker::post(std::function<void()> job) {
  std::packaged_task<void()> task(std::move(job));
  std::shared_future<void> done = task.get_future().share();
  if (threaded_)
    RenderThread::instance().push(std::move(task));
  else
    task();
  posted_.push_back(done);
  return done;
}

void RenderWorker::wait() {
  for (const std::shared_future<void>& f : posted_) f.get();
}

}  // namespace endoguide
