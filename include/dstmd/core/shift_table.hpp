// Image shifts of the Lees–Edwards box, one small table per force evaluation.
//
// A Verlet-list entry stores the image of j it interacts with as an index k = (ky+1)*5 +
// (kx+2), kx in [-2, 2], ky in [-1, 1]: j's image sits at x_j + kx Lx + ky s,
// y_j + ky Ly with velocity vx_j + ky rate Ly (SPEC.md section 3). The table is recomputed
// every step from the current offset, so the inner loop does no minimum-image arithmetic.
#pragma once

#include <cstdint>

namespace dstmd {

inline constexpr int kShiftCount = 15;

constexpr std::uint8_t shift_index(int kx, int ky) {
  return static_cast<std::uint8_t>((ky + 1) * 5 + (kx + 2));
}
constexpr int shift_kx(std::uint8_t k) { return k % 5 - 2; }
constexpr int shift_ky(std::uint8_t k) { return k / 5 - 1; }

struct ShiftTable {
  alignas(64) double x[16];
  alignas(64) double y[16];
  alignas(64) double vx[16];

  /// offset: the Lees–Edwards offset to use (continuous between list builds);
  /// boundary_velocity: rate * Ly.
  static ShiftTable make(double lx, double ly, double offset, double boundary_velocity) {
    ShiftTable t{};
    for (int k = 0; k < kShiftCount; ++k) {
      const int kx = shift_kx(static_cast<std::uint8_t>(k));
      const int ky = shift_ky(static_cast<std::uint8_t>(k));
      // Same operation order as LAMMPS's ghost positions: x_j + (pbc_x*xprd + pbc_y*xy).
      t.x[k] = kx * lx + ky * offset;
      t.y[k] = ky * ly;
      t.vx[k] = ky * boundary_velocity;
    }
    return t;
  }
};

}  // namespace dstmd
