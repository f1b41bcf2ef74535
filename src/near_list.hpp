// The near list: the pairs of the Verlet list that can touch before the particles move an
// inner skin relative to the shear flow (ARCHITECTURE.md, "Near list").
//
// At N = 16384, phi = 0.81, a quarter of the Verlet list's pairs (skin 0.2) do not touch,
// and 15 % are farther apart than 0.05: the contact kernel and the reduction spend that
// share of their time on zeros. Between two Verlet-list builds, the engine runs them on this
// sub-list instead, pruned from the Verlet list with an inner skin `near_skin` and checked
// every step with its own displacement reference, exactly as the Verlet list is checked
// against the particles outside it (SPEC.md section 3):
//
//   |u_1| + |u_2| + |gamma_since_prune| (2 R_max + near_skin) >= near_skin  ->  prune again
//
// A pair left out is farther apart than R_i + R_j + near_skin and has no tangential
// history (a pair with history is always kept), so until the check fires it cannot touch,
// its force records are zero and its history stays zero: exactly what the kernel would have
// computed for it. The trajectory is therefore bitwise the same with and without the near
// list (adding a zero record changes no sum), which tests/test_near_list.cpp checks.
#pragma once

#include <cstdint>
#include <vector>

#include "aligned_vector.hpp"
#include "particles.hpp"
#include "shift_table.hpp"
#include "velocity_verlet.hpp"
#include "verlet_list.hpp"

namespace dstmd {

class NearList {
 public:
  /// True between prune() and deactivate().
  bool active() const { return active_; }
  /// The pruned pairs, grouped by owner in the Verlet list's order, with their own history,
  /// records and incident lists: what the kernels and the reduction run on while active.
  const VerletList& list() const { return list_; }
  VerletList& list() { return list_; }
  /// Prunes made so far.
  std::int64_t prunes() const { return prunes_; }

  /// Keep the pairs of `full` (grouped by owner, incident lists built, histories current)
  /// closer than R_i + R_j + near_skin at the current positions, or with a non-zero history;
  /// the pairs left out get zero force records in `full`. `shifts` is the image-shift table
  /// of the geometry the next force evaluation uses and `offset` its (continuous) offset.
  /// The current positions become the displacement reference.
  void prune(VerletList& full, const Particles& p, const ShiftTable& shifts, double near_skin,
             double offset);
  /// True if a pair left out may have come into contact: the check above, for the two
  /// largest squared displacements against reference() and the strain since the prune.
  bool expired(const DisplacementMaxima& m, double gamma, double max_radius,
               double near_skin) const;
  /// The displacement reference (positions at the prune) with the strain `gamma` since.
  DisplacementReference reference(double gamma) const {
    return DisplacementReference{x0_.data(), y0_.data(), gamma};
  }
  /// Offset of the geometry at the prune.
  double offset() const { return offset_; }
  /// Copy the kept pairs' histories and force records into `full` (the list pruned from):
  /// `full` is then what running the kernels on it would have made.
  void write_back(VerletList& full) const;
  void deactivate() { active_ = false; }

 private:
  VerletList list_;
  std::vector<std::uint32_t> full_index_;  ///< near pair k is pair full_index_[k] of full
  std::vector<std::uint32_t> near_index_;  ///< scratch: near index of each full pair (+ a mark)
  std::vector<std::uint32_t> entry_next_;  ///< scratch: output slot of each incident entry
  std::vector<std::uint32_t> block_pairs_, block_entries_;  ///< scratch: per-block counts
  aligned_vector<double> x0_, y0_;
  double offset_ = 0.0;
  bool active_ = false;
  std::int64_t prunes_ = 0;
};

}  // namespace dstmd
