#include "directory_lock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <ctime>
#include <filesystem>

namespace dstmd {

std::optional<DirectoryLock> DirectoryLock::acquire(const std::string& dir, std::string& holder) {
  const std::string path = (std::filesystem::path(dir) / "lock").string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    holder = "cannot open " + path;
    return std::nullopt;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    char buf[256] = {0};
    const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
    holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string("unknown");
    while (!holder.empty() && holder.back() == '\n') holder.pop_back();
    ::close(fd);
    return std::nullopt;
  }
  char host[128] = {0};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  const std::string me = fmt::format("pid {} on {} since {}\n", static_cast<long>(::getpid()), host, when);
  if (::ftruncate(fd, 0) == 0) {
    const ssize_t ignored = ::pwrite(fd, me.data(), me.size(), 0);
    (void)ignored;  // the holder's note is for messages only
  }
  return DirectoryLock(fd);
}

DirectoryLock::~DirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace dstmd
