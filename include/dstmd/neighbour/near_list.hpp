// The near list: the pairs of the Verlet list that can touch before the particles move an
// inner skin relative to the shear flow (ARCHITECTURE.md, "Near list").
//
// Many of the Verlet list's pairs do not touch, and the contact kernel and the reduction
// spend their share of the time on zeros. Between two
// Verlet-list builds, the engine (engine/pair_lists.hpp) runs them on this
// sub-list instead, pruned from the Verlet list with an inner skin `near_skin` and checked
// every step with its own displacement reference, exactly as the Verlet list is checked
// against the particles outside it (SPEC.md section 3):
//
//   |u_1| + |u_2| + |gamma_since_prune| (2 R_max + near_skin) >= near_skin  ->  prune again
//
// with u_1, u_2 the two largest displacements since the prune among the particles whose
// pairs may have been left out. One fast particle (a rattler) would otherwise set the pace
// for all, so a prune keeps every pair of a particle that moved more than near_skin / 4
// since the previous prune (few do), and the check leaves those particles out (weight 0 in
// the displacement measurement).
//
// A pair left out is farther apart than R_i + R_j + near_skin, has no tangential history
// (a pair with history is always kept) and joins two particles the check watches, so until
// it fires the pair cannot touch, its force records are zero and its history stays zero:
// exactly what the kernel would have computed for it. The trajectory is therefore bitwise
// the same with and without the near list (adding a zero record changes no sum), which
// tests/neighbour/test_near_list.cpp and tests/engine/test_pair_lists.cpp check.
#pragma once

#include <cstdint>
#include <vector>

#include <dstmd/core/aligned_vector.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/core/displacement.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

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
  /// closer than R_i + R_j + near_skin at the current positions, or with a non-zero history.
  /// `shifts` is the image-shift table of the geometry the next force evaluation uses and
  /// `offset` its (continuous) offset.
  /// The current positions become the displacement reference. With `renew` (the last
  /// prune was for these particles, in this order, with no list build since), every pair
  /// of a particle that moved more than kFastFraction near_skin since then is kept, and
  /// the particle is left out of the check; `ly` converts offsets to strain.
  void prune(VerletList& full, const Particles& p, const ShiftTable& shifts, double near_skin,
             double offset, double ly, bool renew);
  /// Share of near_skin beyond which a particle counts as fast at a prune.
  static constexpr double kFastFraction = 0.25;
  /// Particles left out of the check since the last prune.
  std::int64_t exempt_particles() const { return exempt_; }
  /// True if a pair left out may have come into contact: the check above, for the two
  /// largest squared displacements against reference() and the strain since the prune.
  bool expired(const DisplacementMaxima& m, double gamma, double max_radius,
               double near_skin) const;
  /// The displacement reference (positions at the prune) with the strain `gamma` since.
  DisplacementReference reference(double gamma) const {
    return DisplacementReference{x0_.data(), y0_.data(), gamma, weight_.data()};
  }
  /// Strain since the prune, for a geometry of (continuous) offset `offset` in a box of
  /// height `ly`.
  double strain_since_prune(double offset, double ly) const { return (offset - offset_) / ly; }
  /// Copy the kept pairs' histories into `full` (the list pruned from, unchanged since).
  void write_back_histories(VerletList& full) const;
  /// The reverse: take the kept pairs' histories from `full`, after an evaluation on it
  /// (a sampled step) while this list stays valid.
  void refresh_histories(const VerletList& full);
  /// Copy the kept pairs' force records into `full` and zero the others': with the
  /// histories, `full` is then what running the kernels on it would have made.
  void write_back_records(VerletList& full) const;
  void deactivate() { active_ = false; }
  /// True if the reference positions of the last prune are still those of the particles'
  /// storage order and frame (no list build, restore or caller's access since).
  bool has_reference() const { return has_reference_; }
  /// After the particles were wrapped, re-sorted or replaced.
  void forget_reference() { has_reference_ = false; }

  /// Whether to prune at all. A near list pays for its prune only if it lives long enough
  /// (a prune costs about as much as a step or two), so pruning waits while
  ///  - the Verlet list's last build interval times near_skin / skin (the near list's
  ///    lifetime if the particles move steadily) is below `min_lifetime` steps
  ///    (NeighbourSettings::near_min_lifetime; 0 prunes always), or
  ///  - a near list lived fewer than `min_lifetime` steps: then for the next 1, 2, 4, ...
  ///    (at most kMaxPause) list builds; a list that lived long enough resets the pause.
  /// Which list the kernels run on changes no result.
  static constexpr int kMaxPause = 64;
  bool worth_pruning(double near_skin, double skin, std::int64_t min_lifetime) const {
    if (min_lifetime == 0) return true;
    if (paused()) return false;
    return build_interval_ == 0 || static_cast<double>(build_interval_) * near_skin / skin >=
                                       static_cast<double>(min_lifetime);
  }
  bool paused() const { return pause_builds_ > 0; }
  /// The check fired `lifetime` steps after the prune.
  void note_expiry(std::int64_t lifetime, std::int64_t min_lifetime) {
    if (lifetime >= min_lifetime) {
      next_pause_ = 1;
      return;
    }
    pause_builds_ = next_pause_;
    next_pause_ = next_pause_ < kMaxPause ? 2 * next_pause_ : kMaxPause;
  }
  /// A Verlet-list build at `step`.
  void note_build(std::int64_t step) {
    if (pause_builds_ > 0) --pause_builds_;
    build_interval_ = last_build_ >= 0 && step > last_build_ ? step - last_build_ : 0;
    last_build_ = step;
  }

 private:
  VerletList list_;
  std::vector<std::uint32_t> full_index_;  ///< near pair k is pair full_index_[k] of full
  /// Near index of each pair of the list pruned from (kDropped set for the dropped ones):
  /// kept until the next prune, for write_back_records().
  std::vector<std::uint32_t> near_index_;
  std::vector<std::uint32_t> entry_next_;  ///< scratch: output slot of each incident entry
  std::vector<std::uint32_t> block_pairs_, block_entries_;  ///< scratch: per-block counts
  /// weight_ 0 for the fast particles of the last prune (whose pairs are all kept), else 1.
  void mark_fast_particles(const Particles& p, double near_skin, double offset, double ly,
                           bool renew);
  aligned_vector<double> x0_, y0_, weight_;
  std::int64_t exempt_ = 0;
  bool has_reference_ = false;
  int pause_builds_ = 0, next_pause_ = 1;
  std::int64_t last_build_ = -1, build_interval_ = 0;  ///< 0: not known
  double offset_ = 0.0;
  bool active_ = false;
  std::int64_t prunes_ = 0;
};

}  // namespace dstmd
