// Per-particle sums of the per-pair force records, in the fixed order of the incident list
// (partner id order): the result is independent of thread count and list history.
#pragma once

#include <cstddef>
#include <cstdint>

#include <dstmd/core/pair_view.hpp>

namespace dstmd {

/// Particles are reduced in blocks of this many (aligned at multiples of it), each block in
/// the order of `PairRecordView::order` when given (stream_schedule.hpp).
inline constexpr std::size_t kReductionBlock = 64;

namespace detail {
/// Particle a's sums. LAMMPS: f[i] += F, f[j] -= F, torque[i] -= R_i * tor3,
/// torque[j] -= R_j * tor3.
inline void reduce_particle(const PairRecordView& r, const double* radius, double* fx,
                            double* fy, double* torque, std::size_t a) {
  static constexpr double kSign[2] = {1.0, -1.0};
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
}  // namespace detail

/// Writes fx, fy, torque of particles [begin, end): the blocks of kReductionBlock that lie
/// whole in the range in r.order (if given), the rest in index order.
inline void reduce_pair_forces(const PairRecordView& r, const double* radius, double* fx,
                               double* fy, double* torque, std::size_t begin, std::size_t end) {
  std::size_t a = begin;
  if (r.order) {
    while (a < end) {
      const std::size_t block_end = (a / kReductionBlock + 1) * kReductionBlock;
      if (a % kReductionBlock == 0 && block_end <= end) {
        for (std::size_t q = a; q < block_end; ++q)
          detail::reduce_particle(r, radius, fx, fy, torque, r.order[q]);
      } else {
        for (std::size_t b = a; b < block_end && b < end; ++b)
          detail::reduce_particle(r, radius, fx, fy, torque, b);
      }
      a = block_end;
    }
    return;
  }
  for (; a < end; ++a) detail::reduce_particle(r, radius, fx, fy, torque, a);
}

}  // namespace dstmd
