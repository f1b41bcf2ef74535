// Shared by the fuzz targets (tests/fuzz/README.md): the readers take paths, so each input
// is written to a file of this process in the temporary directory first.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

namespace dstmd::fuzz {

/// A per-process scratch path (several fuzzing jobs may run at once).
inline std::string scratch_path(const char* suffix) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir && *dir ? dir : "/tmp") + "/dstmd-fuzz-" + std::to_string(::getpid()) +
         suffix;
}

inline void write_file(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

/// An exception other than the documented ones is a finding: report it and abort, so that
/// libFuzzer saves the input.
[[noreturn]] inline void unexpected(const char* target, const std::exception& e) {
  std::fprintf(stderr, "%s: unexpected exception: %s\n", target, e.what());
  std::abort();
}

}  // namespace dstmd::fuzz
