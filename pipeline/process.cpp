// Child processes for the driver (see process.h).
#include "pipeline/process.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <poll.h>
#include <stdexcept>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <sys/prctl.h>
#include <unistd.h>

extern char** environ;

namespace asmplan {

std::string self_exe() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot read /proc/self/exe: " + ec.message());
  return p.string();
}

std::string self_dir() { return std::filesystem::path(self_exe()).parent_path().string(); }

std::string shell_quote(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) {
    if (!s.empty()) s += ' ';
    bool plain = !a.empty() && a.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=,:+@%") == std::string::npos;
    if (plain) { s += a; continue; }
    s += '\'';
    for (char c : a) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
    s += '\'';
  }
  return s;
}

namespace {

bool contains_error(const std::string& line) {
  std::string l = line;
  for (auto& c : l) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return l.find("error") != std::string::npos;
}

bool is_noise(const std::string& line) {
  if (line.find_first_not_of(" \t\r") == std::string::npos) return true;
  return line.find("Run with --help for more information") != std::string::npos;   // CLI11's second line
}

}  // namespace

std::string error_summary(const std::vector<std::string>& lines, const std::string& first_error) {
  if (!first_error.empty()) return first_error;
  for (const auto& l : lines)
    if (contains_error(l)) return l;
  std::vector<std::string> kept;
  for (const auto& l : lines)
    if (!is_noise(l)) kept.push_back(l);
  std::string out;
  std::size_t from = kept.size() > 3 ? kept.size() - 3 : 0;
  for (std::size_t k = from; k < kept.size(); ++k) out += (out.empty() ? "" : " | ") + kept[k];
  return out;
}

std::vector<std::string> error_lines(const std::vector<std::string>& lines, const std::string& first_error) {
  std::vector<std::string> v = lines;
  if (!first_error.empty() && std::find(v.begin(), v.end(), first_error) == v.end()) {
    v.insert(v.begin(), "...");
    v.insert(v.begin(), first_error);
  }
  return v;
}

namespace {

// The child's environment: ours, with the variables of opt.env replaced or added (built before fork:
// only exec is called between fork and exec).
std::vector<std::string> child_environment(const ChildOptions& opt) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    std::string kv = *e;
    bool overridden = std::any_of(opt.env.begin(), opt.env.end(), [&](const std::string& o) {
      return kv.compare(0, o.find('=') + 1, o, 0, o.find('=') + 1) == 0;
    });
    if (!overridden) env_strings.push_back(kv);
  }
  env_strings.insert(env_strings.end(), opt.env.begin(), opt.env.end());
  return env_strings;
}

// The interrupt caught and the child to pass it to (InterruptGuard); async-signal-safe.
volatile std::sig_atomic_t g_interrupt = 0;
volatile std::sig_atomic_t g_child = 0;
struct sigaction g_old[3];
constexpr int kInterrupts[3] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void on_interrupt(int sig) {
  if (!g_interrupt) g_interrupt = sig;
  if (g_child > 0) ::kill(static_cast<pid_t>(g_child), sig);
}

// A started child: its pid, the read ends of its pipes (-1: none), its start and deadline.
struct ChildWatch {
  pid_t pid;
  int out_fd, err_fd, exec_fd;
  std::chrono::steady_clock::time_point t0, deadline;
};

void kill_if_late(const ChildOptions& opt, const ChildWatch& w, ChildResult& r) {
  if (opt.timeout_s > 0 && !r.timed_out && std::chrono::steady_clock::now() >= w.deadline) {
    ::kill(w.pid, SIGKILL);
    r.timed_out = true;
  }
}

// One line of the child's stderr into r: the first error line, and the last opt.keep_lines lines.
void keep_line(const ChildOptions& opt, ChildResult& r, std::string line) {
  // A progress bar redraws its line after "\r" and clears it with ESC [K: keep what was left standing.
  std::size_t cr = line.rfind('\r');
  if (cr != std::string::npos) line.erase(0, cr + 1);
  for (std::size_t k; (k = line.find("\033[K")) != std::string::npos;) line.erase(k, 3);
  if (cr != std::string::npos && line.empty()) return;   // only a bar, cleared
  if (r.first_error_line.empty() && contains_error(line)) r.first_error_line = line;
  r.last_err_lines.push_back(line);
  if (r.last_err_lines.size() > opt.keep_lines) r.last_err_lines.erase(r.last_err_lines.begin());
}

// Reads the child's stdout (into r.out) and stderr (passed on, its lines kept) until both close,
// killing the child at its deadline.
void read_child_pipes(const ChildOptions& opt, const ChildWatch& w, ChildResult& r) {
  std::string err_partial;
  std::vector<pollfd> fds;
  if (opt.capture_stdout) fds.push_back({w.out_fd, POLLIN, 0});
  if (opt.tee_stderr) fds.push_back({w.err_fd, POLLIN, 0});
  char buf[65536];
  while (!fds.empty()) {
    int wait_ms = -1;
    if (opt.timeout_s > 0 && !r.timed_out) {
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(w.deadline - std::chrono::steady_clock::now());
      wait_ms = static_cast<int>(std::max<long long>(0, left.count()));
    }
    int n_ready = ::poll(fds.data(), fds.size(), wait_ms);
    if (n_ready < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (n_ready == 0) {
      kill_if_late(opt, w, r);
      continue;
    }
    for (std::size_t k = 0; k < fds.size();) {
      if (!(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) { ++k; continue; }
      ssize_t n = ::read(fds[k].fd, buf, sizeof buf);
      if (n < 0 && errno == EINTR) { ++k; continue; }
      if (n <= 0) { ::close(fds[k].fd); fds.erase(fds.begin() + k); continue; }
      if (opt.capture_stdout && fds[k].fd == w.out_fd) {
        r.out.append(buf, n);
      } else {
        if (!opt.silence_stderr) {
          if (opt.on_stderr) opt.on_stderr(std::string(buf, static_cast<std::size_t>(n)));
          else (void)!::write(2, buf, n);
        }
        err_partial.append(buf, n);
        std::size_t nl;
        while ((nl = err_partial.find('\n')) != std::string::npos) {
          keep_line(opt, r, err_partial.substr(0, nl));
          err_partial.erase(0, nl + 1);
        }
        std::size_t cr = err_partial.rfind('\r');   // bar redraws: only the last one matters
        if (cr != std::string::npos && cr > 0) err_partial.erase(0, cr);
      }
      ++k;
    }
  }
  if (!err_partial.empty()) keep_line(opt, r, err_partial);
}

// Waits for the child (killing it at its deadline): its times, peak memory and exit status into r; a
// failed exec (its errno on the exec pipe) is exit 127.
void wait_child(const std::vector<std::string>& argv, const ChildOptions& opt, const ChildWatch& w, ChildResult& r) {
  int e = 0;
  ssize_t got;
  do got = ::read(w.exec_fd, &e, sizeof e); while (got < 0 && errno == EINTR);
  ::close(w.exec_fd);
  int status = 0;
  rusage ru{};
  for (;;) {
    pid_t pid = ::wait4(w.pid, &status, opt.timeout_s > 0 && !r.timed_out ? WNOHANG : 0, &ru);
    if (pid == w.pid) break;
    if (pid < 0 && errno != EINTR) throw std::runtime_error(std::string("wait4: ") + std::strerror(errno));
    if (pid == 0) {
      kill_if_late(opt, w, r);
      ::usleep(10000);
    }
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w.t0).count();
  r.user_s = ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec;
  r.sys_s = ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
  r.max_rss_kb = ru.ru_maxrss;
  if (got == sizeof e) {
    r.launched = false;
    r.exit_code = 127;
    r.last_err_lines = {"cannot execute " + argv[0] + ": " + std::strerror(e)};
  } else if (WIFEXITED(status)) {
    r.exit_code = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    r.signal = WTERMSIG(status);
    r.exit_code = 128 + r.signal;
  }
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupt = 0;
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  for (int k = 0; k < 3; ++k) ::sigaction(kInterrupts[k], &sa, &g_old[k]);
}

InterruptGuard::~InterruptGuard() {
  for (int k = 0; k < 3; ++k) ::sigaction(kInterrupts[k], &g_old[k], nullptr);
}

int interrupt_signal() { return g_interrupt; }

ChildResult run_child(const std::vector<std::string>& argv, const ChildOptions& opt) {
  ChildResult r;
  int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1}, exec_pipe[2] = {-1, -1};
  if (opt.capture_stdout && ::pipe(out_pipe) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (opt.tee_stderr && ::pipe(err_pipe) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  if (::pipe2(exec_pipe, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> env_strings = child_environment(opt);
  std::vector<char*> envp;
  for (auto& e : env_strings) envp.push_back(e.data());
  envp.push_back(nullptr);
  auto t0 = std::chrono::steady_clock::now();
  const pid_t parent = ::getpid();
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    // A stage dies with its driver (SIGKILL included): no orphan keeps writing into OUT (issue 16).
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    if (opt.capture_stdout) { ::dup2(out_pipe[1], 1); ::close(out_pipe[0]); ::close(out_pipe[1]); }
    if (opt.tee_stderr) { ::dup2(err_pipe[1], 2); ::close(err_pipe[0]); ::close(err_pipe[1]); }
    ::close(exec_pipe[0]);
    ::execve(args[0], args.data(), envp.data());
    int e = errno;
    (void)!::write(exec_pipe[1], &e, sizeof e);
    ::_exit(127);
  }
  ::close(exec_pipe[1]);
  if (opt.capture_stdout) ::close(out_pipe[1]);
  if (opt.tee_stderr) ::close(err_pipe[1]);

  auto deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(opt.timeout_s > 0 ? opt.timeout_s : 0));
  ChildWatch w{pid, out_pipe[0], err_pipe[0], exec_pipe[0], t0, deadline};
  g_child = pid;
  if (g_interrupt) ::kill(pid, g_interrupt);   // caught between the fork and now
  try {
    read_child_pipes(opt, w, r);
    wait_child(argv, opt, w, r);
  } catch (...) {
    g_child = 0;
    throw;
  }
  g_child = 0;
  return r;
}

}  // namespace asmplan
