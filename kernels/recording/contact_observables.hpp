// What a kernel measures for the global observables (SPEC.md section 4) at a sampling
// step, written by the kernel itself: the contact sums of its chunk of pairs, and for each
// touching contact the few values the dissipation powers need later (they pair this
// step's forces with the full-step velocities, known only after the closing kick).
//
// This is the kernel-side half of GlobalObservablesHook (include/dstmd/analysis/observables.hpp, src/analysis/observables.cpp): instead of a
// 22-value ContactSample per contact replayed into the hook, the vector kernels add the
// sums in registers and append 8 values per contact (ARCHITECTURE.md, "Analysis hooks").
#pragma once

#include <cstddef>
#include <cstdint>

#include <dstmd/core/aligned_vector.hpp>
#include <dstmd/core/contact_sample.hpp>

namespace dstmd {

/// Sums over the touching contacts of a set of pairs (and over the pairs that separated),
/// before the stress's sign and 1/A. Aligned to a cache line: neighbouring chunks' sums
/// are written by different threads.
struct alignas(64) ContactSums {
  double sn_xx = 0, sn_xy = 0, sn_yx = 0, sn_yy = 0;  ///< sum r_a f^n_b
  double st_xx = 0, st_xy = 0, st_yx = 0, st_yy = 0;  ///< sum r_a f^t_b
  /// Boundary power sum_c ky_c rate Ly (f^n_x + f^t_x): the velocity of j's image is
  /// v_j + ky rate Ly, the force on it -f.
  double injected = 0;
  double elastic_normal = 0;      ///< sum kn overlap^2 / 2
  double elastic_tangential = 0;  ///< sum kt |xi|^2 / 2, the history after this evaluation
  double spring_change = 0;       ///< sum kt (|xi|^2 - |xi_old|^2) / 2
  double discarded = 0;           ///< sum kt |xi_old|^2 / 2 over pairs that separated
  std::int64_t contacts = 0;
  /// Add o's sums (the scalar and tensor sums, in a fixed order).
  void add(const ContactSums& o);
};

/// Per touching contact, in pair order (structure of arrays): the pair index, the unit
/// normal n = r_ij / r, the normal dashpot coefficient times v_n, the tangential force on i
/// and the tangential dashpot force on i, all of this evaluation (half-step velocities).
/// The arrays are kept at their capacity; `size` records are valid. Aligned to a cache
/// line: one PowerRecords per thread sit side by side, and a shared line would move
/// between the cores at every append.
struct alignas(64) PowerRecords {
  aligned_vector<std::int64_t> pair;
  aligned_vector<double> nx, ny, normal_damping, ftx, fty, damp_tx, damp_ty;
  std::size_t size = 0;
  /// Room for `more` records after the valid ones, plus one vector's worth (kPadElements)
  /// that a kernel may write past the last record with full-width stores. Keeps the
  /// records; grows with headroom.
  void reserve_more(std::size_t more);
  void clear() { size = 0; }
  std::size_t capacity() const { return pair.size(); }
};

/// Where a kernel chunk writes its observations: its sums (added to, so a caller may start
/// them at zero) and the records it appends.
struct ObservationTarget {
  ContactSums* sums = nullptr;
  PowerRecords* records = nullptr;
};

/// The scalar form of one contact's contribution, for the reference kernel and for
/// samples replayed into GlobalObservablesHook. image_vx: the vx shift of j's image, ky
/// rate Ly (ShiftTable::vx of the pair's shift). The caller has reserved a record.
inline void observe_contact(const ContactSample& s, double image_vx, ContactSums& a,
                            PowerRecords& rec) {
  a.sn_xx += s.dx * s.fnx;
  a.sn_xy += s.dx * s.fny;
  a.sn_yx += s.dy * s.fnx;
  a.sn_yy += s.dy * s.fny;
  a.st_xx += s.dx * s.ftx;
  a.st_xy += s.dx * s.fty;
  a.st_yx += s.dy * s.ftx;
  a.st_yy += s.dy * s.fty;
  a.injected += image_vx * (s.fnx + s.ftx);
  a.elastic_normal += 0.5 * s.kn * s.overlap * s.overlap;
  const double xi2 = s.xi_x * s.xi_x + s.xi_y * s.xi_y;
  const double xi2_old = s.xi_old_x * s.xi_old_x + s.xi_old_y * s.xi_old_y;
  a.elastic_tangential += 0.5 * s.kt * xi2;
  a.spring_change += 0.5 * s.kt * (xi2 - xi2_old);
  ++a.contacts;
  const double cn = s.damping_mass * s.gamma_n, ct = s.damping_mass * s.gamma_t;
  const std::size_t k = rec.size++;
  rec.pair[k] = static_cast<std::int64_t>(s.pair);
  rec.nx[k] = s.dx / s.r;
  rec.ny[k] = s.dy / s.r;
  rec.normal_damping[k] = cn * s.vn;
  rec.ftx[k] = s.ftx;
  rec.fty[k] = s.fty;
  rec.damp_tx[k] = -ct * s.vtx;
  rec.damp_ty[k] = -ct * s.vty;
}

/// A pair that separated: its history takes its spring energy with it.
inline void observe_separation(const SeparationSample& s, ContactSums& a) {
  a.discarded += 0.5 * s.kt * (s.xi_x * s.xi_x + s.xi_y * s.xi_y);
}

}  // namespace dstmd
