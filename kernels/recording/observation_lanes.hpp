// The vector kernels' half of Recording::observations (contact_observables.hpp): the
// contact sums of a chunk accumulated lane by lane in registers, and the power records of
// the touching lanes appended in pair order.
#pragma once

#include <cstddef>
#include <cstdint>

#include <xsimd/xsimd.hpp>

#include <dstmd/kernels/recording/contact_observables.hpp>

namespace dstmd {

/// Per-lane partial sums of ContactSums over the batches of one kernel call. Lane l sums
/// the pairs at positions l mod W in order; finish() adds the lanes in lane order, so the
/// result depends on the pairs and the width only (not on threads or timing).
template <class A>
struct ObservationLanes {
  using B = xsimd::batch<double, A>;
  using M = xsimd::batch_bool<double, A>;
  static constexpr std::size_t W = B::size;
  B sn_xx = B(0.0), sn_xy = B(0.0), sn_yx = B(0.0), sn_yy = B(0.0);
  B st_xx = B(0.0), st_xy = B(0.0), st_yx = B(0.0), st_yy = B(0.0);
  B injected = B(0.0), elastic_normal = B(0.0), elastic_tangential = B(0.0);
  B spring_change = B(0.0), discarded = B(0.0);

  static void add(B& sum, const M& lanes, const B& v) { sum += xsimd::select(lanes, v, B(0.0)); }

  /// Add every lane sum to s, lanes in order.
  void finish(ContactSums& s) const {
    auto lane_total = [](const B& v) {
      alignas(64) double t[W];
      v.store_aligned(t);
      double total = t[0];
      for (std::size_t l = 1; l < W; ++l) total += t[l];
      return total;
    };
    s.sn_xx += lane_total(sn_xx);
    s.sn_xy += lane_total(sn_xy);
    s.sn_yx += lane_total(sn_yx);
    s.sn_yy += lane_total(sn_yy);
    s.st_xx += lane_total(st_xx);
    s.st_xy += lane_total(st_xy);
    s.st_yx += lane_total(st_yx);
    s.st_yy += lane_total(st_yy);
    s.injected += lane_total(injected);
    s.elastic_normal += lane_total(elastic_normal);
    s.elastic_tangential += lane_total(elastic_tangential);
    s.spring_change += lane_total(spring_change);
    s.discarded += lane_total(discarded);
  }
};

/// The values of one batch's power records (PowerRecords' fields).
template <class A>
struct PowerLanes {
  using B = xsimd::batch<double, A>;
  B nx, ny, normal_damping, ftx, fty, damp_tx, damp_ty;
};

/// The kernel's local view of the PowerRecords it appends to: the array pointers and the
/// count in registers for the whole kernel call (through the PowerRecords they would be
/// reloaded after every store, which may alias them), written back by close().
struct PowerRecordCursor {
  std::int64_t* pair = nullptr;
  double* field[7] = {};  ///< nx, ny, normal_damping, ftx, fty, damp_tx, damp_ty
  std::size_t size = 0;
  PowerRecordCursor() = default;  ///< for kernels that do not observe (never written)
  explicit PowerRecordCursor(PowerRecords& r)
      : pair(r.pair.data()),
        field{r.nx.data(), r.ny.data(), r.normal_damping.data(), r.ftx.data(), r.fty.data(),
              r.damp_tx.data(), r.damp_ty.data()},
        size(r.size) {}
  void close(PowerRecords& r) const { r.size = size; }
};

/// Append the records of the lanes set in `touch` (pairs c + l) in lane order; the records
/// have room for W more past the cursor.
template <class A>
struct PowerRecordAppend {
  using B = xsimd::batch<double, A>;
  static constexpr std::size_t W = B::size;
  static void append(PowerRecordCursor& r, const xsimd::batch_bool<double, A>& touch,
                     std::size_t c, const PowerLanes<A>& v) {
    alignas(64) bool t[W];
    touch.store_aligned(t);
    alignas(64) double f[7][W];
    const B* fields[7] = {&v.nx, &v.ny, &v.normal_damping, &v.ftx, &v.fty, &v.damp_tx, &v.damp_ty};
    for (int q = 0; q < 7; ++q) fields[q]->store_aligned(f[q]);
    for (std::size_t l = 0; l < W; ++l) {
      if (!t[l]) continue;
      r.pair[r.size] = static_cast<std::int64_t>(c + l);
      for (int q = 0; q < 7; ++q) r.field[q][r.size] = f[q][l];
      ++r.size;
    }
  }
};

#if defined(__AVX512F__)
/// AVX-512: compress the touching lanes to the front of each register and store the whole
/// register (the lanes past the count are overwritten by the next append; the records
/// keep room for them). The register form of vcompresspd: the memory form is slow on Zen 4.
template <>
struct PowerRecordAppend<xsimd::avx512f> {
  using B = xsimd::batch<double, xsimd::avx512f>;
  static void append(PowerRecordCursor& r, const xsimd::batch_bool<double, xsimd::avx512f>& touch,
                     std::size_t c, const PowerLanes<xsimd::avx512f>& v) {
    const __mmask8 m = touch;
    const B* fields[7] = {&v.nx, &v.ny, &v.normal_damping, &v.ftx, &v.fty, &v.damp_tx, &v.damp_ty};
    for (int q = 0; q < 7; ++q)
      _mm512_storeu_pd(r.field[q] + r.size, _mm512_maskz_compress_pd(m, *fields[q]));
    const __m512i pairs = _mm512_add_epi64(_mm512_set1_epi64(static_cast<long long>(c)),
                                           _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 6, 7));
    _mm512_storeu_si512(r.pair + r.size, _mm512_maskz_compress_epi64(m, pairs));
    r.size += static_cast<std::size_t>(__builtin_popcount(m));
  }
};
#endif

}  // namespace dstmd
