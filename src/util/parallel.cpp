#include "util/parallel.h"

#include <algorithm>

namespace hrad {

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

ThreadPool& ThreadPool::Default() {
  static ThreadPool pool;
  return pool;
}

void ThreadPool::RunChunks() {
  // Called with mutex_ held; releases it while running chunks.
  while (next_ < n_) {
    size_t begin = next_;
    size_t end = std::min(n_, begin + grain_);
    next_ = end;
    const auto* body = body_;
    mutex_.unlock();
    (*body)(begin, end);
    mutex_.lock();
  }
}

void ThreadPool::WorkerLoop() {
  unsigned long seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    ++busy_;
    RunChunks();
    --busy_;
    if (busy_ == 0) done_.notify_all();
  }
}

void ThreadPool::ParallelFor(size_t n, size_t grain,
                             const std::function<void(size_t, size_t)>& body) {
  if (n == 0) return;
  grain = std::max<size_t>(1, grain);
  if (workers_.empty() || n <= grain) {
    body(0, n);
    return;
  }
  std::unique_lock<std::mutex> lock(mutex_);
  body_ = &body;
  n_ = n;
  grain_ = grain;
  next_ = 0;
  ++generation_;
  wake_.notify_all();
  RunChunks();
  done_.wait(lock, [&] { return busy_ == 0; });
  body_ = nullptr;
  n_ = 0;
}

}  // namespace hrad
