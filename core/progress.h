// Progress of a long stage on stderr, so that no stage is ever silent for more than 2 s during long work.
// A ticker thread prints the latest state the worker set(): plain lines
//   asmplan-STAGE: <what> <done>/<total> (<t> s)
// when stderr is not a terminal, a one-line bar redrawn in place when it is. Nothing is printed for work
// that ends within about 1 s, and nothing at all when disabled (-q). Only stderr is touched.
#pragma once
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace asmplan {

class Progress {
 public:
  // `stage` names the prefix: "plan" prints "asmplan-plan: ...", "" prints "asmplan: ..." (the driver).
  // The display mode follows stderr (a
  // terminal: bar; anything else: lines); the environment variable ASMPLAN_PROGRESS=bar or =lines
  // overrides it (the driver sets it for the stages whose stderr it tees to a terminal).
  Progress(std::string stage, bool enabled);
  ~Progress();                                                   // stops the ticker, clears the bar
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // The current state: what is being done, with done/total counts when known (-1: not shown).
  // Thread-safe, cheap (a lock and a string move), no I/O.
  void set(std::string what, long done = -1, long total = -1);
  // A permanent line "asmplan-STAGE: <text>", printed now, above the bar (even when the job is short).
  void line(const std::string& text);
  // Raw text someone else wrote (complete lines from a child stage the driver tees), printed now, above
  // the bar; it counts as output, so the ticker stays quiet while children speak. Silent when disabled.
  void echo(const std::string& raw);

  // Timing of the ticker (seconds): no output before kQuietStart, a plain line whenever stderr has been
  // silent for kLineEvery, a bar redraw every kBarEvery; after echo()ed output, nothing of our own until
  // it has been quiet for kEchoQuiet (longer than a child's kLineEvery, so that a driver and its child
  // do not both tick; short enough that the gap between two children stays under 2 s).
  static constexpr double kQuietStart = 1.0, kLineEvery = 1.2, kBarEvery = 0.25, kEchoQuiet = 1.7;

 private:
  using Clock = std::chrono::steady_clock;
  void run();
  void emit_locked(const std::string& text, bool redraw_bar);   // writes text above the bar, with mu_ held
  std::string state_locked(double t) const;    // "<what> <done>/<total> (<t> s)"
  void draw_bar_locked(double t);
  double seconds(Clock::time_point p) const { return std::chrono::duration<double>(p - start_).count(); }

  std::string prefix_;
  bool enabled_ = false, bar_ = false, bar_shown_ = false, stop_ = false;
  Clock::time_point start_, last_output_, last_echo_;
  bool any_output_ = false, any_echo_ = false;
  std::string what_ = "working";
  long done_ = -1, total_ = -1;
  std::mutex mu_;
  std::condition_variable cv_;
  std::thread ticker_;
};

}  // namespace asmplan
