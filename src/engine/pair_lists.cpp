#include <dstmd/engine/pair_lists.hpp>

#include <algorithm>

#include <stdexcept>

namespace dstmd {

void PairLists::hand_over_for_rebuild(std::int64_t geometry_step) {
  retire_near_list();        // the rebuild carries the histories over from verlet_
  near_.forget_reference();  // the rebuild wraps and may re-sort the particles
  // The rebuild zeroes the records (the next evaluation writes them) and renumbers the
  // pairs, so the near list's records are no longer to be copied over.
  records_behind_ = false;
  near_.note_build(geometry_step);
}

void PairLists::rebuilt() {
  grouped_ = true;  // NeighbourSearch::rebuild groups by owner
  verlet_schedule_.invalidate();
}

PairLists::Target PairLists::prepare_evaluation(const Particles& p, const Geometry& g,
                                                bool may_prune) {
  bool on_near = false;
  if (may_prune && settings_.near_skin > 0.0) {
    maybe_prune(p, g);
    on_near = near_.active();
    if (on_near && newest_ == NewestHistories::verlet_list) {
      near_.refresh_histories(verlet_);
      newest_ = NewestHistories::both;
    }
  } else if (near_.active()) {
    // This evaluation runs on the whole list, which then holds the newest histories; the
    // near list stays valid (its check goes on) and takes them back before it runs again.
    sync_histories();
    newest_ = NewestHistories::verlet_list;
  }
  if (on_near) {
    newest_ = NewestHistories::near_list;
    records_behind_ = true;
    return Target(near_.list(), true, near_schedule_);
  }
  records_behind_ = false;  // the kernel writes every record of verlet_
  return Target(verlet_, false, verlet_schedule_);
}

void PairLists::maybe_prune(const Particles& p, const Geometry& g) {
  const double near_skin = settings_.near_skin;
  const bool measured = near_.active() && near_displacement_.has_value();
  const bool expired =
      measured && near_.expired(*near_displacement_, near_.strain_since_prune(g.offset, g.ly),
                                g.max_radius, near_skin);
  near_displacement_.reset();
  if (measured && !expired) return;
  if (expired) near_.note_expiry(g.step - pruned_at_, settings_.near_min_lifetime);
  if (!near_.worth_pruning(near_skin, settings_.skin, settings_.near_min_lifetime)) {
    retire_near_list();
    return;
  }
  // Unless a build, a restore or a caller's access came between, the last prune's reference
  // positions are of these particles and show which of them moved fast.
  const bool renew = near_.has_reference();
  retire_near_list();  // verlet_ must hold the current histories
  ensure_owner_groups(p);
  near_.prune(verlet_, p, *g.shifts, near_skin, g.offset, g.ly, renew);
  newest_ = NewestHistories::both;  // copied from verlet_
  pruned_at_ = g.step;
  near_schedule_.invalidate();
}

void PairLists::ensure_owner_groups(const Particles& p) {
  if (grouped_) return;
  if (!verlet_.grouped_by_owner(p.size(), p.id.data()))
    verlet_.group_by_owner(p.size(), p.id.data());
  grouped_ = true;
  verlet_schedule_.invalidate();
}

void PairLists::sync_histories() {
  if (newest_ != NewestHistories::near_list) return;
  near_.write_back_histories(verlet_);
  newest_ = NewestHistories::both;
}

void PairLists::sync_records() {
  if (!records_behind_) return;
  near_.write_back_records(verlet_);
  records_behind_ = false;
}

void PairLists::retire_near_list() {
  // The records are brought over only when asked for (verlet_list()): copying them at
  // every prune would be a pass over all pairs.
  sync_histories();
  newest_ = NewestHistories::both;  // (the near list's, if older, are dropped)
  near_.deactivate();
  near_displacement_.reset();
}

const VerletList& PairLists::verlet_list() {
  sync_histories();
  sync_records();
  return verlet_;
}

const VerletList& PairLists::verlet_list() const {
  if (!verlet_list_current())
    throw std::logic_error(
        "PairLists::verlet_list() const: the near list holds newer histories or records; "
        "use the non-const verlet_list(), which brings them over");
  return verlet_;
}

PairLists::KeptEvaluation PairLists::keep_evaluation() {
  const VerletList& l = verlet_list();
  KeptEvaluation k;
  k.pairs = l.size();
  const auto take = [&](const aligned_vector<double>& a, aligned_vector<double>& to) {
    to.assign(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(k.pairs));
  };
  take(l.history_x, k.history_x);
  take(l.history_y, k.history_y);
  take(l.force_x, k.force_x);
  take(l.force_y, k.force_y);
  take(l.torque_unit, k.torque_unit);
  return k;
}

void PairLists::restore_evaluation(const KeptEvaluation& k) {
  if (k.pairs != verlet_.size())
    throw std::logic_error("PairLists::restore_evaluation: the list was rebuilt in between");
  std::copy(k.history_x.begin(), k.history_x.end(), verlet_.history_x.begin());
  std::copy(k.history_y.begin(), k.history_y.end(), verlet_.history_y.begin());
  std::copy(k.force_x.begin(), k.force_x.end(), verlet_.force_x.begin());
  std::copy(k.force_y.begin(), k.force_y.end(), verlet_.force_y.begin());
  std::copy(k.torque_unit.begin(), k.torque_unit.end(), verlet_.torque_unit.begin());
  if (near_.active()) newest_ = NewestHistories::verlet_list;
  records_behind_ = false;
}

VerletList PairLists::verlet_list_copy() const {
  VerletList copy = verlet_;
  if (newest_ == NewestHistories::near_list) near_.write_back_histories(copy);
  if (records_behind_) near_.write_back_records(copy);
  return copy;
}

VerletList& PairLists::mutable_verlet_list() {
  verlet_list();
  retire_near_list();
  grouped_ = false;
  return verlet_;
}

const VerletList& PairLists::before_particles_change() {
  retire_near_list();
  near_.forget_reference();
  return verlet_;
}

void PairLists::restore(VerletList list, const Particles& p) {
  near_.deactivate();  // pruned from the list being replaced
  near_.forget_reference();
  newest_ = NewestHistories::both;
  records_behind_ = false;
  near_displacement_.reset();
  verlet_ = std::move(list);
  verlet_.update_pair_constants(p.mass.data(), p.radius.data());
  grouped_ = false;  // a list from an older version may be grouped differently
}

}  // namespace dstmd
