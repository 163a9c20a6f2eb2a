// IoTimer: adds the seconds of its scope to a counter (a store's
// StorageStats::io_seconds).
#pragma once

#include <chrono>

namespace hrad::storage {

class IoTimer {
 public:
  explicit IoTimer(double& seconds) : seconds_(seconds), start_(std::chrono::steady_clock::now()) {}
  ~IoTimer() { seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  IoTimer(const IoTimer&) = delete;
  IoTimer& operator=(const IoTimer&) = delete;

 private:
  double& seconds_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace hrad::storage
