// Phase timers of the import stage (issue 23): wall and CPU time of one phase, printed with -v as
// "transfer 1.86 s (cpu 1.85 s)". CPU is the process's (all threads) or the calling thread's.
#pragma once
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>

namespace asmplan {

class PhaseClock {
 public:
  enum Scope { kProcess, kThread };
  explicit PhaseClock(Scope s = kProcess) : scope_(s) { restart(); }
  void restart() {
    wall0_ = std::chrono::steady_clock::now();
    cpu0_ = cpu_now();
  }
  double wall() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count(); }
  double cpu() const { return cpu_now() - cpu0_; }
  // "1.86 s (cpu 1.85 s)"
  std::string text() const { return text(wall(), cpu()); }
  static std::string text(double wall_s, double cpu_s) {
    char b[64];
    std::snprintf(b, sizeof b, "%.2f s (cpu %.2f s)", wall_s, cpu_s);
    return b;
  }

 private:
  double cpu_now() const {
    timespec ts{};
    clock_gettime(scope_ == kProcess ? CLOCK_PROCESS_CPUTIME_ID : CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  Scope scope_;
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_ = 0;
};

}  // namespace asmplan
