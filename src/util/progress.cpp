#include "util/progress.h"

#include <unistd.h>

#include <cstdio>

namespace hrad {

using Clock = std::chrono::steady_clock;

Progress::Progress(std::string label, uint64_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled), start_(Clock::now()) {}

Progress::~Progress() { Finish(); }

bool Progress::StderrIsTerminal() { return isatty(STDERR_FILENO) == 1; }

void Progress::Update(uint64_t done, const std::string& detail) {
  done_.store(done, std::memory_order_relaxed);
  if (!enabled_) return;
  auto now = Clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  if (now - start_ < std::chrono::seconds(1)) return;
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  Draw(done, detail);
}

void Progress::Draw(uint64_t done, const std::string& detail) {
  double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  char line[256];
  if (total_ > 0) {
    double frac = static_cast<double>(done) / static_cast<double>(total_);
    if (frac > 1.0) frac = 1.0;
    constexpr int kWidth = 30;
    int filled = static_cast<int>(frac * kWidth);
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(kWidth, '.');
    double eta = frac > 0.0 ? elapsed * (1.0 - frac) / frac : 0.0;
    std::snprintf(line, sizeof line, "\r%s [%s] %5.1f%% %.0fs ETA %.0fs %s", label_.c_str(),
                  bar.c_str(), 100.0 * frac, elapsed, eta, detail.c_str());
  } else {
    std::snprintf(line, sizeof line, "\r%s %llu %.0fs %s", label_.c_str(),
                  static_cast<unsigned long long>(done), elapsed, detail.c_str());
  }
  std::fputs(line, stderr);
  std::fputs("\x1b[K", stderr);  // clear the rest of the line
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_ && drawn_) {
    Draw(total_ > 0 ? total_ : done_.load(), "done");
    std::fputc('\n', stderr);
  }
}

}  // namespace hrad
