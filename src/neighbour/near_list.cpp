#include <dstmd/neighbour/near_list.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dstmd {

namespace {
constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
// Marks a dropped pair in near_index_ (pair counts stay below 2^31: incident entries hold
// pair << 1).
constexpr std::uint32_t kDropped = 0x80000000u;
// Particles per block of the prune's parallel loops. Blocks are fixed ranges of particles
// (and so of owner groups and incident lists); any partition gives the same list.
constexpr std::size_t kBlock = 4096;

template <class V>
void grow(V& v, std::size_t n) {
  reserve_with_headroom(v, n);
  v.resize(n);
}

/// Size a per-pair array for n pairs (padded) without clearing what will be overwritten;
/// the padding gets `pad` (the kernels read whole vectors).
template <class V, class T>
void size_padded(V& v, std::size_t n, T pad) {
  const std::size_t np = padded_size(n);
  reserve_with_headroom(v, np);
  v.resize(np);
  for (std::size_t c = n; c < np; ++c) v[c] = pad;
}
}  // namespace

void NearList::prune(VerletList& full, const Particles& p, const ShiftTable& shifts,
                     double near_skin, double offset, double ly, bool renew) {
  const std::size_t n = p.size();
  mark_fast_particles(p, near_skin, offset, ly, renew && x0_.size() == p.x.size());
  const std::size_t npairs = full.size();
  const std::int64_t blocks = static_cast<std::int64_t>((n + kBlock - 1) / kBlock);
  // Every array keeps its storage and grows with headroom: the pair counts fluctuate, and
  // fresh pages at each new maximum cost more than the prune at N = 1M.
  grow(near_index_, npairs);
  block_pairs_.assign(static_cast<std::size_t>(blocks) + 1, 0);
  block_entries_.assign(static_cast<std::size_t>(blocks) + 1, 0);

  // Raw pointers: the loops below write through some of them, and with the vectors' members
  // the compiler would reload every data pointer after every store.
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* weight = weight_.data();
  const std::int32_t* fi = full.i.data();
  const std::int32_t* fj = full.j.data();
  const std::uint8_t* fshift = full.shift.data();
  const double* fhx = full.history_x.data();
  const double* fhy = full.history_y.data();
  const double* fmeff = full.effective_mass.data();
  const double* fri = full.radius_i.data();
  const double* frj = full.radius_j.data();
  const std::uint32_t* fowner = full.owner_start.data();
  const std::uint32_t* fstart = full.incident_start.data();
  const std::uint32_t* fincident = full.incident.data();
  std::uint32_t* near_of = near_index_.data();
  std::uint32_t* block_pairs = block_pairs_.data();
  std::uint32_t* block_entries = block_entries_.data();
  const auto block_begin = [n](std::int64_t b) {
    return std::min(static_cast<std::size_t>(b) * kBlock, n);
  };

  // 1. Which owned pairs are kept, counted per block (near_of holds 1 / kNone for now).
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < blocks; ++b) {
    std::uint32_t kept = 0;
    const std::size_t first = fowner[block_begin(b)], last = fowner[block_begin(b + 1)];
    for (std::size_t c = first; c < last; ++c) {
      const std::int32_t i = fi[c], j = fj[c];
      const std::uint8_t k = fshift[c];
      const double delx = x[i] - (x[j] + shifts.x[k]);
      const double dely = y[i] - (y[j] + shifts.y[k]);
      const double cut = fri[c] + frj[c] + near_skin;
      const bool keep = (delx * delx + dely * dely < cut * cut) | (fhx[c] != 0.0) |
                        (fhy[c] != 0.0) | (weight[i] == 0.0) | (weight[j] == 0.0);
      near_of[c] = keep ? 1u : kNone;
      kept += keep;
    }
    block_pairs[b + 1] = kept;
  }
  for (std::int64_t b = 0; b < blocks; ++b) block_pairs[b + 1] += block_pairs[b];
  const std::size_t nnear = block_pairs[blocks];

  VerletList& L = list_;
  L.set_size(nnear);
  size_padded(L.i, nnear, std::int32_t{0});
  size_padded(L.j, nnear, std::int32_t{0});
  size_padded(L.shift, nnear, std::uint8_t{0});
  size_padded(L.effective_mass, nnear, 1.0);
  for (aligned_vector<double>* a : {&L.history_x, &L.history_y, &L.force_x, &L.force_y,
                                    &L.torque_unit, &L.radius_i, &L.radius_j})
    size_padded(*a, nnear, 0.0);
  grow(full_index_, nnear);
  L.owner_start.resize(n + 1);
  L.incident_start.resize(n + 1);
  grow(L.incident, 2 * nnear);
  std::int32_t* ni = L.i.data();
  std::int32_t* nj = L.j.data();
  std::uint8_t* nshift = L.shift.data();
  double* nhx = L.history_x.data();
  double* nhy = L.history_y.data();
  double* nmeff = L.effective_mass.data();
  double* nri = L.radius_i.data();
  double* nrj = L.radius_j.data();
  std::uint32_t* nowner = L.owner_start.data();
  std::uint32_t* nstart = L.incident_start.data();
  std::uint32_t* nincident = L.incident.data();
  std::uint32_t* to_full = full_index_.data();

  // 2. Near indices in pair order; copy the kept pairs.
  // Flat loops over a block's pairs and entries (a loop per particle would mispredict its
  // exit once per particle: most particles have 2-6 pairs), and branch-free: every pair is
  // written at `next`, which advances only for a kept one, so a dropped pair's copy is
  // overwritten by the next kept one; a dropped pair after the block's last kept one, whose
  // copy would land in the next block's first slot (another thread's), is not written.
  // near_of[c] becomes the near index c has or would have, with kDropped set if dropped.
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < blocks; ++b) {
    std::uint32_t next = block_pairs[b];
    const std::uint32_t next_end = block_pairs[b + 1];
    const std::size_t c_first = fowner[block_begin(b)], c_last = fowner[block_begin(b + 1)];
    for (std::size_t c = c_first; c < c_last; ++c) {
      const bool keep = near_of[c] != kNone;
      if (next < next_end) {
        to_full[next] = static_cast<std::uint32_t>(c);
        ni[next] = fi[c];
        nj[next] = fj[c];
        nshift[next] = fshift[c];
        nhx[next] = fhx[c];
        nhy[next] = fhy[c];
        nmeff[next] = fmeff[c];
        nri[next] = fri[c];
        nrj[next] = frj[c];
      }
      near_of[c] = keep ? next : (next | kDropped);
      next += keep;
    }
    // A particle's group starts where its first pair is or would be.
    for (std::size_t a = block_begin(b); a < block_begin(b + 1); ++a)
      nowner[a] = fowner[a] < c_last ? near_of[fowner[a]] & ~kDropped : block_pairs[b + 1];
  }
  nowner[n] = static_cast<std::uint32_t>(nnear);

  // 3. Kept incident entries per block, then 4. the entries, renumbered, in the same
  // (partner-id) order, flat and branch-free as in 2.; entry_next_ holds the output slot of
  // each entry, from which the particles' starts follow.
  grow(entry_next_, 2 * npairs);
  std::uint32_t* entry_next = entry_next_.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < blocks; ++b) {
    std::uint32_t kept = 0;
    const std::uint32_t first = fstart[block_begin(b)], last = fstart[block_begin(b + 1)];
    for (std::uint32_t e = first; e < last; ++e)
      kept += (near_of[fincident[e] >> 1] & kDropped) == 0;
    block_entries[b + 1] = kept;
  }
  for (std::int64_t b = 0; b < blocks; ++b) block_entries[b + 1] += block_entries[b];
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < blocks; ++b) {
    std::uint32_t next = block_entries[b];
    const std::uint32_t next_end = block_entries[b + 1];
    const std::uint32_t e_first = fstart[block_begin(b)], e_last = fstart[block_begin(b + 1)];
    for (std::uint32_t e = e_first; e < e_last; ++e) {
      const std::uint32_t entry = fincident[e];
      const std::uint32_t k = near_of[entry >> 1];
      const bool keep = (k & kDropped) == 0;
      if (next < next_end) nincident[next] = (k << 1) | (entry & 1u);
      entry_next[e] = next;
      next += keep;
    }
    for (std::size_t a = block_begin(b); a < block_begin(b + 1); ++a)
      nstart[a] = fstart[a] < e_last ? entry_next[fstart[a]] : block_entries[b + 1];
  }
  nstart[n] = static_cast<std::uint32_t>(2 * nnear);

  x0_.assign(p.x.begin(), p.x.end());
  y0_.assign(p.y.begin(), p.y.end());
  offset_ = offset;
  active_ = true;
  has_reference_ = true;
  ++prunes_;
}

void NearList::mark_fast_particles(const Particles& p, double near_skin, double offset, double ly,
                                   bool renew) {
  // A particle is fast if it moved more than kFastFraction near_skin (relative to the
  // shear flow) since the last prune; with no last prune for these particles, none is.
  const std::size_t n = p.size();
  weight_.assign(padded_size(n), 1.0);
  exempt_ = 0;
  if (!renew) return;
  const double gamma = strain_since_prune(offset, ly);
  const double threshold = kFastFraction * near_skin;
  const DisplacementReference old = reference(gamma);
  const std::int64_t ni = static_cast<std::int64_t>(n);
  double* weight = weight_.data();
  std::int64_t fast = 0;
#pragma omp parallel for schedule(static) reduction(+ : fast)
  for (std::int64_t a = 0; a < ni; ++a) {
    const double u2 =
        non_affine_displacement_sq(p.x[a], p.y[a], old, static_cast<std::size_t>(a));
    const bool is_fast = !(u2 < threshold * threshold);  // a NaN is fast too
    weight[a] = is_fast ? 0.0 : 1.0;
    fast += is_fast;
  }
  exempt_ = fast;
}

bool NearList::expired(const DisplacementMaxima& m, double gamma, double max_radius,
                       double near_skin) const {
  return skin_used_up(m, gamma, max_radius, near_skin);
}

void NearList::write_back_histories(VerletList& full) const {
  const std::int64_t nnear = static_cast<std::int64_t>(list_.size());
  const std::uint32_t* to_full = full_index_.data();
  const double *hx = list_.history_x.data(), *hy = list_.history_y.data();
  double *full_hx = full.history_x.data(), *full_hy = full.history_y.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < nnear; ++k) {
    full_hx[to_full[k]] = hx[k];
    full_hy[to_full[k]] = hy[k];
  }
}

void NearList::refresh_histories(const VerletList& full) {
  const std::int64_t nnear = static_cast<std::int64_t>(list_.size());
  const std::uint32_t* to_full = full_index_.data();
  double *hx = list_.history_x.data(), *hy = list_.history_y.data();
  const double *full_hx = full.history_x.data(), *full_hy = full.history_y.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < nnear; ++k) {
    hx[k] = full_hx[to_full[k]];
    hy[k] = full_hy[to_full[k]];
  }
}

void NearList::write_back_records(VerletList& full) const {
  // A pass over all of the Verlet list's pairs: the dropped ones get zero records (what the
  // kernel writes for a pair that does not touch).
  const std::int64_t npairs = static_cast<std::int64_t>(full.size());
  const std::uint32_t* near_of = near_index_.data();
  const double *fx = list_.force_x.data(), *fy = list_.force_y.data();
  const double* tu = list_.torque_unit.data();
  double *full_fx = full.force_x.data(), *full_fy = full.force_y.data();
  double* full_tu = full.torque_unit.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < npairs; ++c) {
    const std::uint32_t k = near_of[c];
    const bool kept = (k & kDropped) == 0;
    full_fx[c] = kept ? fx[k] : 0.0;
    full_fy[c] = kept ? fy[k] : 0.0;
    full_tu[c] = kept ? tu[k] : 0.0;
  }
}

}  // namespace dstmd
