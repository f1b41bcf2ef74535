#include <dstmd/neighbour/neighbour_search.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "parallel_counting_sort.hpp"
#include <dstmd/core/shift_table.hpp>
#include "small_sort.hpp"
#include <dstmd/core/numerical_instability.hpp>

namespace dstmd {

NeighbourSearch::WrapResult wrap_into_primary_cell(Particles& p, const LeesEdwardsBox& box,
                                                   double offset, std::int64_t step) {
  const double lx = box.lx(), ly = box.ly(), vb = box.boundary_velocity();
  const std::size_t n = p.size();
  // Over the threads in fixed chunks. The kinetic energy change is summed afterwards in
  // particle order over the particles that crossed (the others add exactly 0), so it is the
  // serial sum for any thread count.
  constexpr std::size_t kChunk = 2048;
  const std::int64_t chunks = static_cast<std::int64_t>((n + kChunk - 1) / kChunk);
  struct Crossed {
    std::size_t particle;
    double vx_before;
  };
  std::vector<std::vector<Crossed>> crossed(static_cast<std::size_t>(chunks));
  std::int64_t crossings = 0;
  std::size_t far = n;  // the first particle too far out (or not finite), if any
#pragma omp parallel for schedule(static) reduction(+ : crossings) reduction(min : far)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::size_t first = static_cast<std::size_t>(k) * kChunk;
    const std::size_t last = std::min(first + kChunk, n);
    for (std::size_t a = first; a < last; ++a) {
      // A particle of a physical trajectory is at most a skin and a strain's worth outside
      // (data files: a few boxes); far away it is a blown-up integration, and there the
      // loops below would not end (y - Ly == y once |y| >> Ly).
      if (!(std::fabs(p.y[a]) < kFarCells * ly) || !(std::fabs(p.x[a]) < kFarCells * lx)) {
        far = std::min(far, a);
        continue;
      }
      const double vx_before = p.vx[a];
      std::int64_t crossed_here = 0;
      while (p.y[a] >= ly) {
        p.y[a] -= ly;
        p.x[a] -= offset;
        p.vx[a] -= vb;
        ++crossed_here;
      }
      while (p.y[a] < 0.0) {
        p.y[a] += ly;
        p.x[a] += offset;
        p.vx[a] += vb;
        ++crossed_here;
      }
      if (p.y[a] >= ly) {
        // y = -tiny + ly rounded to ly: the particle sits at y = 0 of this cell, so the
        // crossing is undone (image shift of x and vx included), as LAMMPS Domain::pbc does.
        p.y[a] = 0.0;
        p.x[a] -= offset;
        p.vx[a] -= vb;
        --crossed_here;
      }
      if (p.vx[a] != vx_before) crossed[static_cast<std::size_t>(k)].push_back({a, vx_before});
      crossings += crossed_here;
      // fmod(x, Lx) is x itself inside [0, Lx): only particles outside pay for it.
      if (!(p.x[a] >= 0.0 && p.x[a] < lx)) {
        p.x[a] = std::fmod(p.x[a], lx);
        if (p.x[a] < 0.0) p.x[a] += lx;
        if (p.x[a] >= lx) p.x[a] = 0.0;
      }
    }
  }
  if (far < n)
    throw NumericalInstability(
        step, fmt::format("particle id {} is at ({:g}, {:g}), not within {:g} box lengths "
                          "of the primary cell [0, {:g}) x [0, {:g})",
                          p.id[far], p.x[far], p.y[far], kFarCells, lx, ly));
  NeighbourSearch::WrapResult result;
  result.crossings = crossings;
  for (const auto& chunk : crossed)
    for (const Crossed& c : chunk)
      result.kinetic_energy_change +=
          0.5 * p.mass[c.particle] *
          (p.vx[c.particle] * p.vx[c.particle] - c.vx_before * c.vx_before);
  return result;
}

NeighbourSearch::WrapResult NeighbourSearch::rebuild(Particles& p, const LeesEdwardsBox& box,
                                                     std::int64_t geometry_step, VerletList& list) {
  const std::size_t n = p.size();
  const std::int64_t ni = static_cast<std::int64_t>(n);
  double max_radius = 0.0;
#pragma omp parallel for schedule(static) reduction(max : max_radius)
  for (std::int64_t a = 0; a < ni; ++a) max_radius = std::max(max_radius, p.radius[a]);
  state_.max_radius = max_radius;
  const double max_cutoff = 2.0 * state_.max_radius + settings_.skin;
  const bool use_grid = CellGrid::fits(box, max_cutoff);
  const bool resort =
      use_grid && settings_.sort_every > 0 && state_.builds % settings_.sort_every == 0;

  // 1. Keep the histories of the old list. Particles keep their indices unless re-sorted:
  // then the old list itself is the record (merged per particle below, no hashing);
  // otherwise the non-zero histories go into the map keyed by particle ids.
  // If a caller had the histories keyed already (keep_histories_by_id), the map holds them
  // and the list's indices may no longer match the particles.
  const bool kept = histories_kept_;
  histories_kept_ = false;
  const bool merge = !kept && !resort && merge_source(list, p);
  if (merge) {
    std::swap(old_i_, list.i);
    std::swap(old_j_, list.j);
    std::swap(old_history_x_, list.history_x);
    std::swap(old_history_y_, list.history_y);
  } else if (!kept) {
    key_histories(p, list);
  }

  // 2. Wrap with the offset of this geometry, 3. bin (and re-sort if due).
  const double offset = box.offset(geometry_step);
  // Only a shear rate whose boundary displacement per step overflows gives a non-finite
  // offset; the images (and the cell stencil) would be undefined.
  if (!std::isfinite(offset))
    throw NumericalInstability(
        geometry_step, fmt::format("the Lees-Edwards offset is {} (rate {:g} x Ly {:g} x dt "
                                   "{:g} per step)",
                                   offset, box.shear_rate(), box.ly(), box.dt()));
  const WrapResult wrapped = wrap_into_primary_cell(p, box, offset, geometry_step);
  if (use_grid) {
    grid_.bin(p.x.data(), p.y.data(), n, box, max_cutoff);
    if (resort) {
      p.permute(grid_.cell_order());
      grid_.bin(p.x.data(), p.y.data(), n, box, max_cutoff);
    }
    grid_.candidate_pairs(p.x.data(), p.y.data(), p.radius.data(), offset, settings_.skin,
                          candidates_, p.id.data());
  } else {
    brute_force_pairs(p.x.data(), p.y.data(), p.radius.data(), n, box, offset, settings_.skin,
                      candidates_);
    // 4. Canonical orientation, i the smaller id (the grid emits its pairs so): the pair's
    // arithmetic then does not depend on which cell found it, so the force records are
    // bitwise independent of rebuild times and particle order.
    for (CandidatePair& cp : candidates_) {
      if (p.id[cp.i] > p.id[cp.j]) {
        std::swap(cp.i, cp.j);
        cp.shift = shift_index(-shift_kx(cp.shift), -shift_ky(cp.shift));
      }
    }
  }
  // 5. Dense list with the migrated history. Pairs grouped by their owner, the endpoint of
  // smaller index (counting sort), each group in (partner id, shift) order. Every pair of
  // particle a then sits in the group of a particle <= a: once the kernel has passed a's
  // group, a's forces are complete, which lets a run stream kernel, reduction and
  // integration chunk by chunk (ARCHITECTURE.md).
  auto owner = [](const CandidatePair& cp) { return owner_of(cp.i, cp.j); };
  auto partner = [](const CandidatePair& cp) { return partner_of(cp.i, cp.j); };
  // Counted straight into the list's owner index (merge_source copied the old one).
  std::vector<std::uint32_t>& group = list.owner_start;
  reserve_with_headroom(sorted_, candidates_.size());
  sorted_.resize(candidates_.size());
  {
    const CandidatePair* cand = candidates_.data();
    KeyedPair* out = sorted_.data();
    const std::int64_t* id = p.id.data();
    parallel_counting_sort(
        candidates_.size(), n, [&](std::size_t q) { return owner(cand[q]); },
        [&](std::size_t q, std::uint32_t slot) {
          out[slot] = {sort_key(id[partner(cand[q])], cand[q].shift), cand[q]};
        },
        group, sort_counts_);
  }
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < ni; ++a)
    small_sort(sorted_.begin() + group[a], sorted_.begin() + group[a + 1],
               [](const KeyedPair& u, const KeyedPair& v) { return u.key < v.key; });
  list.resize(sorted_.size());
  const std::int64_t np = static_cast<std::int64_t>(sorted_.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < np; ++c) {
    const CandidatePair& cp = sorted_[c].pair;
    list.i[c] = cp.i;
    list.j[c] = cp.j;
    list.shift[c] = cp.shift;
    if (!merge) {
      const HistoryVector h = history_map_.find(p.id[cp.i], p.id[cp.j]);
      list.history_x[c] = h.x;
      list.history_y[c] = h.y;
    }
  }
  if (merge) {
    // Both lists hold particle a's owned pairs contiguously, ordered by the partner's id,
    // and orient each pair by id: one two-pointer pass per particle carries the histories
    // over. Matched by partner alone, like the map's id-pair keys (a contact whose image
    // shift changed at the wrap keeps its history).
#pragma omp parallel for schedule(static)
    for (std::int64_t a = 0; a < ni; ++a) {
      std::uint32_t o = old_group_[a];
      const std::uint32_t o_end = old_group_[a + 1];
      auto old_partner = [&](std::uint32_t q) { return partner_of(old_i_[q], old_j_[q]); };
      for (std::uint32_t c = group[a]; c < group[a + 1]; ++c) {
        const std::int32_t b = partner_of(list.i[c], list.j[c]);
        while (o < o_end && p.id[old_partner(o)] < p.id[b]) ++o;
        if (o < o_end && old_partner(o) == b) {
          list.history_x[c] = old_history_x_[o];
          list.history_y[c] = old_history_y_[o];
        }
      }
    }
  }

  list.update_pair_constants(p.mass.data(), p.radius.data());

  // 6. Incident pairs per particle, ordered by partner id (then shift). The keys are
  // looked up once per entry while filling, so the per-particle sorts compare in registers.
  reserve_with_headroom(incident_items_, 2 * list.size());
  incident_items_.resize(2 * list.size());
  {
    // Entry 2c is pair c's i side, 2c + 1 its j side, placed in that order as before.
    const std::int32_t* li = list.i.data();
    const std::int32_t* lj = list.j.data();
    const std::uint8_t* lk = list.shift.data();
    const std::int64_t* id = p.id.data();
    IncidentItem* items = incident_items_.data();
    parallel_counting_sort(
        2 * list.size(), n,
        [&](std::size_t e) {
          return static_cast<std::size_t>((e & 1u) ? lj[e >> 1] : li[e >> 1]);
        },
        [&](std::size_t e, std::uint32_t slot) {
          const std::size_t c = e >> 1;
          const std::int32_t other = (e & 1u) ? li[c] : lj[c];
          items[slot] = {sort_key(id[other], lk[c]), static_cast<std::uint32_t>(e)};
        },
        list.incident_start, sort_counts_);
  }
  reserve_with_headroom(list.incident, 2 * list.size());
  list.incident.resize(2 * list.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t a = 0; a < ni; ++a) {
    const auto first = incident_items_.begin() + list.incident_start[a];
    const auto last = incident_items_.begin() + list.incident_start[a + 1];
    small_sort(first, last,
               [](const IncidentItem& u, const IncidentItem& v) { return u.key < v.key; });
    for (std::uint32_t e = list.incident_start[a]; e < list.incident_start[a + 1]; ++e)
      list.incident[e] = incident_items_[e].entry;
  }

  // 7. Reference state for the skin criterion.
  state_.x.assign(p.x.begin(), p.x.begin() + static_cast<std::ptrdiff_t>(n));
  state_.y.assign(p.y.begin(), p.y.begin() + static_cast<std::ptrdiff_t>(n));
  state_.offset = offset;
  state_.built = true;
  ++state_.builds;
  return wrapped;
}

void NeighbourSearch::key_histories(const Particles& p, const VerletList& list) {
  std::size_t nonzero = 0;
  for (std::size_t c = 0; c < list.size(); ++c)
    nonzero += (list.history_x[c] != 0.0 || list.history_y[c] != 0.0);
  history_map_.clear_and_reserve(nonzero);
  for (std::size_t c = 0; c < list.size(); ++c)
    if (list.history_x[c] != 0.0 || list.history_y[c] != 0.0)
      history_map_.insert(p.id[list.i[c]], p.id[list.j[c]], {list.history_x[c], list.history_y[c]});
}

void NeighbourSearch::keep_histories_by_id(const Particles& p, const VerletList& list) {
  if (!histories_kept_) {
    key_histories(p, list);
    histories_kept_ = true;
  }
  invalidate();
}

bool NeighbourSearch::merge_source(const VerletList& list, const Particles& p) {
  const std::size_t n = p.size();
  // A list this search built for the same particles: indices valid, grouped by owner (see
  // rebuild). Anything else goes through the map.
  if (!state_.built || state_.x.size() != n || list.incident_start.size() != n + 1 ||
      !list.grouped_by_owner(n, p.id.data()))
    return false;
  old_group_ = list.owner_start;
  return true;
}

bool NeighbourSearch::needs_rebuild(const Particles& p, const LeesEdwardsBox& box,
                                    std::int64_t geometry_step) const {
  if (!state_.built || settings_.rebuild_every_step || state_.x.size() != p.size()) return true;
  const double gamma = strain_since_build(box, geometry_step);
  DisplacementMaxima m;
  for (std::size_t a = 0; a < p.size(); ++a) {
    const double ux = p.x[a] - state_.x[a] - gamma * state_.y[a];
    const double uy = p.y[a] - state_.y[a];
    m.add(ux * ux + uy * uy);
  }
  return needs_rebuild(m, box, geometry_step);
}

bool NeighbourSearch::needs_rebuild(const DisplacementMaxima& m, const LeesEdwardsBox& box,
                                    std::int64_t geometry_step) const {
  if (!state_.built || settings_.rebuild_every_step) return true;
  // The list is checked every step, so a particle can only get this far by moving more
  // than half a box side minus a skin in one step: no force field of this model does that.
  const double half_side = 0.5 * std::fmin(box.lx(), box.ly());
  if (!(std::sqrt(m.first) < half_side))
    throw NumericalInstability(
        geometry_step,
        fmt::format("a particle moved {:g} relative to the shear flow since the last neighbour "
                    "list build, more than half the box side ({:g})",
                    std::sqrt(m.first), half_side));
  return skin_used_up(m, strain_since_build(box, geometry_step), state_.max_radius,
                      settings_.skin);
}

}  // namespace dstmd
