// The mean of a stationary time series with an honest error, the transient to discard
// before it, and the combination of independent replicas (ensemble members).
//
// Successive samples of a sheared packing are correlated, so the naive error
// sqrt(var / n) is too small by sqrt(2 tau_int). Two error estimates are given: one from
// the integrated autocorrelation time (Sokal's automatic window) and one from block
// averages with blocks of 10 tau_int; a single run can still underestimate the scatter
// between runs (slow drifts longer than the run), so combine replicas where they exist.
//
// Usage for one stage of a run, then over the members of an ensemble:
//   TransientCut cut = transient_cut(series);   // check cut.settled
//   StationaryMean m = stationary_mean({series.begin() + cut.discarded, series.end()});
//   // m.mean, m.error (from tau_int), m.blocks.error (block averages, a cross-check)
//   ReplicaMean r = combine_replicas(member_means, member_errors);
#pragma once

#include <cstddef>
#include <vector>

#include <dstmd/analysis/estimate.hpp>

namespace dstmd {

// --- integrated autocorrelation time ---------------------------------------------------

/// tau_int in samples, convention tau_int = 1/2 + sum_{t>=1} rho(t), so that
/// var(mean) = 2 tau_int var(x) / n for n >> tau_int; independent samples have 1/2 and an
/// AR(1) series x_t = phi x_{t-1} + e_t has (1 + phi) / (2 (1 - phi)).
struct IntegratedAutocorrelationTime {
  double tau = 0.5;
  /// Madras–Sokal statistical error tau sqrt(2 (2M + 1) / n).
  double error = 0.0;
  std::size_t window = 0;  ///< M, the last lag summed
  /// A window M >= c tau(M) exists below n / 2. If not, tau is the sum up to n / 2: a lower
  /// bound of little value.
  bool window_found = false;
  /// The window was found and n >= 50 tau (emcee's rule of thumb for a trustworthy tau).
  bool reliable = false;
};

/// Sokal's automatic windowing: tau(M) = 1/2 + sum_{t=1}^{M} rho(t) with rho the biased
/// (divisor n), mean-subtracted autocorrelation, and M the smallest M >= 1 with
/// M >= window_factor * tau(M). window_factor (c) 6 suits correlations that are not
/// purely exponential (Sokal suggests 4 to 10); the truncation bias is ~exp(-c) for an
/// exponential decay. Cost O(n M). Throws std::invalid_argument for n < 2, a non-finite
/// value, a constant series or window_factor <= 0.
IntegratedAutocorrelationTime integrated_autocorrelation_time(const std::vector<double>& x,
                                                              double window_factor = 6.0);

// --- block averages -------------------------------------------------------------------

/// Means of consecutive blocks treated as independent samples.
struct BlockAverage {
  std::size_t block_length = 0;
  std::size_t block_count = 0;
  double mean = 0;            ///< mean of the block means (of the samples used)
  double error = 0;           ///< sd of the block means (divisor B - 1) / sqrt(B)
  double error_of_error = 0;  ///< error / sqrt(2 (B - 1)), Flyvbjerg–Petersen
};

/// B = n / block_length blocks of block_length samples; the n mod block_length oldest
/// samples are left out (the start of a series is the likeliest to hold what is left of
/// a transient). Throws std::invalid_argument when fewer than 2 blocks fit.
BlockAverage block_average(const std::vector<double>& x, std::size_t block_length);

/// The Flyvbjerg–Petersen blocking curve: block_average() at block lengths 1, 2, 4, ...
/// while at least 2 blocks fit. The error grows with the block length until blocks are
/// much longer than tau_int, then scatters about a plateau (the true error); level 0 is
/// the naive sqrt(var / (n - 1)).
std::vector<BlockAverage> blocking_curve(const std::vector<double>& x);

/// How long blocks must be for block averages to be nearly independent.
struct BlockLengthRule {
  /// Blocks of at least tau_multiple * tau_int samples. For an exponential correlation the
  /// block estimate of var(mean) is low by the factor ~(1 - tau_int / b): 10 % at b = 10 tau.
  double tau_multiple = 10.0;
  /// But no fewer than min_blocks blocks (their scatter estimates the error).
  std::size_t min_blocks = 10;
};

/// The block length for a series of n samples: ceil(tau_multiple * tau_int), reduced to
/// n / min_blocks (at least 1) when fewer than min_blocks such blocks fit; the series is
/// then too short for independent blocks and the block error is low by about tau_int / b.
std::size_t block_length_for(double tau_int, std::size_t n, const BlockLengthRule& rule = {});

/// One block length for several series measured on the same samples (per-snapshot
/// summaries of one run): block_length_for() the largest tau_int among them; a constant
/// series counts as uncorrelated (tau_int 1/2). Assumes the series have equal lengths n >= 2
/// (throws std::invalid_argument otherwise, or for a non-finite value).
std::size_t common_block_length(const std::vector<std::vector<double>>& series,
                                const BlockLengthRule& rule = {}, double window_factor = 6.0);

// --- the mean of a stationary series -----------------------------------------------------

struct StationaryMean {
  std::size_t count = 0;
  double mean = 0;
  double variance = 0;  ///< of the samples, divisor n
  IntegratedAutocorrelationTime tau;
  /// sqrt(2 max(tau_int, 1/2) variance / n). The floor at 1/2 credits no anticorrelation:
  /// a negative rho sum cut by the window is too noisy to shrink an error with.
  double error = 0;
  BlockAverage blocks;  ///< with block_length_for(tau.tau, n)
  /// blocks.block_length >= rule.tau_multiple * tau_int (else the series was too short).
  bool blocks_long_enough = false;
};

/// The mean and its two errors, assuming the series is stationary (discard the transient
/// first); a constant series has errors 0 (tau_int 1/2, window_found false). Throws
/// std::invalid_argument for fewer than 2 * rule.min_blocks samples, a non-finite value or
/// window_factor <= 0.
StationaryMean stationary_mean(const std::vector<double>& x, double window_factor = 6.0,
                               const BlockLengthRule& rule = {});

// --- the transient ----------------------------------------------------------------------

struct TransientCut {
  /// Samples to drop from the start: twice the MSER-5 truncation, at most n / 2.
  std::size_t discarded = 0;
  /// The MSER-5 truncation itself, 5 d* (see transient_cut()).
  std::size_t mser_cut = 0;
  /// The MSER minimum lies inside the first half and twice the cut leaves at least half of
  /// the series. false: the series has not settled, or drifts, and no cut can be trusted
  /// to leave a stationary part (discarded is still the rule's cut).
  bool settled = false;
};

/// The transient rule: MSER-5 (White 1997; White, Cobb & Spratt 2000), doubled. MSER-5
/// takes batch means Z_j of 5 consecutive samples (j = 1..m, a remainder < 5 at the end
/// ignored) and the truncation d* (in batches; the smallest of ties) minimising
/// MSER(d) = sum_{j>d} (Z_j - mean_{j>d} Z)^2 / (m - d)^2, the squared standard error of
/// the truncated mean, over the first half d <= m / 2 (near the end a few batches scatter
/// little by chance and MSER is unstable). MSER balances the scatter the transient adds
/// against the samples lost, not its bias: on an exponential transient it can leave a bias
/// of 0.5 to 2 standard errors in the kept mean. Twice its cut squares what is left of an
/// exponential transient, e^(-d/t0) -> e^(-2d/t0), for as many samples again. Throws
/// std::invalid_argument for a non-finite value; fewer than 4 batches: nothing discarded,
/// settled false.
TransientCut transient_cut(const std::vector<double>& x);

// --- independent replicas -------------------------------------------------------------

struct ReplicaMean {
  std::size_t count = 0;  ///< R
  /// The combined mean and the error to quote: the scatter error (unweighted), or
  /// max(internal, scatter) (weighted).
  Estimate mean;
  /// 1 / sqrt(sum w_i), w_i = 1 / e_i^2: the error if the replicas' own errors are right
  /// (NaN without own errors).
  double internal_error = 0;
  /// Unweighted: the sd of the replica means (divisor R - 1) / sqrt(R). Weighted: the
  /// internal error times sqrt(chi^2 / dof) (Birge ratio, as the PDG scales discrepant
  /// measurements). Follows Student's t with R - 1 dof, not a Gaussian, for few replicas.
  double scatter_error = 0;
  /// sum w_i (m_i - mean)^2 with dof R - 1; per_dof() is near 1 if the replicas agree
  /// within their own errors, >> 1 if they understate them (weighted only; NaN otherwise).
  ChiSquare consistency;
};

/// The plain mean of R >= 2 replica means with the error from their scatter. Throws
/// std::invalid_argument for R < 2 or a non-finite value.
ReplicaMean combine_replicas(const std::vector<double>& means);

/// The weighted mean (w = 1 / e^2) of R >= 2 replicas with their own errors e > 0; the
/// quoted error is the internal one, raised to the scatter one when the replicas disagree
/// beyond their errors (chi^2 / dof > 1). Throws std::invalid_argument for R < 2, sizes
/// that differ, an error <= 0 or a non-finite value.
ReplicaMean combine_replicas(const std::vector<double>& means, const std::vector<double>& errors);

}  // namespace dstmd
