// Vectorised contact kernel (xsimd): the same contact law as contact_kernel_scalar.hpp,
// W pairs at a time, for one instruction set A (instantiated once per architecture in its
// own translation unit, see kernels/dispatch.hpp).
//
// Differences to the scalar reference, all at the level of rounding: one reciprocal square
// root per pair (rinv = 1/sqrt(r^2), r = r^2 rinv, 1/r^2 = rinv^2; on AVX-512 an estimate
// refined by Newton steps), fused multiply-adds where xsimd provides them (AVX2; xsimd 8.1
// has none for AVX-512, whose build multiplies and adds), the Coulomb test on squared
// magnitudes with one reciprocal square root for the cap ratio (computed only if a lane
// slides), 1/kt and m_eff precomputed. Tests compare it with the reference in ulps of the
// force scale.
//
// Positions and velocities come from the kinematic rows when the caller has them
// (kinematic_rows.hpp), else they are gathered by index; omega is always gathered.
#pragma once

#include <cstddef>
#include <cstdint>

#include <xsimd/xsimd.hpp>

#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>
#include <dstmd/kernels/recording/kernel_recording.hpp>
#include <dstmd/kernels/particle/kinematic_rows.hpp>
#include <dstmd/kernels/recording/observation_lanes.hpp>

namespace dstmd {

/// Gather of W doubles by W int32 particle indices. The generic version goes through
/// scalar loads; AVX2 and AVX-512 use the hardware gathers with 32-bit indices (no index
/// widening). The specialisations exist only in translation units compiled for them.
template <class A>
struct IndexGather {
  using B = xsimd::batch<double, A>;
  static constexpr std::size_t W = B::size;
  alignas(64) std::int32_t idx[W];
  void load(const std::int32_t* p, std::size_t valid) {
    for (std::size_t l = 0; l < W; ++l) idx[l] = l < valid ? p[l] : 0;
  }
  B gather(const double* base) const {
    alignas(64) double v[W];
    for (std::size_t l = 0; l < W; ++l) v[l] = base[idx[l]];
    return B::load_aligned(v);
  }
};

#if defined(__AVX512F__)
template <>
struct IndexGather<xsimd::avx512f> {
  __m256i idx;
  void load(const std::int32_t* p, std::size_t valid) {
    if (valid == 8) {
      idx = _mm256_load_si256(reinterpret_cast<const __m256i*>(p));
    } else {
      alignas(32) std::int32_t t[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      for (std::size_t l = 0; l < valid; ++l) t[l] = p[l];
      idx = _mm256_load_si256(reinterpret_cast<const __m256i*>(t));
    }
  }
  xsimd::batch<double, xsimd::avx512f> gather(const double* base) const {
    return _mm512_i32gather_pd(idx, base, 8);
  }
};
#endif

#if defined(__AVX2__)
template <>
struct IndexGather<xsimd::fma3<xsimd::avx2>> {
  __m128i idx;
  void load(const std::int32_t* p, std::size_t valid) {
    if (valid == 4) {
      idx = _mm_load_si128(reinterpret_cast<const __m128i*>(p));
    } else {
      alignas(16) std::int32_t t[4] = {0, 0, 0, 0};
      for (std::size_t l = 0; l < valid; ++l) t[l] = p[l];
      idx = _mm_load_si128(reinterpret_cast<const __m128i*>(t));
    }
  }
  xsimd::batch<double, xsimd::fma3<xsimd::avx2>> gather(const double* base) const {
    return _mm256_i32gather_pd(base, idx, 8);
  }
};
#endif

/// The image shift of W pairs: x, y and vx offsets of j's image from the 15-entry table.
template <class A>
struct ShiftLookup {
  using B = xsimd::batch<double, A>;
  static constexpr std::size_t W = B::size;
  IndexGather<A> index;
  void load(const std::uint8_t* k, std::size_t valid) {
    alignas(64) std::int32_t kk[W];
    for (std::size_t l = 0; l < W; ++l) kk[l] = l < valid ? k[l] : 0;
    index.load(kk, W);
  }
  B x(const ShiftTable& t) const { return index.gather(t.x); }
  B y(const ShiftTable& t) const { return index.gather(t.y); }
  B vx(const ShiftTable& t) const { return index.gather(t.vx); }
};

#if defined(__AVX512F__)
/// AVX-512: the table's 16 doubles fit in two registers, so one two-source permute per
/// field replaces a gather.
template <>
struct ShiftLookup<xsimd::avx512f> {
  using B = xsimd::batch<double, xsimd::avx512f>;
  __m512i index;
  void load(const std::uint8_t* k, std::size_t valid) {
    if (valid == 8) {
      index = _mm512_cvtepu8_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(k)));
    } else {
      alignas(16) std::uint8_t t[16] = {};
      for (std::size_t l = 0; l < valid; ++l) t[l] = k[l];
      index = _mm512_cvtepu8_epi64(_mm_load_si128(reinterpret_cast<const __m128i*>(t)));
    }
  }
  static B lookup(const double* table, __m512i idx) {
    return _mm512_permutex2var_pd(_mm512_load_pd(table), idx, _mm512_load_pd(table + 8));
  }
  B x(const ShiftTable& t) const { return lookup(t.x, index); }
  B y(const ShiftTable& t) const { return lookup(t.y, index); }
  B vx(const ShiftTable& t) const { return lookup(t.vx, index); }
};
#endif

/// Whether the kernel for A loads the kinematic rows (when given) instead of gathering.
/// Rows pay where they beat the hardware gathers (AVX-512; AVX2 breaks even); SSE2 would
/// transpose them from scalar loads, which stall on store forwarding, so it keeps
/// gathering and has no load_rows.
template <class A>
inline constexpr bool kLoadsRows = false;

/// x, y, vx, vy of W particles. load_rows fills them for the particles idx[0..valid)
/// (missing lanes read particle 0) from the kinematic rows; it exists only for the
/// architectures with kLoadsRows (defined below).
template <class A>
struct Kinematics {
  using B = xsimd::batch<double, A>;
  B x, y, vx, vy;
  void load_rows(const double* rows, const std::int32_t* idx, std::size_t valid);
};

#if defined(__AVX512F__)
template <>
inline constexpr bool kLoadsRows<xsimd::avx512f> = true;

/// AVX-512: rows l and l + 4 share a register, then a 4 x 4 transpose within 128-bit lanes
/// and one two-source permute per field (12 shuffles for 8 particles, 4 fields).
template <>
inline void Kinematics<xsimd::avx512f>::load_rows(const double* rows, const std::int32_t* idx,
                                                  std::size_t valid) {
  auto row = [&](std::size_t l) {
    return _mm256_load_pd(rows + kKinematicRow * static_cast<std::size_t>(l < valid ? idx[l] : 0));
  };
  const __m512d a0 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(0)), row(4), 1);
  const __m512d a1 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(1)), row(5), 1);
  const __m512d a2 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(2)), row(6), 1);
  const __m512d a3 = _mm512_insertf64x4(_mm512_castpd256_pd512(row(3)), row(7), 1);
  // b0 = x0 x1 vx0 vx1 | x4 x5 vx4 vx5, b1 the same for y, b2 and b3 for rows 2,3,6,7.
  const __m512d b0 = _mm512_unpacklo_pd(a0, a1), b1 = _mm512_unpackhi_pd(a0, a1);
  const __m512d b2 = _mm512_unpacklo_pd(a2, a3), b3 = _mm512_unpackhi_pd(a2, a3);
  const __m512i first = _mm512_setr_epi64(0, 1, 8, 9, 4, 5, 12, 13);
  const __m512i second = _mm512_setr_epi64(2, 3, 10, 11, 6, 7, 14, 15);
  x = _mm512_permutex2var_pd(b0, first, b2);
  vx = _mm512_permutex2var_pd(b0, second, b2);
  y = _mm512_permutex2var_pd(b1, first, b3);
  vy = _mm512_permutex2var_pd(b1, second, b3);
}
#endif

#if defined(__AVX2__)
template <>
inline constexpr bool kLoadsRows<xsimd::fma3<xsimd::avx2>> = true;

/// AVX2: a 4 x 4 transpose (8 shuffles for 4 particles, 4 fields).
template <>
inline void Kinematics<xsimd::fma3<xsimd::avx2>>::load_rows(const double* rows,
                                                            const std::int32_t* idx,
                                                            std::size_t valid) {
  auto row = [&](std::size_t l) {
    return _mm256_load_pd(rows + kKinematicRow * static_cast<std::size_t>(l < valid ? idx[l] : 0));
  };
  const __m256d r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  const __m256d b0 = _mm256_unpacklo_pd(r0, r1), b1 = _mm256_unpackhi_pd(r0, r1);
  const __m256d b2 = _mm256_unpacklo_pd(r2, r3), b3 = _mm256_unpackhi_pd(r2, r3);
  x = _mm256_permute2f128_pd(b0, b2, 0x20);
  vx = _mm256_permute2f128_pd(b0, b2, 0x31);
  y = _mm256_permute2f128_pd(b1, b3, 0x20);
  vy = _mm256_permute2f128_pd(b1, b3, 0x31);
}
#endif

/// 1/sqrt(x) for x > 0. Generic: a square root and a division (each correctly rounded).
template <class A>
inline xsimd::batch<double, A> reciprocal_sqrt(const xsimd::batch<double, A>& x) {
  return xsimd::batch<double, A>(1.0) / xsimd::sqrt(x);
}

#if defined(__AVX512F__)
/// AVX-512: the 14-bit estimate refined by two Newton steps, y <- y (3 - x y^2) / 2: the
/// relative error falls from 2^-14 to below 2^-53 before rounding (a few ulp in all),
/// at a fraction of the cost of vsqrtpd + vdivpd.
template <>
inline xsimd::batch<double, xsimd::avx512f> reciprocal_sqrt<xsimd::avx512f>(
    const xsimd::batch<double, xsimd::avx512f>& x) {
  using B = xsimd::batch<double, xsimd::avx512f>;
  const B half(0.5), three(3.0);
  B y = _mm512_rsqrt14_pd(x);
  y = half * y * xsimd::fnma(x * y, y, three);
  y = half * y * xsimd::fnma(x * y, y, three);
  return y;
}
#endif

/// Store the first `valid` lanes: a full aligned store, or lane by lane for the last,
/// partial batch so that pairs at and after `end` are never written.
template <class B>
inline void store_lanes(const B& v, double* out, std::size_t valid) {
  if (valid == B::size) {
    v.store_aligned(out);
  } else {
    alignas(64) double t[B::size];
    v.store_aligned(t);
    for (std::size_t l = 0; l < valid; ++l) out[l] = t[l];
  }
}

template <class A, bool UpdateHistory, Recording R>
void contact_forces_simd(const ParticleView& p, const PairView& pairs, std::size_t begin,
                         std::size_t end, const ShiftTable& shifts, const ContactLaw& law,
                         double dt, KernelRecording* recording) {
  using B = xsimd::batch<double, A>;
  constexpr std::size_t W = B::size;
  constexpr bool Record = R == Recording::samples;
  constexpr bool Observe = R == Recording::observations;
  const B kn(law.kn), kt(law.kt), inv_kt(1.0 / law.kt), gamman(law.gamma_n);
  const B gammat(law.effective_gamma_t()), xmu(law.mu), vdt(dt), zero(0.0), one(1.0);
  const B half_kn(0.5 * law.kn), half_kt(0.5 * law.kt);
  const bool weighted = law.mass_weighted_damping;
  ContactSampleBuffer* samples = Record ? recording->samples : nullptr;
  ObservationLanes<A> observed;
  PowerRecordCursor power_records =
      Observe ? PowerRecordCursor(*recording->observations.records) : PowerRecordCursor{};
  const std::size_t first_record = power_records.size;

  // begin is a multiple of W (callers split work in chunks of 512 pairs); the last batch
  // is masked: its lanes past `end` compute on index 0 and are never stored.
  alignas(64) double lane_index[W];
  for (std::size_t l = 0; l < W; ++l) lane_index[l] = static_cast<double>(l);
  const B lanes = B::load_aligned(lane_index);
  for (std::size_t c = begin; c < end; c += W) {
    const std::size_t valid = end - c < W ? end - c : W;
    IndexGather<A> bi, bj;
    ShiftLookup<A> bk;
    bi.load(pairs.i + c, valid);
    bj.load(pairs.j + c, valid);
    bk.load(pairs.shift + c, valid);
    Kinematics<A> ki, kj;
    bool from_rows = false;
    if constexpr (kLoadsRows<A>) {
      if (p.rows) {
        ki.load_rows(p.rows, pairs.i + c, valid);
        kj.load_rows(p.rows, pairs.j + c, valid);
        from_rows = true;
      }
    }
    if (!from_rows) {
      ki = {bi.gather(p.x), bi.gather(p.y), bi.gather(p.vx), bi.gather(p.vy)};
      kj = {bj.gather(p.x), bj.gather(p.y), bj.gather(p.vx), bj.gather(p.vy)};
    }
    const B xi = ki.x, yi = ki.y, xj = kj.x, yj = kj.y;
    const B sx = bk.x(shifts), sy = bk.y(shifts);
    const B delx = xi - (xj + sx);
    const B dely = yi - (yj + sy);
    const B rsq = delx * delx + dely * dely;
    const B radi = B::load_aligned(pairs.radius_i + c), radj = B::load_aligned(pairs.radius_j + c);
    const B radsum = radi + radj;
    auto touch = rsq < radsum * radsum;
    if (valid < W) touch = touch && (lanes < B(static_cast<double>(valid)));
    const B hx_old = B::load_aligned(pairs.history_x + c);
    const B hy_old = B::load_aligned(pairs.history_y + c);
    if (xsimd::none(touch)) {
      if constexpr (Observe) {
        // Pairs that separated: the history they carried is discarded (zero for the others).
        const auto in_range = lanes < B(static_cast<double>(valid));
        ObservationLanes<A>::add(observed.discarded, in_range,
                                 half_kt * xsimd::fma(hx_old, hx_old, hy_old * hy_old));
      }
      if constexpr (Record) {
        LaneValues<W> v{};
        hx_old.store_aligned(v.xi_old_x);
        hy_old.store_aligned(v.xi_old_y);
        record_lanes(pairs, c, valid, v, law, samples);
      }
      for (double* out : {pairs.history_x, pairs.history_y, pairs.force_x, pairs.force_y,
                          pairs.torque_unit})
        store_lanes(zero, out + c, valid);
      continue;
    }
    // Non-touching lanes compute with a harmless r^2 = 1 and are zeroed at the end.
    const B rsq_safe = xsimd::select(touch, rsq, one);
    const B rinv = reciprocal_sqrt<A>(rsq_safe);
    const B r = rsq_safe * rinv;
    const B rsqinv = rinv * rinv;

    const B svx = bk.vx(shifts);
    const B vr1 = ki.vx - (kj.vx + svx);
    const B vr2 = ki.vy - kj.vy;
    const B vnnr = xsimd::fma(vr1, delx, vr2 * dely);
    const B vn_scaled = vnnr * rsqinv;
    const B vt1 = xsimd::fnma(delx, vn_scaled, vr1);  // vr1 - delx vnnr / r^2
    const B vt2 = xsimd::fnma(dely, vn_scaled, vr2);
    const B wr3 = xsimd::fma(radi, bi.gather(p.omega), radj * bj.gather(p.omega)) * rinv;

    const B meff = weighted ? B::load_aligned(pairs.effective_mass + c) : one;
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
    if (xsimd::any(sliding)) {
      // Coulomb cap: scale to mu |F_n| and reset the history (SPEC.md section 1); a zero
      // history leaves a zero tangential force, as in LAMMPS.
      const B ratio = fn * reciprocal_sqrt<A>(xsimd::select(sliding, fs_sq, one));
      const B c1 = damp_t * vtr1 * inv_kt, c2 = damp_t * vtr2 * inv_kt;
      const auto reset = sliding && (shrmag2 != zero);
      s1 = xsimd::select(reset, xsimd::fms(ratio, s1 + c1, c1), s1);
      s2 = xsimd::select(reset, xsimd::fms(ratio, s2 + c2, c2), s2);
      fs1 = xsimd::select(sliding, xsimd::select(reset, fs1 * ratio, zero), fs1);
      fs2 = xsimd::select(sliding, xsimd::select(reset, fs2 * ratio, zero), fs2);
    }

    const B fx = xsimd::fma(delx, ccel, fs1);
    const B fy = xsimd::fma(dely, ccel, fs2);
    const B tor3 = rinv * xsimd::fms(delx, fs2, dely * fs1);
    store_lanes(xsimd::select(touch, s1, zero), pairs.history_x + c, valid);
    store_lanes(xsimd::select(touch, s2, zero), pairs.history_y + c, valid);
    store_lanes(xsimd::select(touch, fx, zero), pairs.force_x + c, valid);
    store_lanes(xsimd::select(touch, fy, zero), pairs.force_y + c, valid);
    store_lanes(xsimd::select(touch, tor3, zero), pairs.torque_unit + c, valid);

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
    if constexpr (Observe) {
      using Obs = ObservationLanes<A>;
      const B fnx = delx * ccel, fny = dely * ccel;
      Obs::add(observed.sn_xx, touch, delx * fnx);
      Obs::add(observed.sn_xy, touch, delx * fny);
      Obs::add(observed.sn_yx, touch, dely * fnx);
      Obs::add(observed.sn_yy, touch, dely * fny);
      Obs::add(observed.st_xx, touch, delx * fs1);
      Obs::add(observed.st_xy, touch, delx * fs2);
      Obs::add(observed.st_yx, touch, dely * fs1);
      Obs::add(observed.st_yy, touch, dely * fs2);
      Obs::add(observed.injected, touch, svx * (fnx + fs1));
      const B overlap = radsum - r;
      Obs::add(observed.elastic_normal, touch, half_kn * overlap * overlap);
      const B xi2 = xsimd::fma(s1, s1, s2 * s2);
      const B xi2_old = xsimd::fma(hx_old, hx_old, hy_old * hy_old);
      Obs::add(observed.elastic_tangential, touch, half_kt * xi2);
      Obs::add(observed.spring_change, touch, half_kt * (xi2 - xi2_old));
      auto separated = !touch;
      if (valid < W) separated = separated && (lanes < B(static_cast<double>(valid)));
      Obs::add(observed.discarded, separated, half_kt * xi2_old);
      const PowerLanes<A> power{delx * rinv,    dely * rinv, meff * gamman * (vnnr * rinv),
                                fs1,            fs2,         -(damp_t * vtr1),
                                -(damp_t * vtr2)};
      PowerRecordAppend<A>::append(power_records, touch, c, power);
    }
  }
  if constexpr (Observe) {
    observed.finish(*recording->observations.sums);
    recording->observations.sums->contacts +=
        static_cast<std::int64_t>(power_records.size - first_record);
    power_records.close(*recording->observations.records);
  }
}

}  // namespace dstmd
