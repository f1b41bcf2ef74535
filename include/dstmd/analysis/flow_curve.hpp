// Locating the discontinuous shear thickening in a flow curve sigma(gd) (SPEC.md section 7:
// a jump of more than 10x in stress at gd_c ~ 1e-5).
//
// sigma / gd^2 is flat on the Bagnold branch and falls on the Herschel–Bulkley branch, so
// the thickening is where it jumps up the most between adjacent rates.
#pragma once

#include <cstddef>
#include <vector>

#include <dstmd/analysis/estimate.hpp>

namespace dstmd {

struct StressJump {
  std::size_t below = 0, above = 0;  ///< indices (in the input) of the two adjacent rates
  double rate_below = 0, rate_above = 0;
  double critical_rate = 0;  ///< sqrt(rate_below rate_above): the middle on a log axis
  /// sigma_above / sigma_below, error ratio sqrt((e_b / sigma_b)^2 + (e_a / sigma_a)^2)
  /// (independent stages, first order).
  Estimate stress_ratio;
};

/// Over rates sorted ascending (any input order; equal rates rejected), the adjacent pair
/// with the largest (sigma_a / gd_a^2) / (sigma_b / gd_b^2). Errors may be empty (the
/// ratio's error is then NaN). Requires >= 2 points, rates and stresses > 0, errors >= 0,
/// all finite; throws std::invalid_argument otherwise.
StressJump locate_stress_jump(const std::vector<double>& rate, const std::vector<double>& stress,
                              const std::vector<double>& stress_errors = {});

}  // namespace dstmd
