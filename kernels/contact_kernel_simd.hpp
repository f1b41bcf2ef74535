// Vectorised contact kernel (xsimd): the same contact law as contact_kernel_scalar.hpp,
// W pairs at a time, for one instruction set A (instantiated once per architecture in its
// own translation unit, see contact_kernel_dispatch.hpp).
//
// Differences to the scalar reference, all at the level of rounding: one square root and
// one division per pair (rinv = 1/sqrt(r^2), r = r^2 rinv, 1/r^2 = rinv^2), fused
// multiply-adds, the Coulomb test on squared magnitudes and one division for the cap ratio,
// 1/kt precomputed. Tests compare it with the reference in ulps of the force scale.
//
// Particle data are gathered by index (Zen 4 gathers are slow; see bench/RESULTS.md for
// the measured alternatives).
#pragma once

#include <cstddef>
#include <cstdint>

#include <xsimd/xsimd.hpp>

#include "contact_kernel_scalar.hpp"
#include "contact_sample_buffer.hpp"

namespace dstmd {

template <class A, bool UpdateHistory, bool Record>
void contact_forces_simd(const ParticleView& p, const PairView& pairs, std::size_t begin,
                         std::size_t end, const ShiftTable& shifts, const ContactLaw& law,
                         double dt, ContactSampleBuffer* samples) {
  using B = xsimd::batch<double, A>;
  using BI = xsimd::batch<std::int64_t, A>;
  constexpr std::size_t W = B::size;
  const B kn(law.kn), kt(law.kt), inv_kt(1.0 / law.kt), gamman(law.gamma_n);
  const B gammat(law.effective_gamma_t()), xmu(law.mu), vdt(dt), zero(0.0), one(1.0);
  const bool weighted = law.mass_weighted_damping;

  // begin is a multiple of W (callers split work in chunks of 1024 pairs); the last batch
  // is masked: its lanes past `end` read pair 0-0 padding and are zeroed like non-contacts.
  alignas(64) double lane_index[W];
  for (std::size_t l = 0; l < W; ++l) lane_index[l] = static_cast<double>(l);
  const B lanes = B::load_aligned(lane_index);
  for (std::size_t c = begin; c < end; c += W) {
    const std::size_t valid = end - c < W ? end - c : W;
    alignas(64) std::int64_t ii[W], jj[W], kk[W];
    for (std::size_t l = 0; l < W; ++l) {
      ii[l] = l < valid ? pairs.i[c + l] : 0;
      jj[l] = l < valid ? pairs.j[c + l] : 0;
      kk[l] = l < valid ? pairs.shift[c + l] : 0;
    }
    const BI bi = BI::load_aligned(ii), bj = BI::load_aligned(jj), bk = BI::load_aligned(kk);
    const B xi = B::gather(p.x, bi), yi = B::gather(p.y, bi);
    const B xj = B::gather(p.x, bj), yj = B::gather(p.y, bj);
    const B sx = B::gather(shifts.x, bk), sy = B::gather(shifts.y, bk);
    const B delx = xi - (xj + sx);
    const B dely = yi - (yj + sy);
    const B rsq = delx * delx + dely * dely;
    const B radi = B::gather(p.radius, bi), radj = B::gather(p.radius, bj);
    const B radsum = radi + radj;
    const auto touch = (rsq < radsum * radsum) && (lanes < B(static_cast<double>(valid)));
    const B hx_old = B::load_aligned(pairs.history_x + c);
    const B hy_old = B::load_aligned(pairs.history_y + c);
    if (xsimd::none(touch)) {
      if constexpr (Record) {
        LaneValues<W> v{};
        hx_old.store_aligned(v.xi_old_x);
        hy_old.store_aligned(v.xi_old_y);
        record_lanes(pairs, c, valid, v, law, samples);
      }
      zero.store_aligned(pairs.history_x + c);
      zero.store_aligned(pairs.history_y + c);
      zero.store_aligned(pairs.force_x + c);
      zero.store_aligned(pairs.force_y + c);
      zero.store_aligned(pairs.torque_unit + c);
      continue;
    }
    // Non-touching lanes compute with a harmless r^2 = 1 and are zeroed at the end.
    const B rsq_safe = xsimd::select(touch, rsq, one);
    const B rinv = one / xsimd::sqrt(rsq_safe);
    const B r = rsq_safe * rinv;
    const B rsqinv = rinv * rinv;

    const B svx = B::gather(shifts.vx, bk);
    const B vr1 = B::gather(p.vx, bi) - (B::gather(p.vx, bj) + svx);
    const B vr2 = B::gather(p.vy, bi) - B::gather(p.vy, bj);
    const B vnnr = xsimd::fma(vr1, delx, vr2 * dely);
    const B vn_scaled = vnnr * rsqinv;
    const B vt1 = xsimd::fnma(delx, vn_scaled, vr1);  // vr1 - delx vnnr / r^2
    const B vt2 = xsimd::fnma(dely, vn_scaled, vr2);
    const B wr3 = xsimd::fma(radi, B::gather(p.omega, bi), radj * B::gather(p.omega, bj)) * rinv;

    B meff = one;
    if (weighted) {
      const B mi = B::gather(p.mass, bi), mj = B::gather(p.mass, bj);
      meff = mi * mj / (mi + mj);
    }
    const B ccel = kn * (radsum - r) * rinv - meff * gamman * vn_scaled;

    const B vtr1 = xsimd::fma(dely, wr3, vt1);
    const B vtr2 = xsimd::fnma(delx, wr3, vt2);

    B s1 = hx_old, s2 = hy_old;
    if constexpr (UpdateHistory) {
      s1 = xsimd::fma(vtr1, vdt, s1);
      s2 = xsimd::fma(vtr2, vdt, s2);
    }
    const B shrmag2 = xsimd::fma(s1, s1, s2 * s2);
    if constexpr (UpdateHistory) {
      const B rsht = xsimd::fma(s1, delx, s2 * dely) * rsqinv;
      s1 = xsimd::fnma(rsht, delx, s1);
      s2 = xsimd::fnma(rsht, dely, s2);
    }
    const B trial1 = s1, trial2 = s2;
    const B damp_t = meff * gammat;
    B fs1 = -xsimd::fma(kt, s1, damp_t * vtr1);
    B fs2 = -xsimd::fma(kt, s2, damp_t * vtr2);
    const B fs_sq = xsimd::fma(fs1, fs1, fs2 * fs2);
    const B fn = xmu * xsimd::abs(ccel * r);
    const auto sliding = touch && (fs_sq > fn * fn);
    // Coulomb cap: scale to mu |F_n| and reset the history (SPEC.md section 1); a zero
    // history leaves a zero tangential force, as in LAMMPS.
    const B ratio = fn / xsimd::sqrt(xsimd::select(sliding, fs_sq, one));
    const B c1 = damp_t * vtr1 * inv_kt, c2 = damp_t * vtr2 * inv_kt;
    const auto reset = sliding && (shrmag2 != zero);
    s1 = xsimd::select(reset, xsimd::fms(ratio, s1 + c1, c1), s1);
    s2 = xsimd::select(reset, xsimd::fms(ratio, s2 + c2, c2), s2);
    fs1 = xsimd::select(sliding, xsimd::select(reset, fs1 * ratio, zero), fs1);
    fs2 = xsimd::select(sliding, xsimd::select(reset, fs2 * ratio, zero), fs2);

    const B fx = xsimd::fma(delx, ccel, fs1);
    const B fy = xsimd::fma(dely, ccel, fs2);
    const B tor3 = rinv * xsimd::fms(delx, fs2, dely * fs1);
    xsimd::select(touch, s1, zero).store_aligned(pairs.history_x + c);
    xsimd::select(touch, s2, zero).store_aligned(pairs.history_y + c);
    xsimd::select(touch, fx, zero).store_aligned(pairs.force_x + c);
    xsimd::select(touch, fy, zero).store_aligned(pairs.force_y + c);
    xsimd::select(touch, tor3, zero).store_aligned(pairs.torque_unit + c);

    if constexpr (Record) {
      LaneValues<W> v;
      delx.store_aligned(v.dx);
      dely.store_aligned(v.dy);
      r.store_aligned(v.r);
      (radsum - r).store_aligned(v.overlap);
      (delx * ccel).store_aligned(v.fnx);
      (dely * ccel).store_aligned(v.fny);
      fs1.store_aligned(v.ftx);
      fs2.store_aligned(v.fty);
      (vnnr * rinv).store_aligned(v.vn);
      vtr1.store_aligned(v.vtx);
      vtr2.store_aligned(v.vty);
      meff.store_aligned(v.meff);
      hx_old.store_aligned(v.xi_old_x);
      hy_old.store_aligned(v.xi_old_y);
      trial1.store_aligned(v.xi_trial_x);
      trial2.store_aligned(v.xi_trial_y);
      s1.store_aligned(v.xi_x);
      s2.store_aligned(v.xi_y);
      (-radi * tor3).store_aligned(v.torque_i);
      (-radj * tor3).store_aligned(v.torque_j);
      xsimd::select(touch, one, zero).store_aligned(v.touch);
      xsimd::select(sliding, one, zero).store_aligned(v.sliding);
      record_lanes(pairs, c, valid, v, law, samples);
    }
  }
}

}  // namespace dstmd
