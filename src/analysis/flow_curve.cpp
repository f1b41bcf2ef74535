#include <dstmd/analysis/flow_curve.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace dstmd {
namespace {

void check_flow_curve(const std::vector<double>& rate, const std::vector<double>& stress,
                      const std::vector<double>& errors) {
  if (rate.size() != stress.size() || (!errors.empty() && errors.size() != rate.size()))
    throw std::invalid_argument("locate_stress_jump: rates, stresses and errors differ in size");
  if (rate.size() < 2) throw std::invalid_argument("locate_stress_jump: fewer than 2 rates");
  for (std::size_t i = 0; i < rate.size(); ++i) {
    const bool bad_error = !errors.empty() && (!(errors[i] >= 0) || !std::isfinite(errors[i]));
    if (!(rate[i] > 0) || !(stress[i] > 0) || !std::isfinite(rate[i]) ||
        !std::isfinite(stress[i]) || bad_error)
      throw std::invalid_argument("locate_stress_jump: point " + std::to_string(i) +
                                  " needs a positive finite rate and stress and error >= 0");
  }
}

}  // namespace

StressJump locate_stress_jump(const std::vector<double>& rate, const std::vector<double>& stress,
                              const std::vector<double>& stress_errors) {
  check_flow_curve(rate, stress, stress_errors);
  std::vector<std::size_t> order(rate.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return rate[a] < rate[b]; });
  StressJump out;
  double largest = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k + 1 < order.size(); ++k) {
    const std::size_t b = order[k], a = order[k + 1];
    if (!(rate[a] > rate[b])) throw std::invalid_argument("locate_stress_jump: two equal rates");
    // Logarithms: sigma / gd^2 spans many decades across a sweep.
    const double jump = std::log(stress[a] / stress[b]) - 2.0 * std::log(rate[a] / rate[b]);
    if (jump > largest) {
      largest = jump;
      out.below = b;
      out.above = a;
    }
  }
  out.rate_below = rate[out.below];
  out.rate_above = rate[out.above];
  out.critical_rate = std::sqrt(out.rate_below * out.rate_above);
  const double ratio = stress[out.above] / stress[out.below];
  double relative = std::numeric_limits<double>::quiet_NaN();
  if (!stress_errors.empty())
    relative = std::hypot(stress_errors[out.below] / stress[out.below],
                          stress_errors[out.above] / stress[out.above]);
  out.stress_ratio = {ratio, ratio * relative};
  return out;
}

}  // namespace dstmd
