#include "model/base/parallel_tasks.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "model/base/check.h"

namespace endoguide {

namespace {

thread_local bool insideTask = false;  // this thread runs a pool task

class Pool {
 public:
  explicit Pool(int workers) {
    for (int w = 1; w < workers; ++w) threads_.emplace_back([this, w] { loop(w); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    for (auto& t : threads_) t.join();
  }
  int workers() const { return int(threads_.size()) + 1; }

  void run(int tasks, const std::function<void(int, int)>& task) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = &task;
      tasks_ = tasks;
      next_ = 0;
      busy_ = int(threads_.size());
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    work(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return busy_ == 0; });
    task_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void work(int worker) {
    for (;;) {
      const int i = next_.fetch_add(1);
      if (i >= tasks_) return;
      try {
        CHECK(worker >= 0 && worker < workers());
        insideTask = true;
        (*task_)(i, worker);
        insideTask = false;
      } catch (...) {
        insideTask = false;
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }
  void loop(int worker) {
    long seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return quit_ || generation_ != seen; });
        if (quit_) return;
        seen = generation_;
      }
      work(worker);
      std::lock_guard<std::mutex> lock(mutex_);
      if (--busy_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int, int)>* task_ = nullptr;
  int tasks_ = 0, busy_ = 0;
  std::atomic<int> next_{0};
  long generation_ = 0;
  bool quit_ = false;
  std::exception_ptr error_;
};

std::mutex poolMutex;
std::atomic<int> defaultThreads{0};

}  // namespace

void setDefaultThreads(int threads) {
  defaultThreads.store(std::max(0, threads));
}

int workerCount(int threads) {
  if (threads <= 0) threads = defaultThreads.load();
  const int hw = std::max(1u, std::thread::hardware_concurrency());
  return std::clamp(threads <= 0 ? hw : threads, 1, 64);
}

void parallelTasks(int tasks, int threads, const std::function<void(int, int)>& task) {
  const int workers = std::min(workerCount(threads), tasks);
  if (workers <= 1 || insideTask) {
    for (int i = 0; i < tasks; ++i) task(i, 0);
    return;
  }
  // One pool per worker count, created on first use; one run at a time.
  static std::vector<std::unique_ptr<Pool>> pools(65);
  std::lock_guard<std::mutex> lock(poolMutex);
  auto& pool = pools[workers];
  if (!pool) pool = std::make_unique<Pool>(workers);
  pool->run(tasks, task);
}

}  // namespace endoguide
