// Views of a pair list as the kernels see it: the pairs with their tangential history and
// force records, and the records with the incident lists that the reduction sums.
#pragma once

#include <cstdint>

namespace dstmd {

/// The Verlet list as the kernel sees it: candidate pairs, their dense tangential history
/// (read and written) and their force records (written).
struct PairView {
  const std::int32_t* i;
  const std::int32_t* j;
  const std::uint8_t* shift;
  double* history_x;
  double* history_y;
  double* force_x;    ///< force on i (j gets minus this)
  double* force_y;
  double* torque_unit;  ///< (r_ij x F_t)_z / r; torque on a particle is -R * this
  /// m_i m_j / (m_i + m_j) per pair, computed at list build (read by the vector kernels;
  /// the reference kernel recomputes it in LAMMPS's place and order, to the same value).
  const double* effective_mass = nullptr;
  /// R_i and R_j per pair, copied at list build (contiguous loads instead of gathers in the
  /// vector kernels; the reference kernel reads the particle radii).
  const double* radius_i = nullptr;
  const double* radius_j = nullptr;
};

struct PairRecordView {
  const double* force_x;
  const double* force_y;
  const double* torque_unit;
  const std::uint32_t* incident_start;
  const std::uint32_t* incident;  ///< (pair << 1) | side; side 1 receives the reaction
  /// Optional processing order: for every block of kReductionBlock particles that lies
  /// whole within the particles, a permutation of that block's indices (sorted by incident
  /// count). Each particle's sum is the same in any order; the order only makes the inner
  /// loop's trip count repeat from one particle to the next, so that its exit is predicted
  /// nullptr: index order.
  const std::uint32_t* order = nullptr;
};

}  // namespace dstmd
