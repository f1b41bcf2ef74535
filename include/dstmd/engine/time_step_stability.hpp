// How large a time step the integrator can take: the stability limit of velocity Verlet for
// one contact of the linear spring-dashpot law (SPEC.md sections 1-2), and the error raised
// when a run blows up anyway.
//
// One sticking contact is two damped oscillators, x'' = -w^2 x - g x':
//   - normal mode: x is the overlap, w^2 = kn / m_eff, g = gamma_n (mass-weighted damping)
//     or gamma_n / m_eff (raw);
//   - tangential mode: x is the tangential spring elongation xi, driven by the relative
//     tangential velocity including the rotations R_a omega_a + R_b omega_b. Its inverse
//     mass is 1/m_a + 1/m_b + R_a^2/I_a + R_b^2/I_b = (1 + 1/c) / m_eff for I = c m R^2,
//     so w^2 = kt (1 + 1/c) / m_eff, g = gamma_t (1 + 1/c) (mass-weighted) or
//     gamma_t (1 + 1/c) / m_eff (raw); gamma_t is zero with dampflag 0.
// Velocity Verlet as LAMMPS runs it evaluates the damping with the half-step velocity, so
// over one step v' = (1 - g dt) v - w^2 dt x, x' = x + dt v'. That map has determinant
// 1 - g dt and trace 2 - w^2 dt^2 - g dt; both eigenvalues lie inside the unit circle iff
//   w^2 dt^2 + 2 g dt < 4
// (the Schur-Cohn conditions for a 2x2 map), i.e. dt < (sqrt(g^2 + 4 w^2) - g) / w^2.
// For g = 0 this is the familiar w dt < 2.
//
// A contact network is stiffer than one contact: a particle pressed by several neighbours
// oscillates faster (the alternating mode of a compressed chain has twice the w^2 and g
// of one contact), so dt below the one-contact limit is necessary, not sufficient:
// network_stability.hpp gives the limit of a network's stiffest mode. Runs that blow up
// anyway are caught at run time (NumericalInstability).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/numerical_instability.hpp>
#include <dstmd/core/particles.hpp>

namespace dstmd {

/// x'' = -omega_squared x - damping_rate x'.
struct OscillatorMode {
  double omega_squared = 0.0;
  double damping_rate = 0.0;
  /// Largest stable velocity-Verlet step (infinite for a free mode).
  double dt_limit() const;
  /// Duration of one contact, pi / (damped angular frequency); infinite when overdamped
  /// or without a spring.
  double contact_time() const;
};

struct ContactStability {
  OscillatorMode normal, tangential;
  /// min of the two modes' limits.
  double dt_limit() const;
  /// "normal" or "tangential": the mode that sets dt_limit().
  const char* limiting_mode() const;
};

/// One contact between particles of masses mass_a and mass_b under `law`, rotational
/// inertia I = inertia_factor(shape) m R^2. `viscous_damping` (LAMMPS fix viscous, the
/// packing preparation's drag f = -c v) adds c (1/m_a + 1/m_b) / 2 to the normal mode's
/// rate: exact for equal masses, where the drag damps the relative coordinate at c / m.
ContactStability contact_stability(const ContactLaw& law, InertiaShape shape,
                                   double viscous_damping, double mass_a, double mass_b);

/// The most restrictive contact of `p`: the one between its two lightest particles (every
/// term of w^2 and g scales with 1/m). Needs at least two particles.
ContactStability lightest_contact_stability(const Particles& p, const ContactLaw& law,
                                            InertiaShape shape, double viscous_damping);

/// Why `dt` is not below s.dt_limit(), for error messages: both modes' limits and the
/// contact time.
std::string unstable_time_step_message(const ContactStability& s, double dt);

/// Throws std::invalid_argument (unstable_time_step_message) unless dt < the limit of the
/// lightest contact of p; nothing to check for fewer than two particles.
void require_stable_time_step(const Particles& p, const ContactLaw& law, InertiaShape shape,
                              double viscous_damping, double dt);

/// Index of the first particle with a non-finite position, velocity or angular velocity,
/// or p.size() if there is none.
std::size_t first_non_finite(const Particles& p);

}  // namespace dstmd
