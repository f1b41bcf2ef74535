// Probabilities of negative tangential power and their decomposition (SPEC.md section 5;
// paper Eq. 3): p_t = delta_sigma gd < 0 exactly when delta_sigma and gd have opposite
// signs, so
//   P(p_t < 0) = P(delta_sigma < 0, gd > 0) + P(gd < 0, delta_sigma > 0).
// The signs are compared, not the product, so the identity holds even where the product
// underflows to 0; a sample with delta_sigma = 0 or gd = 0 is in none of the three. The
// counts add up exactly; the probabilities (count / total) to rounding.
//
// Usage, samples of S snapshots x n_strips strips, snapshot-major:
//   NegativePowerProbabilities p = negative_power_probabilities(couple, rate, n_strips);
//   p.couple_negative_rate_positive;   // P(delta_sigma-, gd+) with its block error
#pragma once

#include <cstddef>
#include <vector>

#include <dstmd/analysis/estimate.hpp>
#include <dstmd/analysis/time_series.hpp>

namespace dstmd {

struct NegativePowerCounts {
  std::size_t total = 0;
  std::size_t negative_power = 0;                 ///< delta_sigma gd < 0
  std::size_t couple_negative_rate_positive = 0;  ///< delta_sigma < 0, gd > 0
  std::size_t rate_negative_couple_positive = 0;  ///< gd < 0, delta_sigma > 0
};

struct NegativePowerProbabilities {
  NegativePowerCounts counts;
  /// count / total, each with the block-average error of its per-snapshot fraction
  /// (time_series.hpp; blocks of consecutive snapshots, the S mod b oldest left out of the
  /// error only).
  Estimate negative_power;
  Estimate couple_negative_rate_positive;
  Estimate rate_negative_couple_positive;
  std::size_t snapshots_per_block = 0, block_count = 0;
};

/// Sample i of snapshot s is index s m + i, m = samples_per_snapshot, in both series.
/// snapshots_per_block 0: common_block_length() of the three per-snapshot fractions with
/// `rule`. Throws std::invalid_argument when the series differ in size, m = 0, the size is
/// not a multiple of m, a value is not finite, or fewer than 2 blocks fit.
NegativePowerProbabilities negative_power_probabilities(const std::vector<double>& couple_stress,
                                                        const std::vector<double>& shear_rate,
                                                        std::size_t samples_per_snapshot,
                                                        std::size_t snapshots_per_block = 0,
                                                        const BlockLengthRule& rule = {});

}  // namespace dstmd
