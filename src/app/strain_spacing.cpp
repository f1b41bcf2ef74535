#include <dstmd/app/strain_spacing.hpp>

#include <algorithm>
#include <cmath>

namespace dstmd {

std::int64_t StrainSpacing::steps(double rate, double dt, double ly, double small_diameter) const {
  const double per_step = std::fabs(rate) * dt;
  if (!(per_step > 0)) return 0;
  const double n = std::round(true_strain(ly, small_diameter) / per_step);
  // Beyond 2^53 steps no run reaches a second record; the cap keeps the cast defined.
  return static_cast<std::int64_t>(std::clamp(n, 1.0, 9007199254740992.0));
}

}  // namespace dstmd
