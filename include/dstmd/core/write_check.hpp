// The record files of a run (observables, strips, particles): opened with the checks every
// writer makes, and written so that nothing is lost silently. A file that cannot be opened
// is bad input (InputError); one that cannot be written during the run (a full disk, an
// I/O error) is a run failure: std::runtime_error naming the file and the system's reason
// (the CLI exits 1 naming the last checkpoint).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace dstmd {

/// An open record file, and whether it needs its header (it is new or was replaced).
struct RecordFile {
  std::FILE* file = nullptr;
  bool needs_header = false;
};
/// Open `path` to append (resume), replace (overwrite) or create; an existing file is
/// refused unless overwrite or append. `what` names the file in messages.
RecordFile open_record_file(const std::string& path, const char* what, bool overwrite,
                            bool append);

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
