// Per-particle sums of the per-pair force records, in the fixed order of the incident list
// (partner id order): the result is independent of thread count and list history.
#pragma once

#include <cstddef>
#include <cstdint>

namespace dstmd {

struct PairRecordView {
  const double* force_x;
  const double* force_y;
  const double* torque_unit;
  const std::uint32_t* incident_start;
  const std::uint32_t* incident;  ///< (pair << 1) | side; side 1 receives the reaction
};

/// Writes fx, fy, torque of particles [begin, end). LAMMPS: f[i] += F, f[j] -= F,
/// torque[i] -= R_i * tor3, torque[j] -= R_j * tor3.
inline void reduce_pair_forces(const PairRecordView& r, const double* radius, double* fx,
                               double* fy, double* torque, std::size_t begin, std::size_t end) {
  static constexpr double kSign[2] = {1.0, -1.0};
  for (std::size_t a = begin; a < end; ++a) {
    double sx = 0.0, sy = 0.0, st = 0.0;
    const double ra = radius[a];
    // Entries are in partner-id order (the partners of smaller id are those where `a` is
    // the j side and receives the reaction). Branch-free: the side bit is unpredictable;
    // s + (-1 * f) is exactly s - f.
    for (std::uint32_t e = r.incident_start[a]; e < r.incident_start[a + 1]; ++e) {
      const std::uint32_t entry = r.incident[e];
      const std::size_t c = entry >> 1;
      const double sign = kSign[entry & 1u];  // two instructions instead of four
      sx += sign * r.force_x[c];
      sy += sign * r.force_y[c];
      st -= ra * r.torque_unit[c];
    }
    fx[a] = sx;
    fy[a] = sy;
    torque[a] = st;
  }
}

}  // namespace dstmd
