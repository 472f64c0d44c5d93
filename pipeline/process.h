// Running the stage executables as child processes: fork/exec, wall time and the child's resource use
// (wait4 rusage: user and system time, peak resident memory), optional capture of stdout and a tee of
// stderr that keeps its last lines for the report.
#pragma once
#include <functional>
#include <string>
#include <vector>

namespace asmplan {

struct ChildResult {
  int exit_code = 0;          // the child's exit status; 128 + signal when it was killed by a signal
  int signal = 0;             // the signal that killed it, 0 if it exited
  bool timed_out = false;     // killed because ChildOptions::timeout_s passed
  bool launched = true;       // false when exec failed (exit_code is then 127)
  double wall_s = 0, user_s = 0, sys_s = 0;
  long max_rss_kb = 0;        // ru_maxrss of the child
  std::string out;            // stdout, when captured
  std::vector<std::string> last_err_lines;   // the last lines the child wrote to stderr, when teed (a progress
                                             // bar's redraws removed: the text after the last carriage return)
  std::string first_error_line;              // the first stderr line containing "error" (any case), when teed
};

struct ChildOptions {
  bool capture_stdout = false;   // else inherited
  bool tee_stderr = false;       // copy the child's stderr to ours, keeping the last lines
  bool silence_stderr = false;   // with tee_stderr: keep the lines but do not copy them
  std::size_t keep_lines = 20;
  double timeout_s = 0;          // > 0: kill the child (SIGKILL) after this many seconds
  // With tee_stderr and not silence_stderr: called with what the child wrote, instead of writing it to
  // our stderr (the driver passes it through its Progress, so that its own ticker stays quiet).
  std::function<void(const std::string&)> on_stderr;
  std::vector<std::string> env;  // "NAME=VALUE" set for the child on top of our environment
};

// While an InterruptGuard lives, SIGINT, SIGTERM and SIGHUP do not end this process: the first one is
// recorded (interrupt_signal()) and passed on to the child run_child is running, which then ends; the
// caller cleans up and says so (issue 29). The destructor restores the previous handlers.
struct InterruptGuard {
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};
// The signal an InterruptGuard caught (0: none since it was made).
int interrupt_signal();

// argv[0] is the path of the executable (no PATH search).
ChildResult run_child(const std::vector<std::string>& argv, const ChildOptions& opt = {});

// Directory holding the running executable (/proc/self/exe), where the stage executables live.
std::string self_dir();
std::string self_exe();

// The meaningful part of what a failed child said on stderr, for one summary line: its first line
// containing "error" (any case; `first_error`, else searched in `lines`), else its last lines (up to 3,
// joined by " | ") without CLI11's "Run with --help for more information." and blank lines. Empty when
// it said nothing.
std::string error_summary(const std::vector<std::string>& lines, const std::string& first_error = "");

// The lines to show for a failed child: `lines`, with `first_error` put first when it scrolled out of them.
std::vector<std::string> error_lines(const std::vector<std::string>& lines, const std::string& first_error);

// Renders argv as a shell would need it quoted (for messages and -v output).
std::string shell_quote(const std::vector<std::string>& argv);

}  // namespace asmplan
