#include "verlet_list.hpp"

#include <algorithm>
#include <numeric>
#include <tuple>

namespace dstmd {

void VerletList::resize(std::size_t n) {
  n_ = n;
  const std::size_t np = padded_size(n);
  reserve_with_headroom(i, np);
  reserve_with_headroom(j, np);
  reserve_with_headroom(shift, np);
  i.assign(np, 0);
  j.assign(np, 0);
  shift.assign(np, 0);
  for (auto* a : {&history_x, &history_y, &force_x, &force_y, &torque_unit, &effective_mass,
                  &radius_i, &radius_j}) {
    reserve_with_headroom(*a, np);
    a->assign(np, 0.0);
  }
}

void VerletList::update_pair_constants(const double* mass, const double* radius) {
  effective_mass.assign(padded_size(n_), 1.0);
  radius_i.assign(padded_size(n_), 0.0);
  radius_j.assign(padded_size(n_), 0.0);
  const std::int64_t np = static_cast<std::int64_t>(n_);
#pragma omp parallel for schedule(static)
  for (std::int64_t c = 0; c < np; ++c) {
    const double mi = mass[i[c]], mj = mass[j[c]];
    effective_mass[c] = mi * mj / (mi + mj);
    radius_i[c] = radius[i[c]];
    radius_j[c] = radius[j[c]];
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
