// Aligned, SIMD-padded storage used by every per-particle and per-pair array.
#pragma once

#include <cstddef>
#include <vector>

#include <xsimd/xsimd.hpp>

namespace dstmd {

/// Alignment of every hot array: one AVX-512 register / one cache line.
inline constexpr std::size_t kSimdAlignment = 64;
/// Arrays are padded to a multiple of this many elements (8 doubles = 64 bytes) so that
/// vector loops never need a scalar remainder on loads.
inline constexpr std::size_t kPadElements = 8;

template <class T>
using aligned_vector = std::vector<T, xsimd::aligned_allocator<T, kSimdAlignment>>;

inline std::size_t padded_size(std::size_t n) {
  return (n + kPadElements - 1) / kPadElements * kPadElements;
}

/// Make room for n elements, with 1/8 headroom when the capacity is exceeded. The pair
/// count of a list fluctuates from one rebuild to the next; growing to exactly the new size
/// would reallocate (and fault in fresh pages) at every new maximum.
template <class V>
void reserve_with_headroom(V& v, std::size_t n) {
  if (n > v.capacity()) v.reserve(n + n / 8);
}

}  // namespace dstmd
