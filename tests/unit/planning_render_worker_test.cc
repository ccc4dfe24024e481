// The render worker (planning/render_worker.h): jobs run one at a time in
// the order posted, on one thread for the whole process when threaded (the
// thread the GL context is current on), inline otherwise; errors reach the
// caller; nothing posted outlives the worker.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "planning/render_worker.h"

namespace endoguide {
namespace {

// What a sequence of jobs saw: its order and the thread each ran on.
struct Trace {
  std::vector<int> order;
  std::vector<std::thread::id> threads;
};

Trace runJobs(bool threaded, int jobs) {
  Trace t;
  RenderWorker w(threaded);
  for (int i = 0; i < jobs; ++i)
    w.post([&t, i] {
      if (i % 3 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
      t.order.push_back(i);
      t.threads.push_back(std::this_thread::get_id());
    });
  w.wait();
  return t;
}

TEST(RenderWorker, RunsInPostedOrderThreadedOrInline) {
  for (bool threaded : {false, true}) {
    const Trace t = runJobs(threaded, 40);
    ASSERT_EQ(t.order.size(), 40u);
    for (int i = 0; i < 40; ++i) EXPECT_EQ(t.order[i], i) << "threaded " << threaded;
    for (const std::thread::id& id : t.threads) {
      if (threaded)
        EXPECT_NE(id, std::this_thread::get_id());
      else
        EXPECT_EQ(id, std::this_thread::get_id());
      EXPECT_EQ(id, t.threads.front());  // one thread for all
    }
  }
}

TEST(RenderWorker, OneThreadForTheWholeProcess) {
  const Trace a = runJobs(true, 3), b = runJobs(true, 3);
  EXPECT_EQ(a.threads.front(), b.threads.front());
}

TEST(RenderWorker, ErrorsReachTheCallerAndLaterJobsStillRun) {
  for (bool threaded : {false, true}) {
    RenderWorker w(threaded);
    std::atomic<int> ran{0};
    auto failing = w.post([] { throw std::runtime_error("no context"); });
    auto after = w.post([&ran] { ++ran; });
    EXPECT_THROW(failing.get(), std::runtime_error);
    EXPECT_NO_THROW(after.get());
    EXPECT_EQ(ran.load(), 1);
    EXPECT_THROW(w.wait(), std::runtime_error);  // the first error again
  }
}

TEST(RenderWorker, DestructorWaitsForEveryJob) {
  std::atomic<int> done{0};
  {
    RenderWorker w(true);
    for (int i = 0; i < 5; ++i)
      w.post([&done] {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        ++done;
      });
    w.post([] { throw std::runtime_error("dropped by the destructor"); });
  }  // no wait(): the destructor must still wait (and not throw)
  EXPECT_EQ(done.load(), 5);
}

}  // namespace
}  // namespace endoguide
