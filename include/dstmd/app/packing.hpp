// Packing preparation (SPEC.md section 7; ../shared/reference/lammps-paper-params/prep.in):
// random placement at low density, then compression with viscous damping to the target
// area fraction, then relaxation. Deterministic: same spec, same packing, bit for bit.
#pragma once

#include <cstdint>

#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/particles.hpp>

namespace dstmd {

/// What to generate ([system] with `n`, `phi`, ... in a profile).
struct PackingSpec {
  std::int64_t n = 1024;          ///< number of disks, >= 2
  double phi = 0.81;              ///< target area fraction, in (0, 0.9)
  double size_ratio = 1.4;        ///< large / small radius, >= 1
  double small_fraction = 0.5;    ///< number fraction of small disks, in [0, 1]
  double small_radius = 0.5;      ///< > 0 (small diameter is the length unit)
  std::uint64_t seed = 1;
  double aspect = 1.0;            ///< Ly / Lx of the box, > 0
};

struct Packing {
  Particles particles;  ///< velocities zero, omega zero, ids 1..N, type 1 small / 2 large
  double lx = 0, ly = 0;
};

/// Step counts of the preparation protocol. The defaults follow prep.in: 20000 steps of
/// compression with the drag (box lengths linear in time, applied as an affine rescaling
/// every `rescale_every` steps), then 10000 steps of relaxation with the drag; a relaxation
/// stage ends early at a check where the kinetic energy per particle is below
/// `kinetic_energy_tolerance`.
///
/// `relax_free_steps` (drag off, history kept) defaults to 0 like prep.in, which writes the
/// data right after `unfix viscous`: at phi = 0.81 a frictional packing still creeps under
/// the drag (kinetic energy ~5e-8 per particle after 10000 steps), and removing the drag
/// lets that creep accelerate (~4e-6 within 1000 steps) instead of settling. The returned
/// velocities are zeroed either way.
struct PackingProtocol {
  double initial_phi = 0.4;  ///< area fraction of the random placement
  std::int64_t compression_steps = 20000;
  std::int64_t rescale_every = 20;          ///< steps between two affine rescalings
  std::int64_t relax_damped_steps = 10000;  ///< at most, with the drag
  std::int64_t relax_free_steps = 0;        ///< at most, without the drag
  double viscous_damping = 0.5;             ///< LAMMPS fix viscous 0.5
  /// Per particle, in units of kn d^2: well below the kinetic energy of the slowest shear
  /// flow of interest (rate 1e-6 in a box of 40 is ~1e-10 per particle).
  double kinetic_energy_tolerance = 1e-14;
  std::int64_t kinetic_energy_check_every = 100;
};

/// Build a packing at spec.phi with the contact law `law` (friction included, as in
/// prep.in), dt and inertia shape as given. The achieved area fraction equals spec.phi to
/// round-off. The step count does not depend on N. At phi = 0.81 with mu = 1 the
/// packing is far above frictional jamming, so overlaps are set by the density: mean ~0.02,
/// max ~0.09 small diameters, as in LAMMPS's own packed.data from prep.in. Boxes narrower
/// than 4 large radii (N of order 10) are prepared frictionless (see packing.cpp); boxes
/// not wider than the neighbour cutoff are refused (std::invalid_argument).
Packing prepare_packing(const PackingSpec& spec, const ContactLaw& law, double dt,
                        InertiaShape inertia);
/// The same with an explicit protocol (tests use shorter ones).
Packing prepare_packing(const PackingSpec& spec, const ContactLaw& law, double dt,
                        InertiaShape inertia, const PackingProtocol& protocol);

}  // namespace dstmd
