#include "verlet_list.hpp"

namespace dstmd {

void VerletList::resize(std::size_t n) {
  n_ = n;
  const std::size_t np = padded_size(n);
  i.assign(np, 0);
  j.assign(np, 0);
  shift.assign(np, 0);
  for (auto* a : {&history_x, &history_y, &force_x, &force_y, &torque_unit, &effective_mass,
                  &radius_i, &radius_j})
    a->assign(np, 0.0);
}

void VerletList::update_pair_constants(const double* mass, const double* radius) {
  effective_mass.assign(padded_size(n_), 1.0);
  radius_i.assign(padded_size(n_), 0.0);
  radius_j.assign(padded_size(n_), 0.0);
  for (std::size_t c = 0; c < n_; ++c) {
    const double mi = mass[i[c]], mj = mass[j[c]];
    effective_mass[c] = mi * mj / (mi + mj);
    radius_i[c] = radius[i[c]];
    radius_j[c] = radius[j[c]];
  }
}

std::size_t VerletList::bytes() const {
  return i.capacity() * 4 + j.capacity() * 4 + shift.capacity() +
         8 * (history_x.capacity() + history_y.capacity() + force_x.capacity() +
              force_y.capacity() + torque_unit.capacity() + effective_mass.capacity() +
              radius_i.capacity() + radius_j.capacity()) +
         4 * (incident_start.capacity() + incident.capacity());
}

}  // namespace dstmd
