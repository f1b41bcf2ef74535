#include <dstmd/app/sweep_spec.hpp>

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace dstmd {

std::size_t EnsembleSpec::members() const {
  if (axes.empty()) return 0;
  if (!product) return axes.front().values.size();
  std::size_t n = 1;
  for (const auto& a : axes) n *= a.values.size();
  return n;
}

std::vector<std::pair<std::string, std::string>> EnsembleSpec::member(std::size_t index) const {
  if (index >= members()) throw std::out_of_range("ensemble member index out of range");
  std::vector<std::pair<std::string, std::string>> settings;
  if (!product) {
    for (const auto& a : axes) settings.emplace_back(a.key, a.values[index]);
    return settings;
  }
  // Mixed radix with the last axis fastest.
  std::vector<std::size_t> digit(axes.size());
  for (std::size_t k = axes.size(); k-- > 0;) {
    digit[k] = index % axes[k].values.size();
    index /= axes[k].values.size();
  }
  for (std::size_t k = 0; k < axes.size(); ++k)
    settings.emplace_back(axes[k].key, axes[k].values[digit[k]]);
  return settings;
}

std::vector<double> log_spaced_rates(double from, double to, double per_decade) {
  if (!(from > 0) || !(to > 0) || !(per_decade > 0) || !std::isfinite(from) ||
      !std::isfinite(to) || !std::isfinite(per_decade))
    throw std::invalid_argument("from, to and per_decade must be finite and > 0");
  const double decades = std::log10(from / to);  // > 0 for a down-sweep
  const double intervals = std::fabs(decades) * per_decade;
  const double k = std::round(intervals);
  if (std::fabs(intervals - k) > 1e-6 * std::fmax(1.0, k)) {
    const double sign = decades >= 0 ? -1.0 : 1.0;
    const double lower = from * std::pow(10.0, sign * std::floor(intervals) / per_decade);
    const double upper = from * std::pow(10.0, sign * std::ceil(intervals) / per_decade);
    throw std::invalid_argument(fmt::format(
        "from = {:g} to to = {:g} is {:.6g} steps of 1/{:g} decade, not a whole number: "
        "choose to = {:.6g} or {:.6g}, or another per_decade",
        from, to, intervals, per_decade, lower, upper));
  }
  std::vector<double> rates;
  const double sign = decades >= 0 ? -1.0 : 1.0;
  const auto n = static_cast<std::size_t>(k);
  for (std::size_t i = 0; i <= n; ++i)
    rates.push_back(i == 0 ? from
                    : i == n ? to
                             : from * std::pow(10.0, sign * static_cast<double>(i) / per_decade));
  return rates;
}

}  // namespace dstmd
