// Lees–Edwards sheared periodic box (SPEC.md section 3).
//
// Primary cell [0, Lx) x [0, Ly). The image of particle j one cell up sits at
// (x_j + s, y_j + Ly) with velocity (vx_j + rate Ly, vy_j). The offset s is a pure
// function of the step count: s(n) = (s0 + (n - n0) u) mod Lx with u = rate Ly dt, evaluated
// with an exact product so that strain 1e6 is as exact as strain 1.
#pragma once

#include <cstdint>

namespace dstmd {

/// Steps of a run lie within +-kMaxStep = 2^53, where step differences and their doubles
/// (offsets, times, checkpoints) are exact.
inline constexpr std::int64_t kMaxStep = std::int64_t{1} << 53;

class LeesEdwardsBox {
 public:
  LeesEdwardsBox() = default;
  /// origin_offset: the offset (xy tilt, any real value) at step origin_step, e.g. the tilt
  /// of a LAMMPS data file written at that timestep.
  LeesEdwardsBox(double lx, double ly, double shear_rate, double dt, double origin_offset = 0.0,
                 std::int64_t origin_step = 0);

  double lx() const { return lx_; }
  double ly() const { return ly_; }
  double area() const { return lx_ * ly_; }
  double shear_rate() const { return rate_; }
  double dt() const { return dt_; }
  /// Velocity jump across the y boundary, rate * Ly (LAMMPS fix deform h_rate[5]).
  double boundary_velocity() const { return rate_ * ly_; }
  /// Boundary displacement per step, rate * Ly * dt.
  double step_displacement() const { return step_disp_; }
  double origin_offset() const { return s0_; }
  std::int64_t origin_step() const { return n0_; }
  /// The same geometry continued with another shear rate from step n on.
  LeesEdwardsBox with_shear_rate(double rate, std::int64_t n) const;
  /// The same box scaled affinely by (fx, fy) at step n (offset scaled by fx).
  LeesEdwardsBox scaled(double fx, double fy, std::int64_t n) const;

  /// Offset s(n) in [0, Lx) after n steps (n may be negative).
  double offset(std::int64_t step) const;
  /// Offset s(n) shifted by a multiple of Lx so that it lies within Lx/2 of `reference`:
  /// continuous in n between neighbour-list builds although s(n) itself wraps.
  double offset_near(std::int64_t step, double reference) const;
  /// True strain rate * dt * (n - n0) accumulated since the origin, for output only.
  double strain(std::int64_t step) const;

 private:
  double lx_ = 0, ly_ = 0, rate_ = 0, dt_ = 0, s0_ = 0, step_disp_ = 0;
  std::int64_t n0_ = 0;
};

}  // namespace dstmd
