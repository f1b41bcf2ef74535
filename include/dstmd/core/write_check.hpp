// A file that cannot be written during a run (a full disk, an I/O error) is a run failure,
// not bad input: the writers throw std::runtime_error naming the file and the system's
// reason, so that nothing is lost silently (the CLI exits 1 naming the last checkpoint).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace dstmd {

/// Throws if a write to f has failed (`what`: "observables file", ...).
inline void require_written(std::FILE* f, const char* what, const std::string& path) {
  if (std::ferror(f))
    throw std::runtime_error(std::string("cannot write ") + what + " " + path +
                             ": write failed: " + std::strerror(errno ? errno : EIO));
}

/// Flush f; throws if that or an earlier write failed.
inline void flush_written(std::FILE* f, const char* what, const std::string& path) {
  if (std::fflush(f) != 0)
    throw std::runtime_error(std::string("cannot write ") + what + " " + path +
                             ": write failed: " + std::strerror(errno ? errno : EIO));
  require_written(f, what, path);
}

}  // namespace dstmd
