#include <dstmd/neighbour/verlet_list.hpp>

#include <algorithm>
#include <numeric>
#include <tuple>

namespace dstmd {

void VerletList::resize(std::size_t n) {
  n_ = n;
  const std::size_t np = padded_size(n);
  // Sized here (only growth beyond the old size is written); zeroed below over the threads,
  // since serial fills were a large share of the rebuild's serial time.
  reserve_with_headroom(i, np);
  reserve_with_headroom(j, np);
  reserve_with_headroom(shift, np);
  i.resize(np);
  j.resize(np);
  shift.resize(np);
  for (auto* a : {&history_x, &history_y, &force_x, &force_y, &torque_unit, &effective_mass,
                  &radius_i, &radius_j}) {
    reserve_with_headroom(*a, np);
    a->resize(np);
  }
  std::int32_t* pi = i.data();
  std::int32_t* pj = j.data();
  std::uint8_t* pk = shift.data();
  // The pair constants are only sized: every caller sets them next, for the padding too
  // (update_pair_constants).
  double* zeroed[] = {history_x.data(), history_y.data(), force_x.data(), force_y.data(),
                      torque_unit.data()};
  const std::int64_t end = static_cast<std::int64_t>(np);
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < end; ++c) {
    pi[c] = 0;
    pj[c] = 0;
    pk[c] = 0;
    for (double* a : zeroed) a[c] = 0.0;
  }
}

void VerletList::update_pair_constants(const double* mass, const double* radius) {
  const std::size_t np = padded_size(n_);
  effective_mass.resize(np);
  radius_i.resize(np);
  radius_j.resize(np);
  const std::int64_t n = static_cast<std::int64_t>(n_);
  const std::int64_t end = static_cast<std::int64_t>(np);
  // Padding lanes: m_eff 1 and radii 0 (finite values for the masked lanes of the kernels).
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < end; ++c) {
    if (c < n) {
      const double mi = mass[i[c]], mj = mass[j[c]];
      effective_mass[c] = mi * mj / (mi + mj);
      radius_i[c] = radius[i[c]];
      radius_j[c] = radius[j[c]];
    } else {
      effective_mass[c] = 1.0;
      radius_i[c] = 0.0;
      radius_j[c] = 0.0;
    }
  }
}

bool VerletList::grouped_by_owner(std::size_t n, const std::int64_t* id) const {
  if (owner_start.size() != n + 1 || owner_start.front() != 0 || owner_start.back() != n_)
    return false;
  // Checked at every merge rebuild, so over the threads (no early exit: a list that fails
  // is the rare case).
  const std::int64_t ni = static_cast<std::int64_t>(n);
  bool ok = true;
#pragma omp parallel for schedule(static) reduction(&& : ok)
  for (std::int64_t a = 0; a < ni; ++a) {
    if (owner_start[a] > owner_start[a + 1]) {
      ok = false;
      continue;
    }
    for (std::size_t c = owner_start[a]; c < owner_start[a + 1]; ++c) {
      if (i[c] < 0 || j[c] < 0 || static_cast<std::size_t>(i[c]) >= n ||
          static_cast<std::size_t>(j[c]) >= n || owner_of(i[c], j[c]) != a) {
        ok = false;
        break;
      }
      if (c > owner_start[a] &&
          std::pair(id[partner_of(i[c - 1], j[c - 1])], shift[c - 1]) >
              std::pair(id[partner_of(i[c], j[c])], shift[c])) {
        ok = false;
        break;
      }
    }
  }
  return ok;
}

void VerletList::group_by_owner(std::size_t n, const std::int64_t* id) {
  std::vector<std::uint32_t> order(n_);
  std::iota(order.begin(), order.end(), 0u);
  auto key = [&](std::uint32_t c) {
    return std::tuple(owner_of(i[c], j[c]), id[partner_of(i[c], j[c])], shift[c]);
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t u, std::uint32_t v) { return key(u) < key(v); });
  auto permute = [&](auto& a) {
    auto old = a;
    for (std::size_t c = 0; c < n_; ++c) a[c] = old[order[c]];
  };
  permute(i);
  permute(j);
  permute(shift);
  for (auto* a : {&history_x, &history_y, &force_x, &force_y, &torque_unit, &effective_mass,
                  &radius_i, &radius_j})
    if (a->size() >= n_) permute(*a);
  std::vector<std::uint32_t> position(n_);
  for (std::size_t c = 0; c < n_; ++c) position[order[c]] = static_cast<std::uint32_t>(c);
  for (std::uint32_t& e : incident) e = (position[e >> 1] << 1) | (e & 1u);
  owner_start.assign(n + 1, 0);
  for (std::size_t c = 0; c < n_; ++c) ++owner_start[static_cast<std::size_t>(owner_of(i[c], j[c])) + 1];
  for (std::size_t a = 0; a < n; ++a) owner_start[a + 1] += owner_start[a];
}

std::size_t VerletList::bytes() const {
  return i.capacity() * 4 + j.capacity() * 4 + shift.capacity() +
         8 * (history_x.capacity() + history_y.capacity() + force_x.capacity() +
              force_y.capacity() + torque_unit.capacity() + effective_mass.capacity() +
              radius_i.capacity() + radius_j.capacity()) +
         4 * (incident_start.capacity() + incident.capacity() + owner_start.capacity());
}

}  // namespace dstmd
