#include <dstmd/analysis/time_series.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <dstmd/analysis/autocorrelation.hpp>

namespace dstmd {
namespace {

void require_finite(const std::vector<double>& x, const char* who) {
  for (double v : x)
    if (!std::isfinite(v))
      throw std::invalid_argument(std::string(who) + ": a value is not finite");
}

double mean_of(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double variance_about(const std::vector<double>& x, double mean) {
  double s = 0;
  for (double v : x) s += (v - mean) * (v - mean);
  return s / static_cast<double>(x.size());
}

// Sokal's window on rho(0..L): the smallest M with M >= c tau(M), or 0 if none up to L.
std::size_t sokal_window(const std::vector<double>& rho, double c, double& tau) {
  tau = 0.5;
  for (std::size_t m = 1; m < rho.size(); ++m) {
    tau += rho[m];
    if (static_cast<double>(m) >= c * tau) return m;
  }
  return 0;
}

}  // namespace

IntegratedAutocorrelationTime integrated_autocorrelation_time(const std::vector<double>& x,
                                                              double window_factor) {
  if (x.size() < 2)
    throw std::invalid_argument("integrated_autocorrelation_time: fewer than 2 samples");
  if (!(window_factor > 0))
    throw std::invalid_argument("integrated_autocorrelation_time: window factor must be positive");
  const std::size_t max_window = x.size() / 2;
  IntegratedAutocorrelationTime out;
  // Lags in doubling chunks: the cost stays O(n M) without knowing M in advance.
  for (std::size_t lags = std::min<std::size_t>(64, max_window);;
       lags = std::min(2 * lags, max_window)) {
    const std::vector<double> rho = autocorrelation(x, lags);
    out.window = sokal_window(rho, window_factor, out.tau);
    out.window_found = out.window > 0;
    if (out.window_found || lags == max_window) break;
  }
  if (!out.window_found) out.window = max_window;
  const double n = static_cast<double>(x.size());
  out.error =
      std::abs(out.tau) * std::sqrt(2.0 * (2.0 * static_cast<double>(out.window) + 1.0) / n);
  out.reliable = out.window_found && n >= 50.0 * out.tau;
  return out;
}

BlockAverage block_average(const std::vector<double>& x, std::size_t block_length) {
  if (block_length == 0) throw std::invalid_argument("block_average: block length 0");
  const std::size_t blocks = x.size() / block_length;
  if (blocks < 2) throw std::invalid_argument("block_average: fewer than 2 blocks fit");
  const std::size_t skip = x.size() - blocks * block_length;  // the oldest samples
  std::vector<double> means(blocks, 0.0);
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t first = skip + b * block_length;
    for (std::size_t t = first; t < first + block_length; ++t) means[b] += x[t];
    means[b] /= static_cast<double>(block_length);
  }
  BlockAverage out;
  out.block_length = block_length;
  out.block_count = blocks;
  out.mean = mean_of(means);
  const double dof = static_cast<double>(blocks - 1);
  const double sample_variance =
      variance_about(means, out.mean) * static_cast<double>(blocks) / dof;
  out.error = std::sqrt(sample_variance / static_cast<double>(blocks));
  out.error_of_error = out.error / std::sqrt(2.0 * dof);
  return out;
}

std::vector<BlockAverage> blocking_curve(const std::vector<double>& x) {
  std::vector<BlockAverage> curve;
  for (std::size_t length = 1; x.size() / length >= 2; length *= 2)
    curve.push_back(block_average(x, length));
  return curve;
}

std::size_t block_length_for(double tau_int, std::size_t n, const BlockLengthRule& rule) {
  const double wanted = std::ceil(rule.tau_multiple * std::max(tau_int, 0.5));
  const std::size_t longest =
      std::max<std::size_t>(1, n / std::max<std::size_t>(rule.min_blocks, 1));
  if (!(wanted < static_cast<double>(longest))) return longest;
  return std::max<std::size_t>(1, static_cast<std::size_t>(wanted));
}

std::size_t common_block_length(const std::vector<std::vector<double>>& series,
                                const BlockLengthRule& rule, double window_factor) {
  if (series.empty()) throw std::invalid_argument("common_block_length: no series");
  double tau = 0.5;
  for (const std::vector<double>& x : series) {
    if (x.size() != series.front().size() || x.size() < 2)
      throw std::invalid_argument("common_block_length: series of unequal or < 2 lengths");
    require_finite(x, "common_block_length");
    const bool constant = std::all_of(x.begin(), x.end(), [&](double v) { return v == x.front(); });
    if (!constant) tau = std::max(tau, integrated_autocorrelation_time(x, window_factor).tau);
  }
  return block_length_for(tau, series.front().size(), rule);
}

StationaryMean stationary_mean(const std::vector<double>& x, double window_factor,
                               const BlockLengthRule& rule) {
  if (x.size() < 2 * std::max<std::size_t>(rule.min_blocks, 1))
    throw std::invalid_argument("stationary_mean: " + std::to_string(x.size()) +
                                " samples, fewer than 2 x min_blocks");
  require_finite(x, "stationary_mean");
  if (!(window_factor > 0))
    throw std::invalid_argument("stationary_mean: window factor must be positive");
  StationaryMean out;
  out.count = x.size();
  out.mean = mean_of(x);
  out.variance = variance_about(x, out.mean);
  // A constant series has no correlation to measure: tau_int 1/2, error 0.
  if (out.variance > 0) out.tau = integrated_autocorrelation_time(x, window_factor);
  const double n = static_cast<double>(x.size());
  out.error = std::sqrt(2.0 * std::max(out.tau.tau, 0.5) * out.variance / n);
  out.blocks = block_average(x, block_length_for(out.tau.tau, x.size(), rule));
  out.blocks_long_enough =
      static_cast<double>(out.blocks.block_length) >= rule.tau_multiple * out.tau.tau;
  return out;
}

TransientCut transient_cut(const std::vector<double>& x) {
  require_finite(x, "transient_cut");
  constexpr std::size_t kBatch = 5;
  const std::size_t m = x.size() / kBatch;
  TransientCut out;
  if (m < 4) return out;
  std::vector<double> z(m, 0.0);
  for (std::size_t j = 0; j < m; ++j) {
    for (std::size_t t = j * kBatch; t < (j + 1) * kBatch; ++t) z[j] += x[t];
    z[j] /= kBatch;
  }
  // Welford's update from the end gives every suffix's mean and sum of squares stably.
  double suffix_mean = 0, suffix_squares = 0;
  double best = std::numeric_limits<double>::infinity();
  std::size_t best_d = 0;
  for (std::size_t d = m; d-- > 0;) {
    const double k = static_cast<double>(m - d);
    const double delta = z[d] - suffix_mean;
    suffix_mean += delta / k;
    suffix_squares += delta * (z[d] - suffix_mean);
    if (d > m / 2) continue;  // the last batches' scatter is too small by chance too often
    const double mser = suffix_squares / (k * k);
    if (mser <= best) {
      best = mser;
      best_d = d;
    }
  }
  out.mser_cut = best_d * kBatch;
  out.discarded = std::min(2 * out.mser_cut, x.size() / 2);
  // A minimum at the end of the range: the series still falls there.
  out.settled = best_d < m / 2 && 2 * out.mser_cut <= x.size() / 2;
  return out;
}

ReplicaMean combine_replicas(const std::vector<double>& means) {
  if (means.size() < 2) throw std::invalid_argument("combine_replicas: fewer than 2 replicas");
  require_finite(means, "combine_replicas");
  ReplicaMean out;
  out.count = means.size();
  const double r = static_cast<double>(means.size());
  out.mean.value = mean_of(means);
  const double sample_variance = variance_about(means, out.mean.value) * r / (r - 1.0);
  out.scatter_error = std::sqrt(sample_variance / r);
  out.internal_error = std::numeric_limits<double>::quiet_NaN();
  out.mean.error = out.scatter_error;
  return out;
}

ReplicaMean combine_replicas(const std::vector<double>& means, const std::vector<double>& errors) {
  if (means.size() < 2) throw std::invalid_argument("combine_replicas: fewer than 2 replicas");
  if (errors.size() != means.size())
    throw std::invalid_argument("combine_replicas: means and errors differ in size");
  require_finite(means, "combine_replicas");
  double weight_sum = 0, weighted_sum = 0;
  for (std::size_t i = 0; i < means.size(); ++i) {
    if (!(errors[i] > 0) || !std::isfinite(errors[i]))
      throw std::invalid_argument("combine_replicas: replica " + std::to_string(i) +
                                  " has an error that is not positive and finite");
    const double w = 1.0 / (errors[i] * errors[i]);
    weight_sum += w;
    weighted_sum += w * means[i];
  }
  ReplicaMean out;
  out.count = means.size();
  out.mean.value = weighted_sum / weight_sum;
  out.consistency.value = 0;
  for (std::size_t i = 0; i < means.size(); ++i) {
    const double pull = (means[i] - out.mean.value) / errors[i];
    out.consistency.value += pull * pull;
  }
  out.consistency.degrees_of_freedom = static_cast<int>(means.size()) - 1;
  out.internal_error = 1.0 / std::sqrt(weight_sum);
  out.scatter_error = out.internal_error * std::sqrt(out.consistency.per_dof());
  out.mean.error = std::max(out.internal_error, out.scatter_error);
  return out;
}

}  // namespace dstmd
