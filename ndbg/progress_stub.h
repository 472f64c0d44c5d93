// Stand-in for core/progress.h (helper D's Progress) until it is merged into main: the same API, a ticker
// thread that repeats the latest state on stderr every 1.5 s after the first second. Delete on merge: with
// core/progress.h present this header only includes it.
#pragma once
#if __has_include("core/progress.h")
#include "core/progress.h"
#else
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

namespace asmplan {

class Progress {
 public:
  Progress(std::string stage, bool enabled) : prefix_("asmplan-" + stage + ": "), enabled_(enabled) {
    if (enabled_) ticker_ = std::thread([this] { run(); });
  }
  ~Progress() {
    {
      std::lock_guard<std::mutex> g(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    if (ticker_.joinable()) ticker_.join();
  }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  void set(std::string what, long done = -1, long total = -1) {
    std::lock_guard<std::mutex> g(mu_);
    what_ = std::move(what);
    done_ = done;
    total_ = total;
  }
  void line(const std::string& text) {
    if (enabled_) std::fprintf(stderr, "%s%s\n", prefix_.c_str(), text.c_str());
  }

 private:
  void run() {
    auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait_for(lk, std::chrono::seconds(1), [this] { return stop_; });
    while (!stop_) {
      double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::string s = what_;
      if (done_ >= 0 && total_ >= 0) s += " " + std::to_string(done_) + "/" + std::to_string(total_);
      std::fprintf(stderr, "%s%s (%.1f s)\n", prefix_.c_str(), s.c_str(), t);
      cv_.wait_for(lk, std::chrono::milliseconds(1500), [this] { return stop_; });
    }
  }
  std::string prefix_;
  bool enabled_, stop_ = false;
  std::string what_ = "working";
  long done_ = -1, total_ = -1;
  std::mutex mu_;
  std::condition_variable cv_;
  std::thread ticker_;
};

}  // namespace asmplan
#endif
