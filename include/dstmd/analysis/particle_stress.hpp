// Per-particle torque and shear stress (SPEC.md section 6), measured by an analysis hook.
//
// For contact c between i and j, with r^c = x_i - x_j(image) and f^c the force on i:
//   tau_i = sum_{c on i} torque of c on i          (ContactSample torque_i / torque_j)
//   s_i   = -(1 / (2 a_i)) sum_{c on i} r^c_x f^c_y,   a_i = pi R_i^2 (the disk's own area)
// Seen from j the branch vector is -r and the force -f, so both particles of a contact get
// the same r_x f_y. Each contact is counted on both particles and the factor 1/2 undoes
// that: sum_i a_i s_i = -sum_c r^c_x f^c_y = A sigma_xy (the contact stress, normal plus
// tangential, SPEC.md section 4). a_i is not a Voronoi area, so the s_i do not average to
// sigma_xy: the area-weighted mean is sum a_i s_i / sum a_i = sigma_xy / phi.
//
// Usage at a sampling step:
//   ParticleStressHook per_particle(sim.particles().size());
//   sim.step(per_particle);
//   ParticleStress ps = per_particle.finish(sim);
#pragma once

#include <cstdint>
#include <vector>

#include <dstmd/core/contact_sample.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd {

/// One sample. Vectors are indexed by particle index of the step (id gives the identity;
/// indices change when the list re-sorts particles).
struct ParticleStress {
  std::int64_t step = 0;
  double time = 0, strain = 0;
  double boundary_displacement = 0;  ///< the paper's gamma: true strain x Ly (SPEC.md 6)
  std::vector<std::int64_t> id;
  std::vector<double> torque;        ///< tau_i (z)
  std::vector<double> shear_stress;  ///< s_i = -(1/(2 pi R_i^2)) sum_c r_x f_y
  std::vector<std::int32_t> contacts;
  double mean_torque = 0;                 ///< T = (1/N) sum_i tau_i
  double torque_second_moment = 0;        ///< <tau^2> = (1/N) sum_i tau_i^2
  double shear_stress_second_moment = 0;  ///< <s^2> = (1/N) sum_i s_i^2
  /// Pearson correlation over particles of (s_i, tau_i), and of (s_i^2, tau_i^2) (do large
  /// stresses sit on large torques?). NaN if a variance vanishes. The paper's Supplementary
  /// Figs. 4-5 correlate the time series of <s^2> and <tau^2>: feed those to
  /// correlation_coefficient().
  double stress_torque_correlation = 0;
  double squared_stress_torque_correlation = 0;
};

/// Pearson correlation coefficient of two equally long series (NaN if either has zero
/// variance or fewer than two entries).
double correlation_coefficient(const std::vector<double>& a, const std::vector<double>& b);

class ParticleStressHook {
 public:
  static constexpr bool enabled = true;
  explicit ParticleStressHook(std::size_t n_particles)
      : torque_(n_particles, 0.0), moment_xy_(n_particles, 0.0), contacts_(n_particles, 0) {}

  void contact(const ContactSample& s) {
    const double rxfy = s.dx * (s.fny + s.fty);  // the same seen from j: (-r_x)(-f_y)
    torque_[s.i] += s.torque_i;
    torque_[s.j] += s.torque_j;
    moment_xy_[s.i] += rxfy;
    moment_xy_[s.j] += rxfy;
    ++contacts_[s.i];
    ++contacts_[s.j];
  }
  void separation(const SeparationSample&) {}

  /// Call after the step. Throws std::invalid_argument if the particle count differs.
  ParticleStress finish(const Simulation& sim) const;
  /// Zero the accumulators (reuse the hook for another sample).
  void clear();

 private:
  std::vector<double> torque_;     ///< sum of contact torques
  std::vector<double> moment_xy_;  ///< sum_c r_x f_y
  std::vector<std::int32_t> contacts_;
};

}  // namespace dstmd
