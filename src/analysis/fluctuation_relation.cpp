#include <dstmd/analysis/fluctuation_relation.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include <dstmd/analysis/fits.hpp>
#include <dstmd/analysis/splitmix64.hpp>

namespace dstmd {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Every bin pair with a count on either side, by increasing p.
std::vector<FluctuationBin> bin_pairs(const SymmetricHistogram& h) {
  std::vector<FluctuationBin> pairs;
  for (std::size_t k = 0; k < h.bins_per_side(); ++k) {
    const std::size_t up = h.positive(k), down = h.negative(k);
    if (up + down == 0) continue;
    const double n_up = static_cast<double>(up) + 0.5, n_down = static_cast<double>(down) + 0.5;
    pairs.push_back(
        {h.centre(k), up, down, std::log(n_up / n_down), std::sqrt(1.0 / n_up + 1.0 / n_down)});
  }
  return pairs;
}

// q = 1 / (1 + e^-z) and 1 - q, each without cancellation.
struct Split {
  double up, down;
};
Split expected_split(double beta, double p) {
  const double z = beta * p;
  return {1.0 / (1.0 + std::exp(-z)), 1.0 / (1.0 + std::exp(z))};
}

std::vector<FluctuationBin> select_observed(const std::vector<FluctuationBin>& pairs,
                                            std::size_t min_count) {
  std::vector<FluctuationBin> bins;
  for (const FluctuationBin& b : pairs)
    if (std::min(b.positive, b.negative) >= min_count) bins.push_back(b);
  return bins;
}

std::vector<FluctuationBin> select_expected(const std::vector<FluctuationBin>& pairs,
                                            std::size_t min_count, double beta) {
  std::vector<FluctuationBin> bins;
  for (const FluctuationBin& b : pairs) {
    const Split q = expected_split(beta, b.p);
    const double n = static_cast<double>(b.positive + b.negative);
    if (n * std::min(q.up, q.down) >= static_cast<double>(min_count)) bins.push_back(b);
  }
  return bins;
}

bool same_bins(const std::vector<FluctuationBin>& a, const std::vector<FluctuationBin>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].p != b[i].p) return false;
  return true;
}

// sd of y at the counts the line beta p expects for the pair's total n:
// var = 1/(n q) + 1/(n (1 - q)) = 1 / (n q (1 - q)).
std::vector<double> expected_errors(const std::vector<FluctuationBin>& bins, double beta) {
  std::vector<double> errors;
  for (const FluctuationBin& b : bins) {
    const Split q = expected_split(beta, b.p);
    errors.push_back(1.0 / std::sqrt(static_cast<double>(b.positive + b.negative) * q.up * q.down));
  }
  return errors;
}

// Weighted line through the origin, the weights iterated to the fitted line's counts.
OriginLineFit iterated_origin_fit(const std::vector<FluctuationBin>& bins) {
  std::vector<double> p, y, errors;
  for (const FluctuationBin& b : bins) {
    p.push_back(b.p);
    y.push_back(b.log_ratio);
    errors.push_back(b.log_ratio_error);
  }
  OriginLineFit fit = fit_through_origin(p, y, errors, ErrorScale::absolute);
  for (int iteration = 0; iteration < 100; ++iteration) {
    const double previous = fit.slope.value;
    fit = fit_through_origin(p, y, expected_errors(bins, previous), ErrorScale::absolute);
    if (std::abs(fit.slope.value - previous) <= 1e-13 * std::abs(fit.slope.value)) break;
  }
  return fit;
}

FluctuationRelationFit fit_on_bins(FluctuationRelationFit out, std::vector<FluctuationBin> bins) {
  out.bins = std::move(bins);
  const OriginLineFit line = iterated_origin_fit(out.bins);
  out.beta = line.slope;
  out.linearity = line.chi_square;
  const double b = line.slope.value;
  out.inverse_beta = {1.0 / b, line.slope.error / (b * b)};
  return out;
}

double type7_quantile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  const double h = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

Estimate mean_and_sd(const std::vector<double>& values) {
  double mean = 0, squares = 0;
  for (double v : values) mean += v;
  mean /= static_cast<double>(values.size());
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean,
          values.size() > 1 ? std::sqrt(squares / static_cast<double>(values.size() - 1)) : kNaN};
}

// The per-snapshot mean of p and fraction of p < 0, for the automatic block length.
std::vector<std::vector<double>> snapshot_summaries(const std::vector<double>& power,
                                                    std::size_t per_snapshot) {
  const std::size_t snapshots = power.size() / per_snapshot;
  std::vector<std::vector<double>> s(2, std::vector<double>(snapshots, 0.0));
  for (std::size_t i = 0; i < power.size(); ++i) {
    s[0][i / per_snapshot] += power[i] / static_cast<double>(per_snapshot);
    s[1][i / per_snapshot] += power[i] < 0 ? 1.0 / static_cast<double>(per_snapshot) : 0.0;
  }
  return s;
}

std::vector<SymmetricHistogram> block_histograms(const std::vector<double>& power,
                                                 std::size_t samples_per_block, std::size_t blocks,
                                                 const SymmetricHistogram& full) {
  const std::size_t skip = power.size() - blocks * samples_per_block;  // the oldest snapshots
  std::vector<SymmetricHistogram> h(blocks,
                                    SymmetricHistogram(full.bin_width(), full.bins_per_side()));
  for (std::size_t i = skip; i < power.size(); ++i) h[(i - skip) / samples_per_block].add(power[i]);
  return h;
}

}  // namespace

FluctuationRelationFit fit_fluctuation_relation(const SymmetricHistogram& histogram,
                                                const FluctuationRelationOptions& options) {
  const std::size_t k = std::max<std::size_t>(options.min_count, 1);
  const std::vector<FluctuationBin> pairs = bin_pairs(histogram);
  FluctuationRelationFit out;
  out.bin_width = histogram.bin_width();
  std::vector<FluctuationBin> bins = select_observed(pairs, k);
  if (bins.empty()) return out;
  out = fit_on_bins(out, bins);
  if (options.selection == FluctuationBinSelection::observed_counts) return out;
  // The selection moves with beta and beta with the selection: a few rounds settle both.
  for (int round = 0; round < 20; ++round) {
    std::vector<FluctuationBin> next = select_expected(pairs, k, out.beta.value);
    if (next.empty() || same_bins(next, out.bins)) break;
    out = fit_on_bins(out, std::move(next));
  }
  return out;
}

FluctuationRelationFit fit_fluctuation_relation(const std::vector<double>& power,
                                                const FluctuationRelationOptions& options) {
  if (!(options.bin_width >= 0) || !std::isfinite(options.bin_width))
    throw std::invalid_argument("fit_fluctuation_relation: bin width negative or not finite");
  const double width = options.bin_width > 0 ? options.bin_width : freedman_diaconis_width(power);
  return fit_fluctuation_relation(symmetric_histogram(power, width), options);
}

FluctuationRelationBootstrap bootstrap_fluctuation_relation(
    const std::vector<double>& power, std::size_t samples_per_snapshot,
    const FluctuationRelationOptions& options, const BlockBootstrapOptions& bootstrap) {
  if (samples_per_snapshot == 0 || power.size() % samples_per_snapshot != 0)
    throw std::invalid_argument(
        "bootstrap_fluctuation_relation: the sample count is not a multiple of the samples per "
        "snapshot");
  FluctuationRelationBootstrap out;
  out.fit = fit_fluctuation_relation(power, options);  // checks the samples and the width
  const std::size_t snapshots = power.size() / samples_per_snapshot;
  out.snapshots_per_block =
      bootstrap.snapshots_per_block > 0
          ? bootstrap.snapshots_per_block
          : common_block_length(snapshot_summaries(power, samples_per_snapshot), bootstrap.rule);
  out.block_count = snapshots / out.snapshots_per_block;
  if (out.block_count < 2)
    throw std::invalid_argument("bootstrap_fluctuation_relation: fewer than 2 blocks of snapshots");
  const SymmetricHistogram full = symmetric_histogram(power, out.fit.bin_width);
  const std::vector<SymmetricHistogram> blocks = block_histograms(
      power, out.snapshots_per_block * samples_per_snapshot, out.block_count, full);
  SplitMix64 generator(bootstrap.seed);
  std::vector<double> betas, inverse_betas;
  for (std::size_t r = 0; r < bootstrap.replicates; ++r) {
    SymmetricHistogram replicate(full.bin_width(), full.bins_per_side());
    for (std::size_t b = 0; b < out.block_count; ++b)
      replicate += blocks[generator.below(out.block_count)];
    const FluctuationRelationFit fit = fit_fluctuation_relation(replicate, options);
    if (fit.bins.empty()) continue;
    betas.push_back(fit.beta.value);
    inverse_betas.push_back(fit.inverse_beta.value);
  }
  out.replicates = betas.size();
  out.beta = {out.fit.beta.value, kNaN};
  out.inverse_beta = {out.fit.inverse_beta.value, kNaN};
  if (betas.size() < 2) return out;
  out.beta.error = mean_and_sd(betas).error;
  out.inverse_beta.error = mean_and_sd(inverse_betas).error;
  out.beta_interval = {type7_quantile(betas, 0.15865525393145707),
                       type7_quantile(betas, 0.8413447460685429)};
  out.inverse_beta_interval = {type7_quantile(inverse_betas, 0.15865525393145707),
                               type7_quantile(inverse_betas, 0.8413447460685429)};
  return out;
}

}  // namespace dstmd
