#pragma once
// A small persistent pool of worker threads for the instrument model's
// independent trees (the (u, v)-approximation, Alg. 1.1). Tasks are
// indexed; callers write results into slots by task index and reduce in
// index order, so results do not depend on the number of threads.
#include <functional>

namespace endoguide {

// Runs task(i, worker) for i in [0, tasks) on up to `threads` threads
// (0 = the default below; 1 = inline on the caller). worker is in
// [0, workerCount(threads)) and no two concurrent tasks share it. Called
// from inside a task, it runs inline (no nested pools, no deadlock).
void parallelTasks(int tasks, int threads, const std::function<void(int task, int worker)>& task);
int workerCount(int threads);

// What threads = 0 means: `threads` (the global --threads option) if > 0,
// else the hardware's concurrency.
void setDefaultThreads(int threads);

}  // namespace endoguide
