// Shared by the fuzz targets: their scratch directory and input file, and what counts as a finding. A
// reader may refuse any input with InputError (exit 2, a message naming the file); anything else that
// escapes (a nlohmann type_error, a std::out_of_range, ...) is a bug (the CLI would exit 70) and aborts,
// as do sanitizer reports. With ASMPLAN_FUZZ_STRICT=1, an InputError that only the readers' safety net
// caught (its message starts "FILE: unexpected value: [json.exception.") aborts too: some check is
// missing and the message is not the user's words.
#pragma once
#include "core/error.h"

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

namespace fuzz {

inline bool strict() {
  static const bool s = [] {
    const char* e = std::getenv("ASMPLAN_FUZZ_STRICT");
    return e && std::strcmp(e, "1") == 0;
  }();
  return s;
}

// Runs one reader on input read from `file` (the name the reader puts first in its messages).
template <class F>
void run_reader(const std::string& file, F&& f) {
  try {
    f();
  } catch (const asmplan::InputError& e) {
    // The safety net's messages start "FILE: unexpected value: [json.exception."; a prefix, so that
    // text the input itself carries (echoed in a parse error) cannot pose as one.
    if (strict() && std::string(e.what()).rfind(file + ": unexpected value: [json.exception.", 0) == 0) {
      std::fprintf(stderr, "finding: the safety net caught: %s\n", e.what());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "finding: not an InputError: %s\n", e.what());
    std::abort();
  }
}

// A scratch directory of this process, <prefix><pid> under /dev/shm when it exists (no disk writes per
// execution), else under the temporary directory; created.
inline std::filesystem::path scratch_dir(const std::string& prefix) {
  namespace fs = std::filesystem;
  fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  fs::path d = base / (prefix + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// The input bytes as the whole content of `file`.
inline void write_input(const std::filesystem::path& file, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace fuzz
