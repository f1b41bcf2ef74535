// Sorting of the many tiny ranges of a list rebuild (owner groups hold ~2.3 pairs, incident
// lists ~4.7 entries on average).
#pragma once

#include <algorithm>
#include <utility>

namespace dstmd {

/// Stable sort of [first, last) by `less`. Up to 32 elements an insertion sort (no
/// allocation, no library call per element: std::sort's insertion step moves elements with
/// memmove, one call per shift, which costs more than the comparisons on these ranges);
/// longer ranges (a large disc among small ones) go to
/// std::stable_sort, so the cost never grows quadratically.
template <class It, class Less>
void small_sort(It first, It last, Less less) {
  if (last - first > 32) {
    std::stable_sort(first, last, less);
    return;
  }
  if (first == last) return;
  for (It k = first + 1; k != last; ++k) {
    auto value = std::move(*k);
    It hole = k;
    while (hole != first && less(value, *(hole - 1))) {
      *hole = std::move(*(hole - 1));
      --hole;
    }
    *hole = std::move(value);
  }
}

}  // namespace dstmd
