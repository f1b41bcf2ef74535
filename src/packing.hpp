// Packing preparation (SPEC.md section 7; ../shared/reference/lammps-paper-params/prep.in):
// random placement at low density, then compression with viscous damping to the target
// area fraction, then relaxation. Deterministic: same spec, same packing, bit for bit.
#pragma once

#include "contact_law.hpp"
#include "lees_edwards_box.hpp"
#include "particles.hpp"
#include "profile.hpp"

namespace dstmd {

struct Packing {
  Particles particles;  ///< velocities zero, omega zero, ids 1..N, type 1 small / 2 large
  double lx = 0, ly = 0;
};

/// Build a packing at spec.phi with the contact law `law` (friction included, as in
/// prep.in), dt and inertia shape as given.
Packing prepare_packing(const PackingSpec& spec, const ContactLaw& law, double dt,
                        InertiaShape inertia);

}  // namespace dstmd
