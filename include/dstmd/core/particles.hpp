// Structure-of-arrays particle store (SPEC.md section 1).
//
// Owner: the Simulation. Kernels receive raw pointers into these arrays and may write
// only the arrays named in their contract (see ARCHITECTURE.md).
#pragma once

#include <cstddef>
#include <cstdint>

#include <dstmd/core/aligned_vector.hpp>

namespace dstmd {

/// Moment of inertia I = c m r^2. LAMMPS fix nve/sphere uses c = 0.4 (sphere) unless
/// given `disc`, then c = 0.5.
enum class InertiaShape { disc, sphere };
inline double inertia_factor(InertiaShape s) { return s == InertiaShape::disc ? 0.5 : 0.4; }

struct Particles {
  // Identity: ids are stable across re-sorting; the tangential history is keyed by them.
  aligned_vector<std::int64_t> id;
  aligned_vector<std::int32_t> type;
  // Shape and mass.
  aligned_vector<double> radius, mass;
  // Dynamical state, lab frame (velocities are not peculiar velocities).
  aligned_vector<double> x, y, vx, vy, omega;
  // Force and torque (z) from the last force evaluation.
  aligned_vector<double> fx, fy, torque;
  // Derived per-particle integration factors, recomputed by update_integration_factors():
  // 0.5 dt / m and 0.5 dt / (c m r^2), evaluated in LAMMPS's operation order so the
  // kicks match fix nve/sphere bit for bit.
  aligned_vector<double> half_dt_over_mass, half_dt_over_inertia;

  std::size_t size() const { return n_; }
  /// Resize every array to n real particles (storage padded to kPadElements, padding zero).
  void resize(std::size_t n);
  /// Recompute the derived kick factors for time step dt and inertia shape.
  void update_integration_factors(double dt, InertiaShape shape);
  /// Apply a permutation: new index k takes old index order[k]. All arrays move together.
  void permute(const std::vector<std::uint32_t>& order);

 private:
  std::size_t n_ = 0;
};

/// 2 x the smallest radius (0 for no particles): the paper's length unit of gamma.
double smallest_diameter(const Particles& p);

}  // namespace dstmd
