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

// Checks the output directory, calls `write(temporary_path)`, then renames the temporary file
// onto `path`. If `write` throws or the rename fails, the temporary file is removed and the
// exception propagates; `path` is then untouched. The temporary is created first (never over
// an existing file) and holds an flock while it is written, which tells remove_temporaries
// of another process that it is in use.
template <class WriteFunction>
void write_atomically(const std::string& path, WriteFunction&& write) {
  require_output_directory(path);
  const std::string temp = temporary_sibling(path);
  const int lock = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (lock < 0) throw Error(path + ": cannot write (" + std::strerror(errno) + ")");
  ::flock(lock, LOCK_EX);
  try {
    write(temp);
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
