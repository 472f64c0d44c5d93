// The frame of every executable's main: CLI11's parse with the documented exit codes, and the body's
// exceptions mapped to exit codes with one message on stderr (docs/exit-codes.md, docs/cli.md).
#pragma once
#include "core/error.h"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <exception>
#include <optional>

namespace asmplan {

// A number of 0 or more / above 0, said so when refused (CLI11's NonNegativeNumber and PositiveNumber print
// "Value abc not in range 0.000000 to 1797...", the largest double in 309 digits).
inline CLI::Validator number_at_least_zero() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        char* end = nullptr;
        double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !(x >= 0) || x == HUGE_VAL) return v + ": expected a number of 0 or more";
        return "";
      },
      "NUMBER>=0");
}
inline CLI::Validator number_above_zero() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        char* end = nullptr;
        double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end != '\0' || !(x > 0) || x == HUGE_VAL) return v + ": expected a number above 0";
        return "";
      },
      "NUMBER>0");
}

// CLI11's range message with the largest double as its bound ("Value V not in range 0.000000 to 1797...",
// the stages that still use CLI::PositiveNumber) -> "V: expected a number above 0"; other messages as they are.
inline std::string tidy_cli_message(const std::string& m) {
  const std::string head = "Value ", mid = " not in range 0.000000 to ";
  std::size_t at = m.find(head), in = m.find(mid);
  if (at == std::string::npos || in == std::string::npos || in < at || m.size() - in < mid.size() + 300) return m;
  std::size_t end = m.find_first_not_of("0123456789.", in + mid.size());
  return m.substr(0, at) + m.substr(at + head.size(), in - at - head.size()) + ": expected a number above 0" +
         (end == std::string::npos ? "" : m.substr(end));
}

// Parses argv into app. Empty when the command line parsed; else the exit code to end with: 0 after
// --help (printed by CLI11), kExitUsage after CLI11's message, prefixed with the app's name, on a bad
// command line.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e), kExitOk;   // --help, --version
    // "PROGRAM: MESSAGE": under `asmplan run` the message names the stage it came from (issue 29).
    std::fprintf(stderr, "%s: %s\nRun with --help for more information.\n", app.get_name().c_str(),
                 tidy_cli_message(e.what()).c_str());
    return kExitUsage;
  }
  return std::nullopt;
}

// Runs body() and returns its exit code. An InputError prints "PROGRAM: error: MESSAGE" and gives
// kExitInput; any other exception prints "PROGRAM: internal error: MESSAGE" and gives kExitInternal.
template <class Fn>
int stage_main(const char* program, Fn&& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, e.what());
    return kExitInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: internal error: %s\n", program, e.what());
    return kExitInternal;
  }
}

}  // namespace asmplan
