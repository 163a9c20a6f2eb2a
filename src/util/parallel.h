// A fixed pool of worker threads and a blocking ParallelFor over index ranges.
//
// Work is split into chunks of `grain` indices handed out by an atomic
// counter, so the set of indices each call of `body` sees depends on timing;
// callers that need deterministic results write each index's result to its
// own slot (never accumulate across chunks in completion order).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hrad {

class ThreadPool {
 public:
  // threads == 0 means one per hardware thread. The calling thread also works,
  // so a pool of N threads starts N-1 workers.
  explicit ThreadPool(unsigned threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  unsigned thread_count() const { return static_cast<unsigned>(workers_.size()) + 1; }

  // Calls body(begin, end) over [0, n) in chunks of at most `grain`, and
  // returns when all are done. Not re-entrant: body must not call ParallelFor
  // on the same pool.
  void ParallelFor(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body);

  // The process-wide pool sized to the machine (created on first use).
  static ThreadPool& Default();

 private:
  void WorkerLoop();
  void RunChunks();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(size_t, size_t)>* body_ = nullptr;
  size_t n_ = 0, grain_ = 1;
  size_t next_ = 0;          // guarded by mutex_
  unsigned busy_ = 0;        // workers inside RunChunks, guarded by mutex_
  unsigned long generation_ = 0;
  bool stop_ = false;
};

}  // namespace hrad
