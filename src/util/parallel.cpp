#include "util/parallel.h"

#include <algorithm>
#include <chrono>

namespace hrad {
namespace {

// How long a worker spins for the next call, and the caller for the last
// chunk, before sleeping. Long enough to span the gaps between the shooting
// solver's batches (tens of microseconds), short enough that a pool left
// idle gives its core back at once. Measured: doc/shooting.md, "Threads".
constexpr auto kSpin = std::chrono::microseconds(200);

inline void CpuRelax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Spins until done() holds or kSpin has passed; whether it holds.
template <class Done>
bool SpinFor(Done done) {
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (;;) {
    for (int i = 0; i < 64; ++i) {
      if (done()) return true;
      CpuRelax();
    }
    if (std::chrono::steady_clock::now() >= until) return done();
  }
}

}  // namespace

ThreadPool::ThreadPool(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  for (unsigned i = 1; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

ThreadPool& ThreadPool::Default() {
  static ThreadPool pool;
  return pool;
}

void ThreadPool::RunChunks(const Body& body, size_t n, size_t grain) {
  for (;;) {
    const size_t begin = next_.fetch_add(grain, std::memory_order_relaxed);
    if (begin >= n) return;
    body(begin, std::min(n, begin + grain));
  }
}

void ThreadPool::WorkerLoop() {
  uint64_t seen = 0;
  for (;;) {
    if (!SpinFor([&] { return generation_.load(std::memory_order_acquire) != seen; })) {
      std::unique_lock<std::mutex> lock(mutex_);
      ++sleeping_;
      wake_.wait(lock, [&] { return generation_.load(std::memory_order_relaxed) != seen; });
      --sleeping_;
    }
    std::unique_lock<std::mutex> lock(mutex_);
    if (stop_) return;
    seen = generation_.load(std::memory_order_relaxed);
    // Joined under the lock, so that the caller cannot end the call (and
    // change it) between this check and busy_: a call whose chunks are all
    // taken, or one already ended (n_ 0), is left alone.
    if (next_.load(std::memory_order_relaxed) >= n_) continue;
    busy_.fetch_add(1, std::memory_order_relaxed);
    const Body* body = body_;
    const size_t n = n_, grain = grain_;
    lock.unlock();
    RunChunks(*body, n, grain);
    lock.lock();
    if (busy_.fetch_sub(1, std::memory_order_release) == 1 && caller_waiting_) done_.notify_one();
  }
}

void ThreadPool::ParallelFor(size_t n, size_t grain, const Body& body) {
  if (n == 0) return;
  grain = std::max<size_t>(1, grain);
  if (workers_.empty() || n <= grain) {
    body(0, n);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    body_ = &body;
    n_ = n;
    grain_ = grain;
    next_.store(0, std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
    if (sleeping_ > 0) wake_.notify_all();
  }
  RunChunks(body, n, grain);
  SpinFor([&] { return busy_.load(std::memory_order_acquire) == 0; });
  // The lock, taken whether or not the spin saw the workers done, orders
  // their writes before the caller's reads.
  std::unique_lock<std::mutex> lock(mutex_);
  caller_waiting_ = true;
  done_.wait(lock, [&] { return busy_.load(std::memory_order_relaxed) == 0; });
  caller_waiting_ = false;
  body_ = nullptr;
  n_ = 0;
}

}  // namespace hrad
