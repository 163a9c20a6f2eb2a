// A fixed pool of worker threads and a blocking ParallelFor over index ranges.
//
// Work is split into chunks of `grain` indices handed out by an atomic
// counter, so the set of indices each call of `body` sees depends on timing;
// callers that need deterministic results write each index's result to its
// own slot (never accumulate across chunks in completion order).
//
// Built for many small calls in a row (the shooting solver hands the pool a
// few links at a time, some 20,000 calls a second): a worker that has just
// finished waits a short while spinning before it sleeps, and the caller
// spins a short while for the last chunk before it sleeps, so that a call
// costs no system call when calls come close together. Sleeping workers
// are woken through a condition variable, so an idle pool costs nothing.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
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
  // returns when all are done; what the calls wrote is then visible to the
  // caller. Not re-entrant: body must not call ParallelFor on the same pool.
  void ParallelFor(size_t n, size_t grain, const std::function<void(size_t, size_t)>& body);

  // The process-wide pool sized to the machine (created on first use).
  static ThreadPool& Default();

 private:
  using Body = std::function<void(size_t, size_t)>;
  void WorkerLoop();
  // Claims and runs chunks of the current call until none is left.
  void RunChunks(const Body& body, size_t n, size_t grain);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;  // a worker sleeps here between calls
  std::condition_variable done_;  // the caller sleeps here for the last chunk
  // The current call, written under mutex_ while no worker runs one.
  const Body* body_ = nullptr;
  size_t n_ = 0, grain_ = 1;
  std::atomic<size_t> next_{0};          // the next chunk's first index
  std::atomic<unsigned> busy_{0};        // workers inside RunChunks (changed under mutex_)
  std::atomic<uint64_t> generation_{0};  // moves with every call and at the end
  unsigned sleeping_ = 0;                // workers waiting on wake_, guarded by mutex_
  bool caller_waiting_ = false;          // the caller waits on done_, guarded by mutex_
  bool stop_ = false;                    // guarded by mutex_
};

}  // namespace hrad
