// Output spacing given in strain rather than steps: `every_strain` (true strain) or
// `every_gamma` (the paper's gamma: boundary displacement in small diameters, SPEC.md
// section 6; delta_gamma = 1 is a true strain of d_small / Ly). Steps are integers, so the
// spacing is rounded to the nearest step count (at least 1) once the rate, dt and the box
// are known; the log reports the spacing the run uses.
#pragma once

#include <cstdint>

namespace dstmd {

struct StrainSpacing {
  double strain = 0;  ///< > 0 when given: true strain between records
  double gamma = 0;   ///< > 0 when given: boundary displacement / d_small between records
  bool given() const { return strain > 0 || gamma > 0; }
  /// True strain between records at box height ly and small diameter d_small.
  double true_strain(double ly, double small_diameter) const {
    return strain > 0 ? strain : gamma * small_diameter / ly;
  }
  /// Steps between records: round(true strain / (|rate| dt)), at least 1; 0 for rate 0
  /// (the caller reports it: a strain spacing needs shear).
  std::int64_t steps(double rate, double dt, double ly, double small_diameter) const;
};

}  // namespace dstmd
