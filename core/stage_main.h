// The frame of every executable's main: CLI11's parse with the documented exit codes, and the body's
// exceptions mapped to exit codes with one message on stderr (docs/exit-codes.md, docs/cli.md).
#pragma once
#include "core/error.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <optional>

namespace asmplan {

// Parses argv into app. Empty when the command line parsed; else the exit code to end with: 0 after
// --help (printed by CLI11), kExitUsage after CLI11's message, prefixed with the app's name, on a bad
// command line.
inline std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e), kExitOk;   // --help, --version
    // "PROGRAM: MESSAGE": under `asmplan run` the message names the stage it came from (issue 29).
    std::fprintf(stderr, "%s: %s\nRun with --help for more information.\n", app.get_name().c_str(), e.what());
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
