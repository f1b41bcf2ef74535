// The per-particle pass of a step over one chunk [begin, end): optionally the reduction of
// the pair records with viscous drag and the closing half kick of the previous step, then
// optionally the opening half kick + drift + skin measurement + kinematic rows of the next
// (ARCHITECTURE.md, "One time step"). Compiled once per instruction set like the contact
// kernels (particle_pass_{baseline,avx2,avx512}.cpp): the loops vectorise with the wider
// registers, and with -ffp-contract=off every ISA computes bitwise the same numbers.
#pragma once

#include <cstddef>

#include "contact_kernel_dispatch.hpp"
#include "kinematic_rows.hpp"
#include "pair_force_reduction.hpp"
#include "velocity_verlet.hpp"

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

inline void particle_pass(const ParticlePassArgs& a, std::size_t begin, std::size_t end,
                          SkinMaxima& maxima) {
  if (a.reduce) {
    reduce_pair_forces(a.records, a.radius, a.fx, a.fy, a.torque, begin, end);
    if (a.drag != 0.0) {
      // LAMMPS fix viscous (post_force): f -= gamma v with the half-step velocity.
      for (std::size_t k = begin; k < end; ++k) {
        a.fx[k] -= a.drag * a.vx[k];
        a.fy[k] -= a.drag * a.vy[k];
      }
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

/// The pass compiled for the ISA that `isa` resolves to (reference and SSE2: baseline).
ParticlePassFn select_particle_pass(KernelIsa isa);

}  // namespace dstmd
