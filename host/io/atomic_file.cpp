// remove_temporaries (phongcl/io.hpp): the temporaries of write_atomically (atomic_file.hpp)
// that a process left behind.

#include "atomic_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <phongcl/io.hpp>
#include <set>
#include <string>
#include <system_error>
#include <vector>

namespace phongcl {

namespace {

// The process id of a name temporary_sibling gives: "<stem>.tmp-<pid>-<n><ext>", where
// "<stem><ext>" is in `finals`; 0 for any other name.
pid_t temporary_owner(const std::string& name, const std::set<std::string>& finals) {
  const std::size_t tag = name.rfind(".tmp-");
  if (tag == std::string::npos || tag == 0) return 0;
  std::size_t at = tag + 5;
  const auto digits = [&](unsigned long long* value) {
    const std::size_t start = at;
    *value = 0;
    while (at < name.size() && at - start < 10 && name[at] >= '0' && name[at] <= '9') {
      *value = *value * 10 + unsigned(name[at++] - '0');
    }
    return at > start;
  };
  unsigned long long pid = 0, counter = 0;
  if (!digits(&pid) || at >= name.size() || name[at++] != '-' || !digits(&counter)) return 0;
  const std::string extension = name.substr(at);
  if (!extension.empty() && (extension[0] != '.' || extension.find('.', 1) != std::string::npos)) {
    return 0;
  }
  if (pid == 0 || pid > 0x7fffffffULL || !finals.count(name.substr(0, tag) + extension)) return 0;
  return pid_t(pid);
}

// Whether `path`, a temporary of the process `pid`, is left over: that process is gone
// (on this machine) and nobody holds the file's lock (a writer on another machine or in
// another process namespace does).
bool left_over(const std::string& path, pid_t pid) {
  if (::kill(pid, 0) == 0 || errno != ESRCH) return false;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) return false;
  const bool unlocked = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
  ::close(fd);
  return unlocked;
}

}  // namespace

namespace detail {
TemporaryGate& temporary_gate() {
  static TemporaryGate gate;
  return gate;
}
}  // namespace detail

std::size_t remove_temporaries(const std::vector<std::string>& outputs, bool this_process) {
  namespace fs = std::filesystem;
  std::map<fs::path, std::set<std::string>> finals;  // by directory
  for (const std::string& output : outputs) {
    const fs::path path(output);
    if (path.filename().empty()) continue;
    fs::path dir = path.parent_path();
    finals[dir.empty() ? fs::path(".") : dir].insert(path.filename().string());
  }
  if (this_process) {  // no temporary may be created after the directories are read
    detail::TemporaryGate& gate = detail::temporary_gate();
    std::lock_guard<std::mutex> guard(gate.mutex);
    gate.closed = true;
  }
  const pid_t self = ::getpid();
  std::size_t removed = 0;
  for (const auto& [dir, names] : finals) {
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const pid_t owner = temporary_owner(name, names);
      if (owner == 0 || !it->is_regular_file(ec) || it->is_symlink(ec)) continue;
      const std::string path = it->path().string();
      if (this_process ? owner == self : owner != self && left_over(path, owner)) {
        removed += ::unlink(path.c_str()) == 0 ? 1 : 0;
      }
    }
  }
  return removed;
}

}  // namespace phongcl
