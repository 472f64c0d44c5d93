// Whole files (see files.h): atomic writes through a temporary file and a rename, with a full disk or a
// file-size limit reported as an InputError, and whole-file reads in one pre-sized read.
#include "core/files.h"
#include "core/error.h"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <limits>
#include <unistd.h>

namespace fs = std::filesystem;

namespace asmplan {

namespace {

// write(2) all of `data` to `fd`; false (errno set) on any failure, e.g. ENOSPC or EFBIG.
bool write_all(int fd, const char* data, std::size_t n) {
  while (n > 0) {
    ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& data) {
  fs::path p(path);
  std::error_code ec;
  if (p.has_parent_path()) fs::create_directories(p.parent_path(), ec);
  // A name no other writer uses (pid and a per-process counter: threads may write at once), ending in
  // ".tmp.<pid>.<n>" so that `asmplan run` can sweep the leftovers of a killed run.
  static std::atomic<unsigned> counter{0};
  std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError("cannot write " + path + ": " + std::strerror(errno));
  // SIGXFSZ (a file-size limit) must become an error here, not kill the process.
  static const bool ignore_xfsz = [] { ::signal(SIGXFSZ, SIG_IGN); return true; }();
  (void)ignore_xfsz;
  bool ok = write_all(fd, data.data(), data.size());
  int err = errno;
  if (::close(fd) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) {
    fs::remove(tmp, ec);
    throw InputError("cannot write " + path + ": " + std::strerror(err) +
                     (err == ENOSPC || err == EFBIG || err == EDQUOT ? " (the disk or quota is full; nothing was replaced)" : ""));
  }
  fs::rename(tmp, p, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw InputError("cannot rename " + tmp + " to " + path + ": " + ec.message());
  }
}

std::string read_file(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file");
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, expected a file");
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path + ": cannot read: " + std::strerror(errno));
  // One pre-sized read: the mesh store is tens of MB, and a stringstream copies it twice.
  std::streamoff size = in.tellg();
  if (size < 0) throw InputError(path + ": cannot read: " + std::strerror(errno));
  if (static_cast<std::uint64_t>(size) > max_bytes)
    throw InputError(path + ": the file is " + std::to_string(size) + " bytes, more than the limit of " +
                     std::to_string(max_bytes) + " bytes for this file (docs/reliability.md)");
  std::string data(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  in.read(data.data(), size);
  if (in.gcount() != size) throw InputError(path + ": cannot read: short read");
  return data;
}

std::string read_file(const std::string& path) { return read_file(path, std::numeric_limits<std::size_t>::max()); }

void write_json_file(const std::string& path, const nlohmann::json& j) { write_file_atomic(path, j.dump(2) + "\n"); }

}  // namespace asmplan
