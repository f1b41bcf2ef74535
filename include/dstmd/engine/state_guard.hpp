// The guard a run applies before it writes a record: a state can be finite and still be the
// wreck of an unstable integration (a dt near the stability limit of the packing boils it:
// kinetic energy grows by orders of magnitude, disks are driven through each other). Such a
// state is refused with a diagnostic (step, particle ids, quantity) before anything is
// written from it, like a non-finite one.
#pragma once

#include <optional>
#include <string>

#include <dstmd/engine/simulation.hpp>

namespace dstmd {

/// The bounds no physical state of a dstmd run crosses.
struct StateBounds {
  /// Overlap delta = R_i + R_j - r over the smaller radius: above 1 the smaller disk's
  /// centre is inside the larger one (a dense packing at phi 0.81 overlaps by ~0.1).
  double overlap_over_radius = 1.0;
  /// Speed relative to the affine shear flow (vx - rate y, vy) times dt over the neighbour
  /// skin: a particle that moves half the skin per step carries a kinetic energy far
  /// beyond anything the boundary injects (sheared packings: ~1e-3).
  double step_over_skin = 0.5;
};

/// What is out of bounds in the state of `sim` (its Verlet list's pairs and its particles),
/// or nothing. Touches nothing.
std::optional<std::string> state_out_of_bounds(const Simulation& sim,
                                               const StateBounds& bounds = {});

}  // namespace dstmd
