// One clock for every layer: wall time (steady) and this process's CPU time, read together.
#pragma once

#include <chrono>
#include <ctime>

namespace tb {

/// Seconds of CPU time used by this process so far (all threads), CLOCK_PROCESS_CPUTIME_ID.
inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// Started on construction (or restart()); reads elapsed wall and CPU seconds.
class Stopwatch {
 public:
  using Clock = std::chrono::steady_clock;
  Stopwatch() { restart(); }
  void restart() {
    wall0_ = Clock::now();
    cpu0_ = process_cpu_seconds();
  }
  double wall_s() const { return std::chrono::duration<double>(Clock::now() - wall0_).count(); }
  double cpu_s() const { return process_cpu_seconds() - cpu0_; }
  Clock::time_point started() const { return wall0_; }

 private:
  Clock::time_point wall0_;
  double cpu0_ = 0;
};

/// Adds the wall time of its own lifetime to `acc` (time inside evaluations, integrators, ...).
class ScopedTimer {
 public:
  explicit ScopedTimer(double& acc) : acc_(acc), t0_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() { acc_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& acc_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace tb
