// The per-particle pass of a step over one chunk [begin, end): optionally the reduction of
// the pair records with viscous drag and the closing half kick of the previous step, then
// optionally the opening half kick + drift + skin measurement + kinematic rows of the next
// (ARCHITECTURE.md, "One time step"). Compiled once per instruction set like the contact
// kernels (particle_pass_{baseline,avx2,avx512}.cpp): the loops vectorise with the wider
// registers, and with -ffp-contract=off every ISA computes bitwise the same numbers.
#pragma once

#include <cstddef>

#include <dstmd/kernels/particle/kinematic_rows.hpp>
#include <dstmd/kernels/particle/pair_force_reduction.hpp>
#include <dstmd/kernels/particle/velocity_verlet.hpp>

namespace dstmd {

struct ParticlePassArgs {
  // Reduction (when `reduce`): records -> f, then f -= drag v, then the closing kick.
  bool reduce = false;
  bool kick_after_reduce = false;
  PairRecordView records{};
  const double* radius = nullptr;
  double drag = 0.0;
  // Opening half kick + drift (when `open`), skin measurements against the Verlet list's
  // build and the near list's prune (either may be without positions), and the kinematic
  // rows.
  bool open = false;
  double dt = 0.0;
  const double* half_dt_over_mass = nullptr;
  const double* half_dt_over_inertia = nullptr;
  double *fx = nullptr, *fy = nullptr, *torque = nullptr;
  double *vx = nullptr, *vy = nullptr, *omega = nullptr, *x = nullptr, *y = nullptr;
  DisplacementReference list_reference{}, near_reference{};
  double* rows = nullptr;
};

namespace detail {
/// The closing half kick, the next step's opening half kick, the drift, the skin
/// measurements and the rows in one loop, for a streamed step's pass (reduce, kick after
/// it, open, with a Verlet-list reference and rows): each particle gets the operations of
/// half_kick, kick_drift and pack_kinematic_rows in their order, so the numbers are
/// bitwise theirs, with one pass over the arrays instead of four. The remainder of a range that is not a multiple of 8 goes
/// through those functions.
template <bool Near>
inline void close_open_drift_rows(const ParticlePassArgs& a, std::size_t begin, std::size_t end,
                                  SkinMaxima& maxima) {
  constexpr std::size_t L = 8;
  LaneMaxima<L> lanes_list, lanes_near;
  const double *hm = a.half_dt_over_mass, *hi = a.half_dt_over_inertia;
  const double *fx = a.fx, *fy = a.fy, *torque = a.torque;
  double *vx = a.vx, *vy = a.vy, *omega = a.omega, *x = a.x, *y = a.y, *rows = a.rows;
  const double dt = a.dt;
  const DisplacementReference &list = a.list_reference, &near = a.near_reference;
  std::size_t k0 = begin;
  for (; k0 + L <= end; k0 += L) {
#pragma omp simd
    for (std::size_t l = 0; l < L; ++l) {
      const std::size_t k = k0 + l;
      double u = vx[k] + hm[k] * fx[k];  // closing half kick
      double w = vy[k] + hm[k] * fy[k];
      double o = omega[k] + hi[k] * torque[k];
      u += hm[k] * fx[k];  // opening half kick of the next step
      w += hm[k] * fy[k];
      o += hi[k] * torque[k];
      vx[k] = u;
      vy[k] = w;
      omega[k] = o;
      const double xn = x[k] + dt * u, yn = y[k] + dt * w;
      x[k] = xn;
      y[k] = yn;
      lanes_list.add(l, non_affine_displacement_sq(xn, yn, list, k));
      if constexpr (Near)
        lanes_near.add(l, near.weight[k] * non_affine_displacement_sq(xn, yn, near, k));
      double* r = rows + kKinematicRow * k;
      r[0] = xn;
      r[1] = yn;
      r[2] = u;
      r[3] = w;
    }
  }
  lanes_list.merge_into(maxima.list);
  if constexpr (Near) lanes_near.merge_into(maxima.near);
  if (k0 < end) {
    half_kick(k0, end, hm, hi, fx, fy, torque, vx, vy, omega);
    kick_drift(k0, end, dt, hm, hi, fx, fy, torque, vx, vy, omega, x, y, list, near, maxima);
    pack_kinematic_rows(k0, end, x, y, vx, vy, rows);
  }
}
}  // namespace detail

inline void particle_pass(const ParticlePassArgs& a, std::size_t begin, std::size_t end,
                          SkinMaxima& maxima) {
  const bool fused = a.reduce && a.kick_after_reduce && a.open && a.list_reference.x0 && a.rows;
  if (a.reduce) {
    reduce_pair_forces(a.records, a.radius, a.fx, a.fy, a.torque, begin, end);
    if (a.drag != 0.0) {
      // LAMMPS fix viscous (post_force): f -= gamma v with the half-step velocity.
      for (std::size_t k = begin; k < end; ++k) {
        a.fx[k] -= a.drag * a.vx[k];
        a.fy[k] -= a.drag * a.vy[k];
      }
    }
    if (fused) {
      if (a.near_reference.x0)
        detail::close_open_drift_rows<true>(a, begin, end, maxima);
      else
        detail::close_open_drift_rows<false>(a, begin, end, maxima);
      return;
    }
    if (a.kick_after_reduce)
      half_kick(begin, end, a.half_dt_over_mass, a.half_dt_over_inertia, a.fx, a.fy, a.torque,
                a.vx, a.vy, a.omega);
  }
  if (a.open) {
    kick_drift(begin, end, a.dt, a.half_dt_over_mass, a.half_dt_over_inertia, a.fx, a.fy,
               a.torque, a.vx, a.vy, a.omega, a.x, a.y, a.list_reference, a.near_reference,
               maxima);
    pack_kinematic_rows(begin, end, a.x, a.y, a.vx, a.vy, a.rows);
  }
}

using ParticlePassFn = void (*)(const ParticlePassArgs&, std::size_t, std::size_t, SkinMaxima&);

void particle_pass_baseline(const ParticlePassArgs&, std::size_t, std::size_t, SkinMaxima&);
void particle_pass_avx2(const ParticlePassArgs&, std::size_t, std::size_t, SkinMaxima&);
void particle_pass_avx512(const ParticlePassArgs&, std::size_t, std::size_t, SkinMaxima&);

}  // namespace dstmd
