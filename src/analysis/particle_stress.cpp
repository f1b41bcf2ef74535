#include <dstmd/analysis/particle_stress.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace dstmd {

double correlation_coefficient(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size())
    throw std::invalid_argument("correlation_coefficient: series of different lengths");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = a.size();
  if (n < 2) return nan;
  double ma = 0, mb = 0;
  for (std::size_t k = 0; k < n; ++k) {
    ma += a[k];
    mb += b[k];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double cab = 0, caa = 0, cbb = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double da = a[k] - ma, db = b[k] - mb;
    cab += da * db;
    caa += da * da;
    cbb += db * db;
  }
  if (!(caa > 0.0 && cbb > 0.0)) return nan;
  return cab / std::sqrt(caa * cbb);
}

void ParticleStressHook::clear() {
  std::fill(torque_.begin(), torque_.end(), 0.0);
  std::fill(moment_xy_.begin(), moment_xy_.end(), 0.0);
  std::fill(contacts_.begin(), contacts_.end(), 0);
}

ParticleStress ParticleStressHook::finish(const Simulation& sim) const {
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  if (n != torque_.size())
    throw std::invalid_argument("ParticleStressHook::finish: particle count differs");
  const LeesEdwardsBox& box = sim.box();
  ParticleStress out;
  out.step = sim.step_count();
  out.time = static_cast<double>(out.step) * box.dt();
  out.strain = box.strain(out.step);
  out.boundary_displacement = out.strain * box.ly();
  out.id.assign(p.id.begin(), p.id.begin() + static_cast<std::ptrdiff_t>(n));
  out.torque = torque_;
  out.contacts = contacts_;
  out.shear_stress.resize(n);
  std::vector<double> s2(n), tau2(n);
  double sum_tau = 0, sum_tau2 = 0, sum_s2 = 0;
  for (std::size_t a = 0; a < n; ++a) {
    // s_i = -(1/(2 a_i)) sum_c r_x f_y, a_i = pi R_i^2 (SPEC.md section 6).
    const double area = M_PI * p.radius[a] * p.radius[a];
    out.shear_stress[a] = -moment_xy_[a] / (2.0 * area);
    s2[a] = out.shear_stress[a] * out.shear_stress[a];
    tau2[a] = torque_[a] * torque_[a];
    sum_tau += torque_[a];
    sum_tau2 += tau2[a];
    sum_s2 += s2[a];
  }
  if (n > 0) {
    const double inv_n = 1.0 / static_cast<double>(n);
    out.mean_torque = sum_tau * inv_n;
    out.torque_second_moment = sum_tau2 * inv_n;
    out.shear_stress_second_moment = sum_s2 * inv_n;
  }
  out.stress_torque_correlation = correlation_coefficient(out.shear_stress, out.torque);
  out.squared_stress_torque_correlation = correlation_coefficient(s2, tau2);
  return out;
}

}  // namespace dstmd
