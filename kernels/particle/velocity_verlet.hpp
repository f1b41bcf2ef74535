// Velocity-Verlet pieces of LAMMPS fix nve/sphere (SPEC.md section 2), over [begin, end).
#pragma once

#include <cmath>
#include <cstddef>

#include <dstmd/core/displacement.hpp>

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

namespace detail {
/// Per-lane top two of the squared displacements against one reference, branch-free
/// (max/min) so that the loop vectorises. The max/min selections drop NaNs, so each lane
/// also sums its displacements: the sum is NaN if any was (it is used for nothing else).
template <std::size_t L>
struct LaneMaxima {
  double first[L] = {}, second[L] = {}, nan_guard[L] = {};
  void add(std::size_t l, double u2) {
    const double hi = first[l] > u2 ? first[l] : u2;
    const double lo = first[l] > u2 ? u2 : first[l];
    second[l] = second[l] > lo ? second[l] : lo;
    first[l] = hi;
    nan_guard[l] += u2;
  }
  void merge_into(DisplacementMaxima& m) const {
    for (std::size_t l = 0; l < L; ++l) {
      m.add(first[l]);
      m.add(second[l]);
      if (nan_guard[l] != nan_guard[l]) m.add(nan_guard[l]);
    }
  }
};

/// Drift x += dt v over [begin, end) with the displacement against `list` and, if
/// `Near`, against `near` too (which then has weights).
template <bool Near>
void drift_measured(std::size_t begin, std::size_t end, double dt, const double* vx,
                    const double* vy, double* x, double* y, const DisplacementReference& list,
                    const DisplacementReference& near, SkinMaxima& maxima) {
  constexpr std::size_t L = 8;
  LaneMaxima<L> lanes_list, lanes_near;
  std::size_t a = begin;
  for (; a + L <= end; a += L) {
#pragma omp simd
    for (std::size_t l = 0; l < L; ++l) {
      const std::size_t k = a + l;
      x[k] += dt * vx[k];
      y[k] += dt * vy[k];
      lanes_list.add(l, non_affine_displacement_sq(x[k], y[k], list, k));
      if constexpr (Near)
        lanes_near.add(l, near.weight[k] * non_affine_displacement_sq(x[k], y[k], near, k));
    }
  }
  for (; a < end; ++a) {
    x[a] += dt * vx[a];
    y[a] += dt * vy[a];
    maxima.list.add(non_affine_displacement_sq(x[a], y[a], list, a));
    if constexpr (Near)
      maxima.near.add(near.weight[a] * non_affine_displacement_sq(x[a], y[a], near, a));
  }
  lanes_list.merge_into(maxima.list);
  if constexpr (Near) lanes_near.merge_into(maxima.near);
}
}  // namespace detail

/// First half of a velocity-Verlet step fused in one pass: half kick, drift, and the
/// non-affine displacements u = (x - x0 - gamma y0, y - y0) against the Verlet list's build
/// (`list`) and the near list's prune (`near`), each skipped without reference positions
/// (the near one is only measured with the list's).
inline void kick_drift(std::size_t begin, std::size_t end, double dt,
                       const double* half_dt_over_mass, const double* half_dt_over_inertia,
                       const double* fx, const double* fy, const double* torque, double* vx,
                       double* vy, double* omega, double* x, double* y,
                       const DisplacementReference& list, const DisplacementReference& near,
                       SkinMaxima& maxima) {
  half_kick(begin, end, half_dt_over_mass, half_dt_over_inertia, fx, fy, torque, vx, vy, omega);
  if (!list.x0) {
    drift(begin, end, dt, vx, vy, x, y);
  } else if (near.x0) {
    detail::drift_measured<true>(begin, end, dt, vx, vy, x, y, list, near, maxima);
  } else {
    detail::drift_measured<false>(begin, end, dt, vx, vy, x, y, list, near, maxima);
  }
}

}  // namespace dstmd
