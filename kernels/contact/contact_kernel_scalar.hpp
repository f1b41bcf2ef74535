// Scalar reference contact kernel: LAMMPS gran/hooke/history in 2D (SPEC.md section 1).
//
// Pure function of (particle arrays, Verlet list, shift table, law) -> (per-pair force
// records, tangential history, hook accumulators). It writes nothing else; the per-particle
// sums are made afterwards by reduce_pair_forces() in a fixed order (ARCHITECTURE.md).
// The arithmetic follows LAMMPS's PairGranHookeHistory::compute operation by operation
// (terms with delz = 0 dropped, which is exact), so results agree to round-off.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/contact_sample.hpp>
#include <dstmd/core/pair_view.hpp>
#include <dstmd/core/shift_table.hpp>

namespace dstmd {

/// Read-only particle arrays the kernel needs.
struct ParticleView {
  const double* x;
  const double* y;
  const double* vx;
  const double* vy;
  const double* omega;
  const double* radius;
  const double* mass;
  /// Optional copy of (x, y, vx, vy) as 32-byte rows (kinematic_rows.hpp), aligned to 32
  /// bytes; the vector kernels load from it when present, else they gather.
  const double* rows = nullptr;
};

/// Analysis hook that does nothing: the compiler removes every trace of it.
/// A hook provides `static constexpr bool enabled`, contact(const ContactSample&) for
/// every touching pair and separation(const SeparationSample&) for pairs whose history is
/// discarded at this evaluation.
struct NoHook {
  static constexpr bool enabled = false;
  void contact(const ContactSample&) {}
  void separation(const SeparationSample&) {}
};

template <bool UpdateHistory, class Hook>
inline void contact_forces_scalar(const ParticleView& p, const PairView& pairs,
                                  std::size_t begin, std::size_t end, const ShiftTable& shifts,
                                  const ContactLaw& law, double dt, Hook& hook) {
  const double kn = law.kn, kt = law.kt, gamman = law.gamma_n;
  const double gammat = law.effective_gamma_t(), xmu = law.mu;
  const bool weighted = law.mass_weighted_damping;
  for (std::size_t c = begin; c < end; ++c) {
    const std::int32_t i = pairs.i[c], j = pairs.j[c];
    const std::uint8_t k = pairs.shift[c];
    const double delx = p.x[i] - (p.x[j] + shifts.x[k]);
    const double dely = p.y[i] - (p.y[j] + shifts.y[k]);
    const double rsq = delx * delx + dely * dely;
    const double radi = p.radius[i], radj = p.radius[j];
    const double radsum = radi + radj;
    if (rsq >= radsum * radsum) {
      // Not touching: history zeroed at once (SPEC.md section 1).
      if constexpr (Hook::enabled) {
        if (pairs.history_x[c] != 0.0 || pairs.history_y[c] != 0.0)
          hook.separation(SeparationSample{c, i, j, pairs.history_x[c], pairs.history_y[c], kt});
      }
      pairs.history_x[c] = 0.0;
      pairs.history_y[c] = 0.0;
      pairs.force_x[c] = 0.0;
      pairs.force_y[c] = 0.0;
      pairs.torque_unit[c] = 0.0;
      continue;
    }
    const double r = std::sqrt(rsq);
    const double rinv = 1.0 / r;
    const double rsqinv = 1.0 / rsq;

    // Relative translational velocity; j's image carries the Lees–Edwards jump.
    const double vr1 = p.vx[i] - (p.vx[j] + shifts.vx[k]);
    const double vr2 = p.vy[i] - p.vy[j];
    const double vnnr = vr1 * delx + vr2 * dely;
    const double vn1 = delx * vnnr * rsqinv;
    const double vn2 = dely * vnnr * rsqinv;
    const double vt1 = vr1 - vn1;
    const double vt2 = vr2 - vn2;
    const double wr3 = (radi * p.omega[i] + radj * p.omega[j]) * rinv;

    const double mi = p.mass[i], mj = p.mass[j];
    const double meff = weighted ? mi * mj / (mi + mj) : 1.0;

    // Normal force: Hooke spring plus dashpot; ccel * del is the force on i.
    const double damp = meff * gamman * vnnr * rsqinv;
    const double ccel = kn * (radsum - r) * rinv - damp;

    // Tangential relative velocity at the contact (full radii in the rotational part).
    const double vtr1 = vt1 + dely * wr3;
    const double vtr2 = vt2 - delx * wr3;

    double s1 = pairs.history_x[c], s2 = pairs.history_y[c];
    const double xi_old_x = s1, xi_old_y = s2;
    if constexpr (UpdateHistory) {
      s1 += vtr1 * dt;
      s2 += vtr2 * dt;
    }
    const double shrmag = std::sqrt(s1 * s1 + s2 * s2);
    if constexpr (UpdateHistory) {
      // Project onto the plane perpendicular to n (no rescaling of the length).
      const double rsht = (s1 * delx + s2 * dely) * rsqinv;
      s1 -= rsht * delx;
      s2 -= rsht * dely;
    }
    const double xi_trial_x = s1, xi_trial_y = s2;

    double fs1 = -(kt * s1 + meff * gammat * vtr1);
    double fs2 = -(kt * s2 + meff * gammat * vtr2);
    const double fs = std::sqrt(fs1 * fs1 + fs2 * fs2);
    const double fn = xmu * std::fabs(ccel * r);
    bool sliding = false;
    if (fs > fn) {
      sliding = true;
      if (shrmag != 0.0) {
        // Reset the history so that spring plus dashpot gives exactly the capped force.
        const double c1 = meff * gammat * vtr1 / kt;
        const double c2 = meff * gammat * vtr2 / kt;
        s1 = (fn / fs) * (s1 + c1) - c1;
        s2 = (fn / fs) * (s2 + c2) - c2;
        fs1 *= fn / fs;
        fs2 *= fn / fs;
      } else {
        fs1 = fs2 = 0.0;
      }
    }
    // Stored even without UpdateHistory: LAMMPS's setup evaluation skips the increment and
    // the projection but still applies the Coulomb reset.
    pairs.history_x[c] = s1;
    pairs.history_y[c] = s2;

    const double fx = delx * ccel + fs1;
    const double fy = dely * ccel + fs2;
    const double tor3 = rinv * (delx * fs2 - dely * fs1);
    pairs.force_x[c] = fx;
    pairs.force_y[c] = fy;
    pairs.torque_unit[c] = tor3;

    if constexpr (Hook::enabled) {
      ContactSample s;
      s.pair = c;
      s.i = i;
      s.j = j;
      s.shift = k;
      s.dx = delx;
      s.dy = dely;
      s.r = r;
      s.overlap = radsum - r;
      s.kn = kn;
      s.fnx = delx * ccel;
      s.fny = dely * ccel;
      s.ftx = fs1;
      s.fty = fs2;
      s.vn = vnnr * rinv;
      s.vtx = vtr1;
      s.vty = vtr2;
      s.damping_mass = meff;
      s.gamma_n = gamman;
      s.gamma_t = gammat;
      s.kt = kt;
      s.xi_old_x = xi_old_x;
      s.xi_old_y = xi_old_y;
      s.xi_trial_x = xi_trial_x;
      s.xi_trial_y = xi_trial_y;
      s.xi_x = s1;
      s.xi_y = s2;
      s.sliding = sliding;
      s.torque_i = -radi * tor3;
      s.torque_j = -radj * tor3;
      hook.contact(s);
    }
  }
}

}  // namespace dstmd
