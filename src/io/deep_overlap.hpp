// Overlaps too deep for the contact law, found in O(N) with a spatial hash (a cell grid of
// its own: the neighbour layer's CellGrid needs a box wider than the cutoff, which a bad
// data file need not have).
//
// A pair is too deep when its centre distance, nearest Lees–Edwards image, is below
// kDeepOverlapFraction (R_i + R_j). At 0.5 the centre of one disk lies inside the other
// (on its rim for equal disks): an overlap five times the deepest of a compressed or
// sheared packing (0.09 small diameters at phi 0.81, distance 0.91 (R_i + R_j)), so no
// real packing is refused, while coincident centres (no contact normal: the first forces
// are NaN) and near-coincident ones (a Hookean force of order kn (R_i + R_j), far outside
// the small-overlap model) are.
#pragma once

#include <cstddef>
#include <optional>
#include <utility>

#include <dstmd/core/particles.hpp>

namespace dstmd {

inline constexpr double kDeepOverlapFraction = 0.5;

/// The first pair (indices i < j) whose centres are closer than fraction (R_i + R_j) in
/// the periodic box lx x ly with tilt xy (the image at y + ly is at x + tilt); y must lie
/// in [0, ly), x anywhere finite. nullopt if there is none.
std::optional<std::pair<std::size_t, std::size_t>> find_deep_overlap(const Particles& p,
                                                                     double lx, double ly,
                                                                     double tilt,
                                                                     double fraction);

}  // namespace dstmd
