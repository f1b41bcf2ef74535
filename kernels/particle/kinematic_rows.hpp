// Kinematic rows: (x, y, vx, vy) of each particle side by side in one 32-byte row, a copy
// of the structure-of-arrays state laid out for the vector contact kernel. One aligned
// 256-bit load per particle and an in-register transpose replace four hardware gathers,
// which are slow on Zen 4. The rows are derived data: the
// Simulation refreshes them whenever x, y, vx or vy change (ARCHITECTURE.md).
#pragma once

#include <cstddef>

namespace dstmd {

/// Doubles per row: x, y, vx, vy.
inline constexpr std::size_t kKinematicRow = 4;

/// Copy particles [begin, end) into their rows.
inline void pack_kinematic_rows(std::size_t begin, std::size_t end, const double* x,
                                const double* y, const double* vx, const double* vy,
                                double* rows) {
#pragma omp simd
  for (std::size_t a = begin; a < end; ++a) {
    double* r = rows + kKinematicRow * a;
    r[0] = x[a];
    r[1] = y[a];
    r[2] = vx[a];
    r[3] = vy[a];
  }
}

}  // namespace dstmd
