// Half Verlet list with skin: the candidate pairs, their tangential history and their
// per-step force records, all as dense arrays indexed by pair (ARCHITECTURE.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <dstmd/core/aligned_vector.hpp>
#include <dstmd/core/pair_view.hpp>

namespace dstmd {

/// The owner of pair (i, j), the endpoint of smaller index, and its partner, the other one.
inline std::int32_t owner_of(std::int32_t i, std::int32_t j) { return i < j ? i : j; }
inline std::int32_t partner_of(std::int32_t i, std::int32_t j) { return i < j ? j : i; }

struct VerletList {
  // Pair c couples particle i[c] with the image shift[c] of particle j[c].
  aligned_vector<std::int32_t> i, j;
  aligned_vector<std::uint8_t> shift;
  // Tangential history xi of the ordered pair (i, j); zero when not touching.
  aligned_vector<double> history_x, history_y;
  // Force records written by the contact kernel at every force evaluation.
  aligned_vector<double> force_x, force_y, torque_unit;
  // Per-pair constants derived from the particles at every build (and after a restore):
  // m_i m_j / (m_i + m_j), R_i, R_j.
  aligned_vector<double> effective_mass, radius_i, radius_j;
  // Pairs incident on each particle, as (pair << 1) | side with side 0 for i, 1 for j,
  // ordered by the partner's id: forces are summed in an order that depends neither on
  // list rebuilds, particle re-sorting nor thread count.
  std::vector<std::uint32_t> incident_start;
  std::vector<std::uint32_t> incident;
  // Pairs are grouped by owner, the endpoint of smaller index: the pairs owned by particle a
  // are [owner_start[a], owner_start[a + 1]), ordered by the partner's id (then shift).
  // Derived from i and j (not checkpointed); see grouped_by_owner().
  std::vector<std::uint32_t> owner_start;

  std::size_t size() const { return n_; }
  /// Resize the pair arrays to n pairs (padded); pairs, history and records zeroed; the
  /// pair constants sized but left for update_pair_constants() to set.
  void resize(std::size_t n);
  /// Set the pair count to n without touching the arrays: for a caller that sizes and fills
  /// every array itself (NearList::prune).
  void set_size(std::size_t n) { n_ = n; }
  PairView view() {
    return PairView{i.data(),         j.data(),       shift.data(),       history_x.data(),
                    history_y.data(), force_x.data(), force_y.data(), torque_unit.data(),
                    effective_mass.data(), radius_i.data(), radius_j.data()};
  }
  /// The force records and incident lists as the reduction reads them.
  PairRecordView record_view() const {
    return PairRecordView{force_x.data(), force_y.data(), torque_unit.data(),
                          incident_start.data(), incident.data()};
  }
  /// Recompute the per-pair constants (m_eff in LAMMPS's formula and order, radii).
  void update_pair_constants(const double* mass, const double* radius);
  /// True if the pairs are grouped by owner with partner ids increasing in each group
  /// (`id` the particle ids) and owner_start indexes them, for n particles.
  bool grouped_by_owner(std::size_t n, const std::int64_t* id) const;
  /// Reorder the pairs (with their history, records and constants) into owner groups in
  /// (partner id, shift) order, fix the incident entries and set owner_start. Changes no
  /// value of any pair, only where it is stored; incident order is kept.
  void group_by_owner(std::size_t n, const std::int64_t* id);
  /// Heap bytes held by the list.
  std::size_t bytes() const;

 private:
  std::size_t n_ = 0;
};

}  // namespace dstmd
