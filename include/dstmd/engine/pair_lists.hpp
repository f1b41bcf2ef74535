// The pair lists of a Simulation and everything that keeps them consistent: the Verlet list,
// the near list pruned from it (near_list.hpp), the stream schedule of each, and which of
// the two holds the newest tangential histories and force records (ARCHITECTURE.md,
// "Ownership of the state").
//
//   lists.rebuild(step, [&](VerletList& l) { search.rebuild(p, box, step, l); });
//   PairLists::Target t = lists.prepare_evaluation(p, geometry, may_prune);
//   ... contact kernel over *t.list (and t.schedule(...) in a streamed step) ...
//   const VerletList& whole = lists.verlet_list();   // current histories and records
//
// Invariant: between two calls, verlet_list() (non-const) returns what running every
// evaluation so far on the whole Verlet list would have left, bitwise; the near list only
// saves work (near_list.hpp says why the results are the same). The Verlet list's histories
// are brought over from the near list whenever something else reads or moves them (a
// rebuild, a prune, an evaluation on the whole list, a change of the particles); its records
// only when asked for (verlet_list(), verlet_list_copy(), mutable_verlet_list()), since
// copying them at every prune would be a pass over all pairs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <dstmd/core/displacement.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/stream_schedule.hpp>
#include <dstmd/neighbour/near_list.hpp>
#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

namespace dstmd {

/// A stream schedule of one list, made on first use and kept until invalidate() or a
/// request for another thread or particle count.
class CachedStreamSchedule {
 public:
  const StreamSchedule& get(const VerletList& list, std::size_t n, int threads,
                            std::size_t chunk, std::size_t batch,
                            const std::vector<std::size_t>& split) {
    if (!plan_ || plan_->threads != threads || plan_->particles != n)
      plan_ = make_stream_schedule(list, n, threads, chunk, batch, split);
    return *plan_;
  }
  void invalidate() { plan_.reset(); }

 private:
  std::optional<StreamSchedule> plan_;
};

class PairLists {
 public:
  explicit PairLists(const NeighbourSettings& settings) : settings_(settings) {}

  /// What a force evaluation and a prune need of the geometry the kernels are about to use.
  struct Geometry {
    const ShiftTable* shifts = nullptr;  ///< image shifts of the evaluation's geometry
    double offset = 0.0;                 ///< its offset, continuous since the list build
    double ly = 0.0;                     ///< box height (offsets to strain)
    double max_radius = 0.0;             ///< largest radius (at the list build)
    std::int64_t step = 0;               ///< the geometry's step (for the near list's lifetime)
  };

  /// The list one force evaluation runs on, with its stream schedule.
  class Target {
   public:
    VerletList& list() const { return *list_; }
    /// True if that is the near list.
    bool near() const { return near_; }
    /// The list's stream schedule (stream_schedule.hpp), remade if the list changed since.
    const StreamSchedule& schedule(std::size_t n, int threads, std::size_t chunk,
                                   std::size_t batch, const std::vector<std::size_t>& split) const {
      return schedule_->get(*list_, n, threads, chunk, batch, split);
    }

   private:
    friend class PairLists;
    Target(VerletList& list, bool near, CachedStreamSchedule& schedule)
        : list_(&list), near_(near), schedule_(&schedule) {}
    VerletList* list_;
    bool near_;
    CachedStreamSchedule* schedule_;
  };

  /// Rebuild the Verlet list: the newest histories go to it first (the rebuild carries them
  /// over), then `build(VerletList&)` replaces it for the geometry of `geometry_step`; the
  /// near list is dropped (the rebuild may wrap and re-sort the particles).
  template <class Build>
  void rebuild(std::int64_t geometry_step, Build&& build) {
    hand_over_for_rebuild(geometry_step);
    build(verlet_);
    rebuilt();
  }

  /// Before the kernels run (after any rebuild): with `may_prune` (a plain step) the near
  /// list is pruned again if due and used if worth it; without (a setup or recording
  /// evaluation), the Verlet list, while the near list stays valid for the next plain step.
  /// The caller then runs the kernel over every pair of the returned list: it counts as the
  /// newest histories and records.
  Target prepare_evaluation(const Particles& p, const Geometry& g, bool may_prune);

  /// Before a run of streamed steps: the schedules need the Verlet list grouped by owner
  /// (regrouped here if restore() or mutable_verlet_list() may have left it otherwise).
  void ensure_owner_groups(const Particles& p);
  /// The chunk split of the threads changed: new schedules for both lists.
  void invalidate_schedules() {
    verlet_schedule_.invalidate();
    near_schedule_.invalidate();
  }

  /// The near list's displacement reference for a pass measuring towards a geometry of
  /// `offset`; without positions if the near list is not active.
  DisplacementReference near_reference(double offset, double ly) const {
    return near_.active() ? near_.reference(near_.strain_since_prune(offset, ly))
                          : DisplacementReference{};
  }
  /// The maxima a pass measured against near_reference(); `measured`: against the current
  /// reference (for the next prepare_evaluation's check). Otherwise the check cannot run and
  /// the near list is pruned again.
  void take_near_maxima(const DisplacementMaxima& m, bool measured) {
    if (measured && near_.active())
      near_displacement_ = m;
    else
      near_displacement_.reset();
  }

  /// The whole Verlet list with the histories and records of the last evaluation (brought
  /// over from the near list if the kernels ran on it).
  const VerletList& verlet_list();
  /// The same without bringing anything over: valid when verlet_list_current() (after a
  /// setup or sampled evaluation, a rebuild, a restore, or the non-const verlet_list());
  /// throws std::logic_error otherwise. Its pairs (i, j, shift, grouping) are always those
  /// of the current list: see verlet_pairs().
  const VerletList& verlet_list() const;
  /// True if the Verlet list's histories and records are those of the last evaluation.
  bool verlet_list_current() const {
    return newest_ != NewestHistories::near_list && !records_behind_;
  }
  /// The Verlet list's pairs, whose histories and records may be behind the near list's:
  /// for a reader of i, j, shift, the constants or the incident lists only.
  const VerletList& verlet_pairs() const { return verlet_; }
  /// A copy of verlet_list() (what a checkpoint stores), made without changing this object.
  VerletList verlet_list_copy() const;
  /// Mutable access: verlet_list(), the near list dropped; the next run regroups by owner.
  VerletList& mutable_verlet_list();
  /// Before the caller changes the particles (moves, reorders, adds or removes them): the
  /// near list is dropped with its reference positions; returns the Verlet list with the
  /// current histories (for keying them by particle id).
  const VerletList& before_particles_change();
  /// Replace the Verlet list (a checkpoint's): the near list is dropped; the pair constants
  /// are recomputed for `p`; the next run checks the owner grouping.
  void restore(VerletList list, const Particles& p);

  /// The tangential histories and force records of the current evaluation, kept while an
  /// observing evaluation runs on the same pairs (Simulation::observe).
  struct KeptEvaluation {
    std::size_t pairs = 0;
    aligned_vector<double> history_x, history_y, force_x, force_y, torque_unit;
  };
  /// The Verlet list's (brought up to date from the near list first).
  KeptEvaluation keep_evaluation();
  /// Put them back after an evaluation on the same pairs: the Verlet list then holds the
  /// newest histories and records (the near list takes them before it runs again).
  void restore_evaluation(const KeptEvaluation& kept);

  const NearList& near_list() const { return near_; }

 private:
  /// Which list holds the newest tangential histories while the near list is active: the
  /// near list after the kernels ran on it, the Verlet list after an evaluation on the
  /// whole list (a sampled step), both after a copy either way.
  enum class NewestHistories { both, near_list, verlet_list };

  void hand_over_for_rebuild(std::int64_t geometry_step);
  void rebuilt();
  /// Prune again if the near list is not active, not measured or its check fires.
  void maybe_prune(const Particles& p, const Geometry& g);
  /// Bring the Verlet list's histories up to date, then run the kernels on it until the
  /// next prune (the near list's records stay for verlet_list()).
  void retire_near_list();
  void sync_histories();
  void sync_records();

  NeighbourSettings settings_;
  VerletList verlet_;
  NearList near_;
  NewestHistories newest_ = NewestHistories::both;
  /// The kernels ran on the near list since its records were last copied into verlet_.
  bool records_behind_ = false;
  /// verlet_ is known to be grouped by owner (false after restore() or mutable access).
  bool grouped_ = true;
  /// Maxima against the near list's current reference, if the last pass measured them.
  std::optional<DisplacementMaxima> near_displacement_;
  std::int64_t pruned_at_ = 0;  ///< geometry step of the last prune (for its lifetime)
  CachedStreamSchedule verlet_schedule_, near_schedule_;
};

}  // namespace dstmd
