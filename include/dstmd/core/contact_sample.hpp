// What the force loop tells an analysis hook about one touching contact.
#pragma once

#include <cstddef>
#include <cstdint>

namespace dstmd {

/// One touching contact at one force evaluation. Vectors point from j (image) to i; forces
/// are those on i (j receives the opposite). Velocities are the half-step velocities the
/// force law used (SPEC.md section 2).
struct ContactSample {
  std::size_t pair;       ///< index in the Verlet list
  std::int32_t i, j;      ///< particle indices (j's image is the one in contact)
  std::uint8_t shift;     ///< image shift index of j (see ShiftTable)
  double dx, dy, r;       ///< branch vector r_ij = x_i - x_j(image), |r_ij|
  double overlap;         ///< R_i + R_j - r > 0
  double kn;              ///< normal stiffness used
  double fnx, fny;        ///< normal force on i (spring + dashpot)
  double ftx, fty;        ///< tangential force on i, after the Coulomb cap
  double vn;              ///< normal relative velocity v_r . n (negative when approaching)
  double vtx, vty;        ///< tangential relative velocity at the contact point
  double damping_mass;    ///< m_eff (mass-weighted damping) or 1 (raw)
  double gamma_n, gamma_t, kt;  ///< damping rates and tangential stiffness used
  double xi_old_x, xi_old_y;      ///< history before this evaluation
  double xi_trial_x, xi_trial_y;  ///< history after increment and projection, before the cap
  double xi_x, xi_y;      ///< history after the cap (what is stored)
  bool sliding;           ///< the Coulomb cap was applied
  double torque_i, torque_j;  ///< torques this contact exerts on i and j (z)
};

/// A pair that stopped touching while it still carried tangential history: the history
/// (and its spring energy 1/2 kt |xi|^2) is discarded at this evaluation.
struct SeparationSample {
  std::size_t pair;
  std::int32_t i, j;
  double xi_x, xi_y;  ///< the discarded history
  double kt;
};

}  // namespace dstmd
