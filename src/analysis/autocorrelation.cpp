#include <dstmd/analysis/autocorrelation.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dstmd {
namespace {

std::vector<double> deviations(const std::vector<double>& x, bool subtract_mean) {
  double mean = 0;
  for (double v : x) {
    if (!std::isfinite(v)) throw std::invalid_argument("autocorrelation: a value is not finite");
    mean += v;
  }
  mean = subtract_mean ? mean / static_cast<double>(x.size()) : 0.0;
  std::vector<double> y(x.size());
  for (std::size_t t = 0; t < x.size(); ++t) y[t] = x[t] - mean;
  return y;
}

double lag_sum(const std::vector<double>& y, std::size_t lag) {
  double s = 0;
  for (std::size_t t = 0; t + lag < y.size(); ++t) s += y[t] * y[t + lag];
  return s;
}

// The series at grid point g, interpolated linearly between the bracketing records.
std::vector<double> on_uniform_grid(const std::vector<double>& strain, const std::vector<double>& x,
                                    double spacing) {
  const double span = strain.back() - strain.front();
  // The relative slack keeps a last record at a whole number of spacings on the grid.
  const auto points = static_cast<std::size_t>(std::floor(span / spacing * (1 + 1e-12))) + 1;
  std::vector<double> gridded(points);
  std::size_t i = 0;
  for (std::size_t j = 0; j < points; ++j) {
    const double g = std::min(strain.front() + static_cast<double>(j) * spacing, strain.back());
    while (i + 2 < strain.size() && strain[i + 1] < g) ++i;
    const double f = (g - strain[i]) / (strain[i + 1] - strain[i]);
    gridded[j] = x[i] + f * (x[i + 1] - x[i]);
  }
  return gridded;
}

}  // namespace

std::vector<double> autocorrelation(const std::vector<double>& x, std::size_t max_lag,
                                    const AutocorrelationOptions& options) {
  if (x.empty()) throw std::invalid_argument("autocorrelation: empty series");
  const std::vector<double> y = deviations(x, options.subtract_mean);
  const double c0 = lag_sum(y, 0);
  if (!(c0 > 0))
    throw std::invalid_argument("autocorrelation: the series has no variance (c(0) = 0)");
  const std::size_t lags = std::min(max_lag, x.size() - 1);
  const double n = static_cast<double>(x.size());
  std::vector<double> c(lags + 1);
  for (std::size_t k = 0; k <= lags; ++k) {
    // With the divisor n - k, c(0) keeps the divisor n, so the ratio gains n / (n - k).
    const double scale =
        options.divisor == AutocovarianceDivisor::n ? 1.0 : n / (n - static_cast<double>(k));
    c[k] = lag_sum(y, k) / c0 * scale;
  }
  c[0] = 1.0;
  return c;
}

StrainCorrelation autocorrelation_on_strain_grid(const std::vector<double>& strain,
                                                 const std::vector<double>& x, double spacing,
                                                 double max_lag,
                                                 const AutocorrelationOptions& options) {
  if (strain.size() != x.size())
    throw std::invalid_argument("autocorrelation_on_strain_grid: strain and series differ in size");
  if (!(spacing > 0) || !std::isfinite(spacing))
    throw std::invalid_argument("autocorrelation_on_strain_grid: spacing must be positive");
  for (std::size_t i = 1; i < strain.size(); ++i)
    if (!(strain[i] > strain[i - 1]))
      throw std::invalid_argument(
          "autocorrelation_on_strain_grid: strain not strictly increasing at " + std::to_string(i));
  if (strain.size() < 2 || strain.back() - strain.front() < spacing)
    throw std::invalid_argument(
        "autocorrelation_on_strain_grid: the series spans less than one spacing");
  const std::vector<double> gridded = on_uniform_grid(strain, x, spacing);
  const auto lags =
      static_cast<std::size_t>(std::floor(std::max(max_lag, 0.0) / spacing * (1 + 1e-12)));
  StrainCorrelation out;
  out.correlation = autocorrelation(gridded, lags, options);
  for (std::size_t k = 0; k < out.correlation.size(); ++k)
    out.lag.push_back(static_cast<double>(k) * spacing);
  return out;
}

}  // namespace dstmd
