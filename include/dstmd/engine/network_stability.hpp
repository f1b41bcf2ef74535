// The time-step limit of a contact network: the velocity-Verlet limit of its stiffest mode.
//
// The touching pairs (overlap > 0) linearised as sticking contacts give M q'' = -K q - C q'
// with q = (x, y, theta) per particle, M = diag(m, m, I), I = c m R^2, and per contact
// the normal row B_n = n . (dq_a - dq_b) and the tangential row of the contact point's slip,
// B_t = t . (dq_a - dq_b) - R_a dtheta_a - R_b dtheta_b (t = n rotated by +90 degrees, as
// in LAMMPS's vtr):
//   K = sum_c kn B_n^T B_n + kt B_t^T B_t,
//   C = sum_c gn_c B_n^T B_n + gt_c B_t^T B_t,
// gn_c = gamma_n m_eff (mass-weighted) or gamma_n (raw), gt_c the same with the effective
// gamma_t (zero with dampflag 0); with mu = 0 there is no tangential force (kt, gt dropped).
// The geometric stiffness -kn delta / r (I - n n) of a compressed contact softens it and is
// left out: the estimate is on the stiff side by delta / r.
//
// The largest eigenvalue of M^-1 K is that of A = M^-1/2 K M^-1/2 (symmetric, positive
// semi-definite), found by power iteration, matrix-free: A v costs one pass over the pairs
// and one gather over each particle's incident pairs (in the list's fixed order: the
// result does not depend on the thread count). Rayleigh quotients of power iterates of a
// positive semi-definite matrix increase monotonically towards the top eigenvalue, so the
// estimate is from below; dt_limit() takes w^2 and g times kEstimateSafety. The mode's
// damping rate is the Rayleigh quotient g = v^T C~ v / v^T v with the same vector (exact
// when C is proportional to K contact by contact, e.g. equal masses with gamma_n / kn =
// gamma_t / kt; otherwise g lies between the extremes of gn_c / kn and gt_c / kt times w^2).
// Where damping is not proportional (the paper's law has gamma_t / kt = 2 gamma_n / kn) a
// less stiff, more damped mode can limit dt first: the limiting mode is the top mode of
// M^-1/2 (dt^2 K + 2 dt C) M^-1/2 (every mode's w^2 dt^2 + 2 g dt at once), with dt iterated
// to that mode's own limit (a few rounds, warm-started). The one-contact limit
// (time_step_stability.hpp) is the case of one pair.
#pragma once

#include <cstddef>

#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/time_step_stability.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

namespace dstmd {

class Simulation;

struct NetworkStabilityOptions {
  int min_iterations = 20;
  int max_iterations = 1000;
  /// Converged when the Rayleigh quotient rose by less than this fraction over the last
  /// kConvergenceWindow iterations.
  double tolerance = 1e-5;
  static constexpr int kConvergenceWindow = 10;
  /// Rounds of the limiting mode's fixed point in dt (each a power iteration).
  int max_rounds = 6;
};

struct NetworkStability {
  /// Factor on the estimated w^2 and g for the power iteration's underestimate.
  static constexpr double kEstimateSafety = 1.05;

  std::size_t contacts = 0;  ///< touching pairs
  /// The stiffest mode as estimated: w^2 (Rayleigh quotient, from below) and its g.
  OscillatorMode stiffest;
  /// The mode of the smallest limit found (the top mode of dt^2 K + 2 dt C at its own
  /// limit dt; the stiffest mode if none is more restrictive).
  OscillatorMode limiting;
  /// Gershgorin bound on w^2 (above the true top eigenvalue; loose in 2D).
  double omega_squared_bound = 0.0;
  int iterations = 0;     ///< power iterations in all
  bool converged = false;  ///< every power iteration met the tolerance

  /// m with w^2 and g times kEstimateSafety.
  static OscillatorMode safe(const OscillatorMode& m);

  /// Largest stable velocity-Verlet step: the smaller of the stiffest and the limiting
  /// mode's limits, each with kEstimateSafety applied; infinite without contacts.
  double dt_limit() const;
};

/// The contact network of `p` at the current positions: the pairs of `list` that overlap
/// with the images of `shifts`. `viscous_damping` (fix viscous) adds its drag on the
/// mode's translations to g. Deterministic: the same for any thread count.
NetworkStability network_stability(const Particles& p, const VerletList& list,
                                   const ShiftTable& shifts, const ContactLaw& law,
                                   InertiaShape shape, double viscous_damping,
                                   const NetworkStabilityOptions& options = {});

/// The network of `sim` as its last evaluation saw it (the const Verlet list: valid after
/// setup(), a hooked step or a restore).
NetworkStability network_stability(const Simulation& sim,
                                   const NetworkStabilityOptions& options = {});

}  // namespace dstmd
