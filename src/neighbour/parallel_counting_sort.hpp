// Stable counting sort over the OpenMP threads: the rebuild's grouping of pairs by owner,
// of incident entries by particle and of particles by cell. Each thread counts the keys of
// a contiguous block of items, the counts give every (key, block) its first slot, and each
// thread places its block's items in order: items of one key keep their input order, so the
// output is the serial sort's for any thread count.
#pragma once

#include <omp.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dstmd {

/// Sort items 0..count-1 by key_of(item) in [0, keys): start (resized to keys + 1) gets the
/// first slot of each key, and place(item, slot) is called once per item with its slot.
/// `scratch` holds the per-thread counts (kept by the caller between calls).
template <class KeyOf, class Place>
void parallel_counting_sort(std::size_t count, std::size_t keys, KeyOf key_of, Place place,
                            std::vector<std::uint32_t>& start,
                            std::vector<std::uint32_t>& scratch) {
  const int threads = omp_get_max_threads();
  const std::size_t rows = static_cast<std::size_t>(threads);
  scratch.resize(rows * keys);
  start.resize(keys + 1);
  std::uint32_t* counts = scratch.data();
  std::uint32_t* first = start.data();
  // Blocks are fixed by `threads`, not by the team OpenMP gives: a smaller team runs
  // several blocks per thread, in the same places.
  auto block_begin = [&](std::size_t b) { return count * b / rows; };
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (int b = 0; b < threads; ++b) {
      std::uint32_t* row = counts + static_cast<std::size_t>(b) * keys;
      for (std::size_t k = 0; k < keys; ++k) row[k] = 0;
      for (std::size_t q = block_begin(b); q < block_begin(b + 1); ++q) ++row[key_of(q)];
    }
    // Per key: the blocks' counts become their offsets within the key, the total its size.
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < static_cast<std::int64_t>(keys); ++k) {
      std::uint32_t running = 0;
      for (std::size_t b = 0; b < rows; ++b) {
        const std::uint32_t c = counts[b * keys + static_cast<std::size_t>(k)];
        counts[b * keys + static_cast<std::size_t>(k)] = running;
        running += c;
      }
      first[k + 1] = running;
    }
#pragma omp single
    {
      first[0] = 0;
      for (std::size_t k = 0; k < keys; ++k) first[k + 1] += first[k];
    }
#pragma omp for schedule(static)
    for (int b = 0; b < threads; ++b) {
      std::uint32_t* row = counts + static_cast<std::size_t>(b) * keys;
      for (std::size_t q = block_begin(b); q < block_begin(b + 1); ++q) {
        const std::size_t k = key_of(q);
        place(q, first[k] + row[k]++);
      }
    }
  }
}

}  // namespace dstmd
