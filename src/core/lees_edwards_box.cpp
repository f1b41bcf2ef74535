#include <dstmd/core/lees_edwards_box.hpp>

#include <cmath>

namespace dstmd {

LeesEdwardsBox::LeesEdwardsBox(double lx, double ly, double shear_rate, double dt,
                               double origin_offset, std::int64_t origin_step)
    : lx_(lx), ly_(ly), rate_(shear_rate), dt_(dt), s0_(origin_offset),
      step_disp_(shear_rate * ly * dt), n0_(origin_step) {}

LeesEdwardsBox LeesEdwardsBox::with_shear_rate(double rate, std::int64_t n) const {
  return LeesEdwardsBox(lx_, ly_, rate, dt_, offset(n), n);
}

LeesEdwardsBox LeesEdwardsBox::scaled(double fx, double fy, std::int64_t n) const {
  return LeesEdwardsBox(lx_ * fx, ly_ * fy, rate_, dt_, offset(n) * fx, n);
}

double LeesEdwardsBox::offset(std::int64_t step) const {
  // n*u as an exact double-double (p + e) via fma; fmod is exact in IEEE arithmetic, so
  // the only rounding is in the final additions: |error| <= a few ulp(Lx) at any strain.
  const double n = static_cast<double>(step - n0_);  // exact for |n| < 2^53
  const double p = n * step_disp_;
  const double e = std::fma(n, step_disp_, -p);
  double s = std::fmod(p, lx_) + std::fmod(s0_, lx_);
  s = std::fmod(s, lx_) + e;
  // e exceeds Lx only when n u is beyond 2^53 Lx (no run gets there): fold once more, so
  // that the loops below never run more than once.
  if (!(std::fabs(s) < 2.0 * lx_)) s = std::fmod(s, lx_);
  while (s < 0.0) s += lx_;
  while (s >= lx_) s -= lx_;
  return s;
}

double LeesEdwardsBox::offset_near(std::int64_t step, double reference) const {
  double s = offset(step);
  while (s - reference > 0.5 * lx_) s -= lx_;
  while (s - reference < -0.5 * lx_) s += lx_;
  return s;
}

double LeesEdwardsBox::strain(std::int64_t step) const {
  return rate_ * dt_ * static_cast<double>(step - n0_);
}

}  // namespace dstmd
