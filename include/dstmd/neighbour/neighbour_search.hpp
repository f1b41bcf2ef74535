// Verlet-list maintenance: when to rebuild, and the rebuild itself (wrap into the primary
// cell, optional re-sort, cell-grid search, history migration through the id-keyed map).
#pragma once

#include <cstdint>
#include <vector>

#include <dstmd/core/aligned_vector.hpp>
#include <dstmd/neighbour/cell_grid.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/neighbour/tangential_history_map.hpp>
#include <dstmd/core/displacement.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

namespace dstmd {

struct NeighbourSettings {
  double skin = 0.2;                ///< list cutoff is R_i + R_j + skin
  bool rebuild_every_step = false;  ///< for tests: rebuild at every force evaluation
  int sort_every = 0;               ///< re-sort particles by cell every n-th rebuild (0: never)
  /// Inner skin of the near list the kernels run on between builds (near_list.hpp); 0: the
  /// kernels run on the whole list. Must be below `skin` to prune anything.
  double near_skin = 0.05;
  /// A near list that lives fewer steps pauses pruning for a while (NearList::paused); 0:
  /// never pause.
  std::int64_t near_min_lifetime = 32;
};

class NeighbourSearch {
 public:
  explicit NeighbourSearch(NeighbourSettings s = {}) : settings_(s) {}
  const NeighbourSettings& settings() const { return settings_; }

  /// Rebuild the list for the geometry of `geometry_step` (the step whose offset the next
  /// force evaluation uses). Wraps particles into the primary cell (vx shifted by the
  /// boundary velocity across y), re-sorts them if due, and carries the tangential history
  /// over by particle ids.
  struct WrapResult {
    std::int64_t crossings = 0;          ///< y-boundary crossings wrapped
    double kinetic_energy_change = 0.0;  ///< lab-frame KE jump from the vx shifts
  };
  WrapResult rebuild(Particles& p, const LeesEdwardsBox& box, std::int64_t geometry_step,
                     VerletList& list);

  /// True if some pair not in the list may have come into contact, or the list was never
  /// built. Skin consumption is measured relative to the affine shear flow, plus the
  /// strain accumulated since the build times the largest cutoff (SPEC.md section 3):
  /// |u_1| + |u_2| + gamma_acc (2 R_max + skin) >= skin, with u the non-affine
  /// displacements of the two particles that moved most.
  bool needs_rebuild(const Particles& p, const LeesEdwardsBox& box,
                     std::int64_t geometry_step) const;
  /// The same decision from displacement maxima measured elsewhere (the fused drift pass)
  /// relative to this build's reference positions with the strain of `geometry_step`.
  bool needs_rebuild(const DisplacementMaxima& maxima, const LeesEdwardsBox& box,
                     std::int64_t geometry_step) const;
  /// Strain accumulated since the build, for measuring non-affine displacements.
  double strain_since_build(const LeesEdwardsBox& box, std::int64_t geometry_step) const {
    return (list_offset(box, geometry_step) - state_.offset) / box.ly();
  }

  /// Offset for the shift table at `geometry_step`, continuous since the last build.
  double list_offset(const LeesEdwardsBox& box, std::int64_t geometry_step) const {
    return box.offset_near(geometry_step, state_.offset);
  }

  std::int64_t builds() const { return state_.builds; }
  bool built() const { return state_.built; }
  const TangentialHistoryMap& history_map() const { return history_map_; }
  /// Forget the current list (the next needs_rebuild() is true).
  void invalidate() { state_.built = false; }
  /// Key the histories of `list` by the ids of `p` now, for the next rebuild, which then
  /// ignores the list's particle indices: for a caller about to reorder, add or remove
  /// particles. Done once until that rebuild (later calls only invalidate), so call it
  /// before the particles change. Invalidates the list.
  void keep_histories_by_id(const Particles& p, const VerletList& list);

  /// The state that decides when the next rebuild happens (checkpointed).
  struct BuildState {
    bool built = false;
    std::int64_t builds = 0;
    double offset = 0.0;  ///< offset of the geometry the list was built for
    double max_radius = 0.0;
    aligned_vector<double> x, y;  ///< positions at the build, after wrapping
  };
  const BuildState& build_state() const { return state_; }
  void set_build_state(BuildState s) {
    state_ = std::move(s);
    histories_kept_ = false;
  }

 private:
  NeighbourSettings settings_;
  BuildState state_;
  CellGrid grid_;
  /// True if `list` can be merged with the next one by index (it was built here for these
  /// particles, grouped by owner); fills old_group_.
  bool merge_source(const VerletList& list, const Particles& p);
  /// Fill the map with the list's non-zero histories keyed by the ids of p.
  void key_histories(const Particles& p, const VerletList& list);
  bool histories_kept_ = false;  ///< the map holds the histories for the next rebuild

  TangentialHistoryMap history_map_;
  /// The (partner id, shift) order of owner groups and incident lists as one integer, so
  /// that the tiny sorts compare in registers: ids lie in [0, 2^32) (the history map keys
  /// them so; its look-ups at the first build refuse others) and shifts in [0, 16).
  static std::uint64_t sort_key(std::int64_t partner_id, std::uint8_t shift) {
    return (static_cast<std::uint64_t>(partner_id) << 4) | shift;
  }
  struct KeyedPair {
    std::uint64_t key;
    CandidatePair pair;
  };
  std::vector<CandidatePair> candidates_;
  std::vector<KeyedPair> sorted_;
  // The previous list's pairs, histories and owner groups, kept for the merge.
  aligned_vector<std::int32_t> old_i_, old_j_;
  aligned_vector<double> old_history_x_, old_history_y_;
  std::vector<std::uint32_t> old_group_;
  std::vector<std::uint32_t> sort_counts_;  // scratch of the counting sorts (per thread)
  /// An incident entry with its sort key looked up once.
  struct IncidentItem {
    std::uint64_t key;
    std::uint32_t entry;
  };
  std::vector<IncidentItem> incident_items_;
};

/// Wrap every particle into [0, Lx) x [0, Ly): across y the Lees–Edwards image rule
/// (x -/+ s, vx -/+ rate Ly), then x modulo Lx. Throws NumericalInstability (naming `step`)
/// for a particle that is not finite or not within kFarCells box lengths of the cell.
inline constexpr double kFarCells = 1024.0;
NeighbourSearch::WrapResult wrap_into_primary_cell(Particles& p, const LeesEdwardsBox& box,
                                                   double offset, std::int64_t step);

}  // namespace dstmd
