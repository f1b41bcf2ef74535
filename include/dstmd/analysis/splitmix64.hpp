// splitmix64 (Steele, Lea & Flood 2014): a tiny generator fully specified by its code, so
// that a bootstrap gives the same numbers for a seed on every platform and standard
// library (the <random> distributions are implementation-defined).
#pragma once

#include <cstddef>
#include <cstdint>

namespace dstmd {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  /// The next 64 random bits.
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) on the grid of 2^-53.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// An index in [0, n) for n >= 1; the bias of the 2^-53 grid (< n 2^-53) is negligible
  /// for any n a bootstrap uses.
  std::size_t below(std::size_t n) {
    const std::size_t k = static_cast<std::size_t>(uniform() * static_cast<double>(n));
    return k < n ? k : n - 1;
  }

 private:
  std::uint64_t state_;
};

}  // namespace dstmd
