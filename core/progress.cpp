// Progress ticker (see progress.h): one thread per Progress wakes every 100 ms and, after the first
// second, repeats the latest state with the elapsed time, so stderr is never silent for more than
// kLineEvery plus one wake during long work (kEchoQuiet plus one wake for a driver between two
// children), however rarely the worker calls set().
#include "core/progress.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/ioctl.h>
#include <unistd.h>

namespace asmplan {

namespace {

void write_all(const std::string& s) {
  const char* p = s.data();
  std::size_t left = s.size();
  while (left > 0) {
    ssize_t n = ::write(2, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;   // stderr closed or broken: progress is best effort
    p += n;
    left -= static_cast<std::size_t>(n);
  }
}

bool want_bar() {
  const char* mode = std::getenv("ASMPLAN_PROGRESS");
  if (mode && std::strcmp(mode, "bar") == 0) return true;
  if (mode && std::strcmp(mode, "lines") == 0) return false;
  return ::isatty(2) == 1;
}

int terminal_columns() {
  winsize w{};
  if (::ioctl(2, TIOCGWINSZ, &w) == 0 && w.ws_col >= 20) return w.ws_col;
  return 80;
}

const char* kClearLine = "\r\033[K";

}  // namespace

Progress::Progress(std::string stage, bool enabled)
    : prefix_(stage.empty() ? std::string("asmplan: ") : "asmplan-" + stage + ": "),
      enabled_(enabled),
      start_(Clock::now()),
      last_output_(start_) {
  if (!enabled_) return;
  bar_ = want_bar();
  ticker_ = std::thread([this] { run(); });
}

Progress::~Progress() {
  if (!enabled_) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  ticker_.join();
  if (bar_shown_) write_all(kClearLine);
}

void Progress::set(std::string what, long done, long total) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mu_);
  what_ = std::move(what);
  done_ = done;
  total_ = total;
}

void Progress::line(const std::string& text) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mu_);
  emit_locked(prefix_ + text + "\n", true);
}

void Progress::echo(const std::string& raw) {
  if (!enabled_ || raw.empty()) return;
  std::lock_guard<std::mutex> lock(mu_);
  emit_locked(raw, false);   // a child's bar may follow: ours comes back only when it has gone quiet
  last_echo_ = last_output_;
  any_echo_ = true;
}

void Progress::emit_locked(const std::string& text, bool redraw_bar) {
  bool shown = bar_shown_;
  write_all(shown ? kClearLine + text : text);
  bar_shown_ = false;
  last_output_ = Clock::now();
  any_output_ = true;
  if (shown && redraw_bar && text.back() == '\n') draw_bar_locked(seconds(last_output_));
}

std::string Progress::state_locked(double t) const {
  std::string s = what_;
  char buf[64];
  if (done_ >= 0 && total_ >= 0)
    std::snprintf(buf, sizeof buf, " %ld/%ld", done_, total_);
  else if (done_ >= 0)
    std::snprintf(buf, sizeof buf, " %ld", done_);
  else
    buf[0] = '\0';
  s += buf;
  std::snprintf(buf, sizeof buf, " (%.1f s)", t);
  return s + buf;
}

void Progress::draw_bar_locked(double t) {
  std::string s = prefix_ + what_;
  char buf[96];
  if (done_ >= 0 && total_ > 0) {
    const int width = 24;
    long filled = std::min<long>(width, done_ * width / total_);
    s += " [" + std::string(static_cast<std::size_t>(filled), '#') +
         std::string(static_cast<std::size_t>(width - filled), '.') + "]";
    std::snprintf(buf, sizeof buf, " %ld/%ld", done_, total_);
    s += buf;
  } else if (done_ >= 0) {
    std::snprintf(buf, sizeof buf, " %ld", done_);
    s += buf;
  }
  std::snprintf(buf, sizeof buf, " (%.1f s)", t);
  s += buf;
  std::size_t cols = static_cast<std::size_t>(terminal_columns() - 1);
  if (s.size() > cols) s.resize(cols);
  write_all(kClearLine + s);
  bar_shown_ = true;
  last_output_ = Clock::now();
  any_output_ = true;
}

void Progress::run() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    cv_.wait_for(lock, std::chrono::milliseconds(100));
    if (stop_) break;
    auto now = Clock::now();
    double t = seconds(now);
    if (t < kQuietStart) continue;
    double quiet = any_output_ ? std::chrono::duration<double>(now - last_output_).count() : t;
    // After someone else's output (a child's lines or bar passed through echo()) we wait until it has
    // gone quiet, so that a driver and its child do not take turns.
    bool others_quiet = !any_echo_ || std::chrono::duration<double>(now - last_echo_).count() >= kEchoQuiet;
    if (!others_quiet) continue;
    if (bar_) {
      if (!bar_shown_ || quiet >= kBarEvery) draw_bar_locked(t);
    } else if (!any_output_ || quiet >= kLineEvery) {
      write_all(prefix_ + state_locked(t) + "\n");
      last_output_ = now;
      any_output_ = true;
    }
  }
}

}  // namespace asmplan
