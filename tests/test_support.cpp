#include "test_support.hpp"

#include <atomic>
#include <cmath>
#include <filesystem>
#include <unistd.h>

namespace dstmd::test {

std::string source_dir() { return DSTMD_SOURCE_DIR; }

std::string shared_reference_dir() {
  return (std::filesystem::path(DSTMD_SOURCE_DIR) / ".." / "shared" / "reference").string();
}

std::string make_temp_dir(const std::string& tag) {
  static std::atomic<int> counter{0};
  auto dir = std::filesystem::temp_directory_path() /
             ("dstmd-" + tag + "-" + std::to_string(::getpid()) + "-" +
              std::to_string(counter++));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

Particles make_particles(std::size_t n, double r) {
  Particles p;
  p.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    p.id[a] = static_cast<std::int64_t>(a + 1);
    p.type[a] = 1;
    p.radius[a] = r;
    p.mass[a] = M_PI * r * r;
  }
  return p;
}

}  // namespace dstmd::test
