#include "verlet_list.hpp"

namespace dstmd {

void VerletList::resize(std::size_t n) {
  n_ = n;
  const std::size_t np = padded_size(n);
  i.assign(np, 0);
  j.assign(np, 0);
  shift.assign(np, 0);
  for (auto* a : {&history_x, &history_y, &force_x, &force_y, &torque_unit, &effective_mass})
    a->assign(np, 0.0);
}

void VerletList::update_effective_mass(const double* mass) {
  effective_mass.assign(padded_size(n_), 1.0);
  for (std::size_t c = 0; c < n_; ++c) {
    const double mi = mass[i[c]], mj = mass[j[c]];
    effective_mass[c] = mi * mj / (mi + mj);
  }
}

std::size_t VerletList::bytes() const {
  return i.capacity() * 4 + j.capacity() * 4 + shift.capacity() +
         8 * (history_x.capacity() + history_y.capacity() + force_x.capacity() +
              force_y.capacity() + torque_unit.capacity() + effective_mass.capacity()) +
         4 * (incident_start.capacity() + incident.capacity());
}

}  // namespace dstmd
