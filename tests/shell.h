// Shell helpers of the tests that drive command lines (test_workflow, test_workflow_slurm): a path quoted for
// sh, and a command run through popen with its stdout and stderr together.
#pragma once
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace asmplan::test {

inline std::string quote(const std::filesystem::path& p) {
  std::string o = "'";
  for (char c : p.string()) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

struct Sh {
  int code;
  std::string out;   // stdout and stderr
};

inline Sh sh(const std::string& cmd) {
  std::string out;
  FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return {-1, ""};
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
  int st = ::pclose(f);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

}  // namespace asmplan::test
