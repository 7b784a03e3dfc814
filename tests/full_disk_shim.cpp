// Test-only LD_PRELOAD shim: a full disk without a file system of its own, for machines
// where a test cannot mount one (tests/test_faults.cpp). Writes to files under the
// directory PHONGCL_SHIM_FULL_DIR fail with ENOSPC past PHONGCL_SHIM_FULL_BYTES bytes of
// the file (the write that crosses it is cut short there, as a file system's would be);
// every other write is the C library's. write, writev (libstdc++'s streams) and fwrite
// (OpenImageIO's OpenEXR output) are the calls phongcl's writers make.
#include <dlfcn.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace {

// Bytes `fd` may still take before the disk is full: -1 where it is not under the directory.
long long room(int fd) {
  const char* dir = std::getenv("PHONGCL_SHIM_FULL_DIR");
  const char* bytes = std::getenv("PHONGCL_SHIM_FULL_BYTES");
  if (dir == nullptr || bytes == nullptr || fd < 0) return -1;
  char link[64], target[4096];
  std::snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t length = ::readlink(link, target, sizeof target - 1);
  const std::size_t dir_length = std::strlen(dir);
  if (length <= 0 || std::size_t(length) <= dir_length) return -1;
  target[length] = '\0';
  if (std::strncmp(target, dir, dir_length) != 0 || target[dir_length] != '/') return -1;
  const off_t position = ::lseek(fd, 0, SEEK_CUR);
  return std::max(0LL, std::atoll(bytes) - (position < 0 ? 0LL : (long long)position));
}

template <class Function>
Function real(const char* name) {
  return reinterpret_cast<Function>(dlsym(RTLD_NEXT, name));
}

}  // namespace

extern "C" ssize_t write(int fd, const void* data, size_t size) {
  static const auto next = real<ssize_t (*)(int, const void*, size_t)>("write");
  const long long left = room(fd);
  if (left >= 0 && size > 0) {
    if (left == 0) {
      errno = ENOSPC;
      return -1;
    }
    size = std::min<size_t>(size, size_t(left));
  }
  return next(fd, data, size);
}

extern "C" ssize_t writev(int fd, const struct iovec* parts, int count) {
  static const auto next = real<ssize_t (*)(int, const struct iovec*, int)>("writev");
  if (room(fd) < 0) return next(fd, parts, count);
  std::vector<char> joined;  // through write above, which cuts it short
  for (int i = 0; i < count; ++i) {
    const char* base = static_cast<const char*>(parts[i].iov_base);
    joined.insert(joined.end(), base, base + parts[i].iov_len);
  }
  return write(fd, joined.data(), joined.size());
}

extern "C" size_t fwrite(const void* data, size_t size, size_t count, FILE* file) {
  static const auto next = real<size_t (*)(const void*, size_t, size_t, FILE*)>("fwrite");
  // What the stream buffers counts as written: a file system's error would come at the
  // flush; here it comes at the write that would cross the limit (flushed first).
  const long long left = room(fileno(file));
  if (left < 0 || size == 0 ||
      std::ftell(file) + (long long)(size * count) <=
          std::atoll(std::getenv("PHONGCL_SHIM_FULL_BYTES"))) {
    return next(data, size, count, file);
  }
  if (std::fflush(file) != 0) return 0;
  const ssize_t written = write(fileno(file), data, size * count);
  if (written < 0) return 0;
  return size_t(written) / size;
}
