// Parameters of the contact law (SPEC.md section 1), as the kernels consume them.
#pragma once

namespace dstmd {

/// Coefficients of LAMMPS gran/hooke/history. Invariants are checked by the profile
/// reader: kn > 0, kt > 0, gamma_n >= 0, gamma_t >= 0, mu >= 0.
struct ContactLaw {
  double kn = 1.0;       ///< normal spring constant
  double kt = 0.5;       ///< tangential spring constant
  double gamma_n = 1.0;  ///< normal damping (rate, times m_eff when mass_weighted)
  double gamma_t = 1.0;  ///< tangential damping before dampflag is applied
  double mu = 1.0;       ///< Coulomb friction coefficient
  bool tangential_damping = true;  ///< LAMMPS dampflag: 0 sets gamma_t to zero
  /// true: damping force m_eff gamma v (LAMMPS); false: gamma v (the raw eta of the paper).
  bool mass_weighted_damping = true;

  /// gamma_t as the force loop uses it (LAMMPS: `if (dampflag == 0) gammat = 0.0`).
  double effective_gamma_t() const { return tangential_damping ? gamma_t : 0.0; }
  /// LAMMPS default kt when given as NULL.
  static double lammps_default_kt(double kn) { return kn * 2.0 / 7.0; }
  /// LAMMPS default gamma_t when given as NULL.
  static double lammps_default_gamma_t(double gamma_n) { return 0.5 * gamma_n; }
};

}  // namespace dstmd
