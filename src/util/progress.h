// A progress bar on stderr for steps that may take more than a second.
//
// It draws nothing for the first second (short steps stay silent), redraws at
// most ten times a second, and is disabled entirely when the caller says so
// (--quiet) or when stderr is not a terminal. Library code takes a Progress*
// that may be null; only the command line creates enabled ones.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace hrad {

class Progress {
 public:
  // total == 0 means an unknown amount of work (a spinner with a count).
  Progress(std::string label, uint64_t total, bool enabled);
  ~Progress();  // calls Finish()
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Thread-safe. `done` is absolute, not an increment.
  void Update(uint64_t done, const std::string& detail = {});
  void Add(uint64_t delta) { Update(done_.fetch_add(delta) + delta); }
  void Finish();

  // True when stderr is a terminal: the default for `enabled`.
  static bool StderrIsTerminal();

 private:
  void Draw(uint64_t done, const std::string& detail);

  std::string label_;
  uint64_t total_;
  bool enabled_;
  bool drawn_ = false;
  bool finished_ = false;
  std::atomic<uint64_t> done_{0};
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

// Calls progress->Update when progress is not null.
inline void ReportProgress(Progress* progress, uint64_t done) {
  if (progress) progress->Update(done);
}

}  // namespace hrad
