#include <dstmd/core/particles.hpp>

namespace dstmd {

namespace {
template <class V>
void resize_padded(V& v, std::size_t n) {
  v.assign(padded_size(n), typename V::value_type{});
}
template <class V>
void permute_one(V& v, const std::vector<std::uint32_t>& order, V& scratch) {
  scratch.assign(v.size(), typename V::value_type{});
  for (std::size_t k = 0; k < order.size(); ++k) scratch[k] = v[order[k]];
  v.swap(scratch);
}
}  // namespace

void Particles::resize(std::size_t n) {
  n_ = n;
  resize_padded(id, n);
  resize_padded(type, n);
  for (auto* a : {&radius, &mass, &x, &y, &vx, &vy, &omega, &fx, &fy, &torque,
                  &half_dt_over_mass, &half_dt_over_inertia})
    resize_padded(*a, n);
}

void Particles::update_integration_factors(double dt, InertiaShape shape) {
  // LAMMPS FixNVESphere: dtf = 0.5 dt ftm2v; dtfm = dtf / rmass;
  // dtfrotate = dtf / inertia; dtirotate = dtfrotate / (radius*radius*rmass).
  const double dtf = 0.5 * dt;
  const double dtfrotate = dtf / inertia_factor(shape);
  for (std::size_t i = 0; i < n_; ++i) {
    half_dt_over_mass[i] = dtf / mass[i];
    half_dt_over_inertia[i] = dtfrotate / (radius[i] * radius[i] * mass[i]);
  }
}

void Particles::permute(const std::vector<std::uint32_t>& order) {
  aligned_vector<std::int64_t> si;
  aligned_vector<std::int32_t> st;
  aligned_vector<double> sd;
  permute_one(id, order, si);
  permute_one(type, order, st);
  for (auto* a : {&radius, &mass, &x, &y, &vx, &vy, &omega, &fx, &fy, &torque,
                  &half_dt_over_mass, &half_dt_over_inertia})
    permute_one(*a, order, sd);
}

double smallest_diameter(const Particles& p) {
  if (p.size() == 0) return 0.0;
  double r = p.radius[0];
  for (std::size_t k = 1; k < p.size(); ++k) r = r < p.radius[k] ? r : p.radius[k];
  return 2.0 * r;
}

}  // namespace dstmd
