// Private helper: write a file under a temporary name, then rename it into place, so that
// no half-written output is ever visible under the final name (docs/cli.md).
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <phongcl/error.hpp>
#include <string>
#include <system_error>

namespace phongcl::detail {

// Throws Error "<path>: output directory '<dir>' does not exist" unless the directory that
// would hold `path` exists (the current directory when `path` has no directory part).
inline void require_output_directory(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (dir.empty() || std::filesystem::is_directory(dir, ec)) return;
  const bool exists = std::filesystem::exists(dir, ec);
  throw Error(path + ": output directory '" + dir.string() +
              (exists ? "' is not a directory" : "' does not exist"));
}

// "<dir>/<stem>.tmp-<pid>-<n><ext>": in the same directory, so the rename stays on one file
// system, unique per process and call, and with the extension last, so that writers that pick
// the format from the file name (OpenImageIO) still pick the right one. remove_temporaries
// (io.cpp) knows this naming: change both together.
inline std::string temporary_sibling(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path final_path(path);
  std::filesystem::path temp = final_path;
  temp.replace_filename(final_path.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                        std::to_string(counter++) + final_path.extension().string());
  return temp.string();
}

// Writes `size` bytes over the file `temp`, checking every write and the close (a full disk
// shows in one or the other); throws Error naming `path`, the final name.
inline void write_bytes(const std::string& path, const std::string& temp, const void* data,
                        std::size_t size) {
  const auto fail = [&](int error) {
    throw Error(path + ": cannot write (" + std::strerror(error) + ")");
  };
  const int fd = ::open(temp.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) fail(errno);
  const char* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t written = ::write(fd, bytes, size);
    if (written < 0 && errno == EINTR) continue;
    if (written <= 0) {
      const int error = written < 0 ? errno : ENOSPC;
      ::close(fd);
      fail(error);
    }
    bytes += written;
    size -= std::size_t(written);
  }
  if (::close(fd) != 0) fail(errno);
}

// Temporaries are created only while this is open: remove_temporaries(outputs, true), for a
// process ending on a signal, closes it before it looks for them, so that none is created
// after it looked (atomic_file.cpp).
struct TemporaryGate {
  std::mutex mutex;
  bool closed = false;
};
TemporaryGate& temporary_gate();

// The name a writer opens the temporary `temp`, open as `fd`, by: /proc/self/fd/<fd>, the
// file itself, where the system has it. Once remove_temporaries has unlinked `temp`, a writer
// that opens its file only then (OpenImageIO opens by name, creating what is not there)
// writes into the unlinked file instead of creating `temp` again.
inline std::string reopen_name(int fd, const std::string& temp) {
  static const bool proc_fd = std::filesystem::is_directory("/proc/self/fd");
  return proc_fd ? "/proc/self/fd/" + std::to_string(fd) : temp;
}

// Checks the output directory, calls `write(target)` with the name to open the temporary file
// by (reopen_name), then renames the temporary file onto `path`. If `write` throws or the
// rename fails, the temporary file is removed and the exception propagates; `path` is then
// untouched. The temporary is created first (never over an existing file) and holds an flock
// while it is written, which tells remove_temporaries of another process that it is in use.
template <class WriteFunction>
void write_atomically(const std::string& path, WriteFunction&& write) {
  require_output_directory(path);
  const std::string temp = temporary_sibling(path);
  int lock = -1;
  {
    TemporaryGate& gate = temporary_gate();
    std::lock_guard<std::mutex> guard(gate.mutex);
    if (gate.closed) throw Error(path + ": not written (the process is ending)");
    lock = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  }
  if (lock < 0) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  ::flock(lock, LOCK_EX);
  try {
    write(reopen_name(lock, temp));
    std::error_code ec;
    std::filesystem::rename(temp, path, ec);
    if (ec) throw Error(path + ": cannot move the written file into place (" + ec.message() + ")");
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    ::close(lock);
    throw;
  }
  ::close(lock);
}

}  // namespace phongcl::detail
