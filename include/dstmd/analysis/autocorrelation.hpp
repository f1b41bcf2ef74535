// Normalised autocorrelation function of a series, C(k) = c(k) / c(0), by lag in samples
// or on a uniform grid in strain: the torque autocorrelation C(dgamma) of SPEC.md section 6
// and the input of the integrated autocorrelation time (time_series.hpp).
//
// Usage:
//   std::vector<double> c = autocorrelation(torque, 40);          // C(0) = 1, C(1), ...
//   StrainCorrelation sc = autocorrelation_on_strain_grid(strain, torque, 1.0, 40.0);
#pragma once

#include <cstddef>
#include <vector>

namespace dstmd {

/// The divisor of the lag-k autocovariance c(k) = (1/D) sum_{t=0}^{n-1-k} y_t y_{t+k}.
enum class AutocovarianceDivisor {
  /// D = n: biased by the factor (1 - k/n), but positive semi-definite and of lower
  /// mean-square error; the estimator of Sokal's tau_int and of the Wiener–Khinchin theorem.
  n,
  /// D = n - k: unbiased for each k (up to the mean subtraction), noisy at large k.
  n_minus_lag,
};

struct AutocorrelationOptions {
  /// y_t = x_t - mean(x) (the usual definition). false: y_t = x_t, so that
  /// C(k) = <x_t x_{t+k}> / <x^2>, SPEC.md section 6's <T(g) T(g+dg)> / <T^2> as written;
  /// the two agree for a series of zero mean.
  bool subtract_mean = true;
  AutocovarianceDivisor divisor = AutocovarianceDivisor::n;
};

/// C(k) = c(k) / c(0) for k = 0 .. min(max_lag, n - 1), so C(0) = 1. Direct sums, cost
/// O(n max_lag). Throws std::invalid_argument for an empty series, a non-finite value, or
/// c(0) = 0 (a constant series after the mean subtraction).
std::vector<double> autocorrelation(const std::vector<double>& x, std::size_t max_lag,
                                    const AutocorrelationOptions& options = {});

/// C against a lag in strain (or any other increasing coordinate).
struct StrainCorrelation {
  std::vector<double> lag;          ///< k * spacing, k = 0, 1, ...
  std::vector<double> correlation;  ///< C(k * spacing), C(0) = 1
};

/// The series x(strain) linearly interpolated onto the grid strain[0] + j * spacing (up to
/// the last strain), then autocorrelation() of the gridded series up to max_lag / spacing
/// lags. Meant for records that are nearly uniform in strain (records at whole steps,
/// stages of another rate): interpolation smooths a series sampled much more coarsely
/// than its own oscillation. Assumes strain strictly increasing (throws
/// std::invalid_argument otherwise, or when the sizes differ, spacing <= 0, or the
/// series spans less than one spacing).
StrainCorrelation autocorrelation_on_strain_grid(const std::vector<double>& strain,
                                                 const std::vector<double>& x, double spacing,
                                                 double max_lag,
                                                 const AutocorrelationOptions& options = {});

}  // namespace dstmd
