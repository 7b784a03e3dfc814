// Private helper: write a file under a temporary name, then rename it into place, so that
// no half-written output is ever visible under the final name (docs/cli.md).
#pragma once

#include <unistd.h>

#include <atomic>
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
// the format from the file name (OpenImageIO) still pick the right one.
inline std::string temporary_sibling(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path final_path(path);
  std::filesystem::path temp = final_path;
  temp.replace_filename(final_path.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                        std::to_string(counter++) + final_path.extension().string());
  return temp.string();
}

// Checks the output directory, calls `write(temporary_path)`, then renames the temporary file
// onto `path`. If `write` throws or the rename fails, the temporary file is removed and the
// exception propagates; `path` is then untouched.
template <class WriteFunction>
void write_atomically(const std::string& path, WriteFunction&& write) {
  require_output_directory(path);
  const std::string temp = temporary_sibling(path);
  try {
    write(temp);
    std::error_code ec;
    std::filesystem::rename(temp, path, ec);
    if (ec) throw Error(path + ": cannot move the written file into place (" + ec.message() + ")");
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(temp, ignored);
    throw;
  }
}

}  // namespace phongcl::detail
