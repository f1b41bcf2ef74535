// Velocity-Verlet pieces of LAMMPS fix nve/sphere (SPEC.md section 2), over [begin, end).
#pragma once

#include <cstddef>

namespace dstmd {

/// v += (dt/2m) f, omega += (dt/2I) torque. Factors precomputed in LAMMPS's order.
inline void half_kick(std::size_t begin, std::size_t end, const double* half_dt_over_mass,
                      const double* half_dt_over_inertia, const double* fx, const double* fy,
                      const double* torque, double* vx, double* vy, double* omega) {
#pragma omp simd
  for (std::size_t a = begin; a < end; ++a) {
    vx[a] += half_dt_over_mass[a] * fx[a];
    vy[a] += half_dt_over_mass[a] * fy[a];
    omega[a] += half_dt_over_inertia[a] * torque[a];
  }
}

/// x += dt v (no SLLOD term: the shear enters only through the boundary).
inline void drift(std::size_t begin, std::size_t end, double dt, const double* vx, const double* vy,
                  double* x, double* y) {
#pragma omp simd
  for (std::size_t a = begin; a < end; ++a) {
    x[a] += dt * vx[a];
    y[a] += dt * vy[a];
  }
}

/// The two largest squared non-affine displacements since the last list build (the skin
/// criterion of NeighbourSearch needs the two particles that moved most).
struct DisplacementMaxima {
  double first = 0.0, second = 0.0;
  /// NaN-sticky: a NaN displacement (a blown-up integration) must reach the skin check,
  /// which then reports it (NumericalInstability); comparisons alone would drop it.
  void add(double u2) {
    if (first != first) return;
    if (u2 != u2) {
      first = second = u2;
      return;
    }
    if (u2 > second) {
      if (u2 > first) {
        second = first;
        first = u2;
      } else {
        second = u2;
      }
    }
  }
  void merge(const DisplacementMaxima& o) {
    add(o.first);
    add(o.second);
  }
};

/// First half of a velocity-Verlet step fused in one pass: half kick, drift, and the
/// non-affine displacement since the list build, u = (x - x0 - gamma y0, y - y0), with gamma
/// the strain accumulated since the build. x0 may be null (no list yet): no measurement.
inline void kick_drift(std::size_t begin, std::size_t end, double dt,
                       const double* half_dt_over_mass, const double* half_dt_over_inertia,
                       const double* fx, const double* fy, const double* torque, double* vx,
                       double* vy, double* omega, double* x, double* y, const double* x0,
                       const double* y0, double gamma, DisplacementMaxima& maxima) {
  half_kick(begin, end, half_dt_over_mass, half_dt_over_inertia, fx, fy, torque, vx, vy, omega);
  if (!x0) {
    drift(begin, end, dt, vx, vy, x, y);
    return;
  }
  // Per-lane top two, branch-free (max/min), so the loop vectorises; merged at the end.
  // The max/min selections drop NaNs, so each lane also sums its displacements: the sum is
  // NaN if any was (it is used for nothing else).
  constexpr std::size_t L = 8;
  double first[L] = {0, 0, 0, 0, 0, 0, 0, 0}, second[L] = {0, 0, 0, 0, 0, 0, 0, 0};
  double nan_guard[L] = {0, 0, 0, 0, 0, 0, 0, 0};
  std::size_t a = begin;
  for (; a + L <= end; a += L) {
#pragma omp simd
    for (std::size_t l = 0; l < L; ++l) {
      const std::size_t k = a + l;
      x[k] += dt * vx[k];
      y[k] += dt * vy[k];
      const double ux = x[k] - x0[k] - gamma * y0[k];
      const double uy = y[k] - y0[k];
      const double u2 = ux * ux + uy * uy;
      const double hi = first[l] > u2 ? first[l] : u2;
      const double lo = first[l] > u2 ? u2 : first[l];
      second[l] = second[l] > lo ? second[l] : lo;
      first[l] = hi;
      nan_guard[l] += u2;
    }
  }
  for (; a < end; ++a) {
    x[a] += dt * vx[a];
    y[a] += dt * vy[a];
    const double ux = x[a] - x0[a] - gamma * y0[a];
    const double uy = y[a] - y0[a];
    maxima.add(ux * ux + uy * uy);
  }
  for (std::size_t l = 0; l < L; ++l) {
    maxima.add(first[l]);
    maxima.add(second[l]);
    if (nan_guard[l] != nan_guard[l]) maxima.add(nan_guard[l]);
  }
}

}  // namespace dstmd
