// The fluctuation relation of the local power (SPEC.md section 5; paper Eq. 2):
// ln[P(p) / P(-p)] = beta p for p > 0, beta = tau_e / T_e, from samples of p = p_n + p_t
// (one per strip per snapshot).
//
// Histogram in bins mirrored about 0 (symmetric_histogram.hpp); for each bin pair used,
// y = ln[(N+ + 1/2) / (N- + 1/2)] at the bin centre (the 1/2 removes the O(1/N) bias of
// ln N); beta by weighted least squares through the origin. The weights are 1 / var(y),
// var(y) = 1/N+ + 1/N- evaluated at the counts the fitted line expects (N+ = n q,
// N- = n (1 - q), q = 1 / (1 + exp(-beta p)), n = N+ + N-), iterated to convergence:
// weights from the observed counts correlate with y and pull beta low (by a further 2.5 %
// for 2000 Gaussian samples in bins of s/10).
//
// Which bin pairs: both sides with at least K counts. Taken literally (observed counts) the
// rule lets a tail bin in when its minority side happens to fluctuate up, which biases
// beta low (-3 % for 2000 Gaussian samples in bins of s/10, -0.4 % for 20000); so by default
// the rule is applied to the counts the fitted line expects, n min(q, 1 - q) >= K, iterated
// with the fit from the observed-count selection (bias ~0.2 % in the same tests).
//
// The samples are correlated (in time, between strips), so the Poisson error of beta is
// too small; the block bootstrap over snapshots gives the error to quote.
//
// Usage, power samples of S snapshots x n_strips strips, snapshot-major:
//   FluctuationRelationBootstrap fr = bootstrap_fluctuation_relation(power, n_strips);
//   fr.inverse_beta;           // 1/beta = T_e / tau_e with the bootstrap error
//   fr.fit.linearity.per_dof();  // ~1 if ln P(p)/P(-p) is linear in p
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <dstmd/analysis/estimate.hpp>
#include <dstmd/analysis/symmetric_histogram.hpp>
#include <dstmd/analysis/time_series.hpp>

namespace dstmd {

/// How "both sides have at least K counts" is applied (see above).
enum class FluctuationBinSelection {
  expected_counts,  ///< n min(q, 1 - q) >= K at the fitted beta (unbiased)
  observed_counts,  ///< min(N+, N-) >= K (the rule as written; biased low for few samples)
};

struct FluctuationRelationOptions {
  /// Bin width in units of p; 0: freedman_diaconis_width() of all the samples.
  double bin_width = 0;
  /// K: the counts a bin pair needs on both sides (at least 1).
  std::size_t min_count = 10;
  FluctuationBinSelection selection = FluctuationBinSelection::expected_counts;
};

/// One bin pair of the fit.
struct FluctuationBin {
  double p = 0;              ///< the bin centre, (k + 1/2) w > 0
  std::size_t positive = 0;  ///< N+: counts in [k w, (k+1) w)
  std::size_t negative = 0;  ///< N-: counts in (-(k+1) w, -k w]
  double log_ratio = 0;      ///< ln[(N+ + 1/2) / (N- + 1/2)]
  /// sqrt(1/(N+ + 1/2) + 1/(N- + 1/2)), the observed counts' error (for error bars; the
  /// fit weighs by the expected counts).
  double log_ratio_error = 0;
};

struct FluctuationRelationFit {
  double bin_width = 0;
  std::vector<FluctuationBin> bins;  ///< the bin pairs used, by increasing p
  /// beta with its Poisson error (samples taken as independent); NaN without a usable bin.
  Estimate beta;
  /// 1/beta = T_e / tau_e, error sigma_beta / beta^2.
  Estimate inverse_beta;
  /// chi^2 of the line through the origin with the Poisson errors, dof = bins - 1.
  ChiSquare linearity;
};

/// The fit on a histogram's counts (options.bin_width is not used). No bin pair with K
/// observed counts on both sides (the start of either selection): NaN beta and no bins.
FluctuationRelationFit fit_fluctuation_relation(const SymmetricHistogram& histogram,
                                                const FluctuationRelationOptions& options);

/// The fit on samples of p. Throws std::invalid_argument for a non-finite sample, a bin
/// width that is negative or not finite, or a width of 0 when the automatic width is
/// undefined (fewer than 2 samples, zero interquartile range).
FluctuationRelationFit fit_fluctuation_relation(const std::vector<double>& power,
                                                const FluctuationRelationOptions& options = {});

/// Non-overlapping block bootstrap over snapshots.
struct BlockBootstrapOptions {
  /// Snapshots per block; 0: common_block_length() of two per-snapshot series, the mean
  /// of p and the fraction of p < 0 (the tail the fit lives on), with `rule`.
  std::size_t snapshots_per_block = 0;
  BlockLengthRule rule;
  std::size_t replicates = 1000;
  std::uint64_t seed = 1;  ///< SplitMix64 seed: the same seed gives the same result bitwise
};

struct Interval {
  double lower = std::numeric_limits<double>::quiet_NaN();
  double upper = std::numeric_limits<double>::quiet_NaN();
};

struct FluctuationRelationBootstrap {
  FluctuationRelationFit fit;  ///< on all samples
  /// The full-sample beta and 1/beta with the sd of the replicates as error.
  Estimate beta, inverse_beta;
  /// The 15.87 % and 84.13 % percentiles of the replicates (a 68.27 % interval; the one
  /// to quote for 1/beta, whose replicates are skewed).
  Interval beta_interval, inverse_beta_interval;
  std::size_t snapshots_per_block = 0, block_count = 0;
  std::size_t replicates = 0;  ///< replicates with a usable bin pair (the others are dropped)
};
// With B blocks the bootstrap variance is low by about (B - 1) / B, and by ~tau_int / b for
// blocks of b snapshots (BlockLengthRule): prefer 20 or more blocks where the run allows.

/// Snapshot s holds samples [s m, (s+1) m), m = samples_per_snapshot. The snapshots are cut
/// into B = S / b blocks of b consecutive snapshots (the S mod b oldest left out); each
/// replicate draws B blocks with replacement (SplitMix64), sums their histograms (the bin
/// width of the full sample) and refits, the usable bins chosen anew. Assumes the
/// samples stationary. Errors and intervals are NaN when fewer than 2 replicates have a
/// usable bin pair. Throws std::invalid_argument for m = 0, a sample count that is not a
/// multiple of m, fewer than 2 blocks, or what fit_fluctuation_relation() rejects.
FluctuationRelationBootstrap bootstrap_fluctuation_relation(
    const std::vector<double>& power, std::size_t samples_per_snapshot,
    const FluctuationRelationOptions& options = {}, const BlockBootstrapOptions& bootstrap = {});

}  // namespace dstmd
