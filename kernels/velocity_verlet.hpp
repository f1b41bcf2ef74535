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
inline void drift(std::size_t begin, std::size_t end, double dt, const double* vx,
                  const double* vy, double* x, double* y) {
#pragma omp simd
  for (std::size_t a = begin; a < end; ++a) {
    x[a] += dt * vx[a];
    y[a] += dt * vy[a];
  }
}

}  // namespace dstmd
