// One process per sweep directory (private to src/app): an exclusive flock on <dir>/lock,
// held while the sweep runs and released by the kernel when the process ends, however it
// ends (kill -9 included). Two processes on one sweep (a job resubmitted while the old one
// still runs, a second terminal) would interleave their records and checkpoints. The lock
// file names its holder for the message. flock is local to one machine (and to NFS servers
// that pass it on): two hosts sharing a directory must not run one member twice.
#pragma once

#include <optional>
#include <string>

namespace dstmd {

class DirectoryLock {
 public:
  /// Locks `dir`/lock, or returns nothing and sets `holder` to what the lock file says
  /// (pid, host, since when).
  static std::optional<DirectoryLock> acquire(const std::string& dir, std::string& holder);
  DirectoryLock(DirectoryLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  DirectoryLock& operator=(DirectoryLock&&) = delete;
  DirectoryLock(const DirectoryLock&) = delete;
  ~DirectoryLock();

 private:
  explicit DirectoryLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace dstmd
