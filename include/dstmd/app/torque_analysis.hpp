// `dstmd analyze DIR`, the mean torque (SPEC.md section 6): per finished stage the
// autocorrelation C(dgamma) = <T(g) T(g + dgamma)> / <T^2> of the mean torque T of the
// observables against the paper's gamma (true strain Ly / d_small), fitted by
// exp(-dgamma / gamma_rel) cos(pi dgamma) over lags up to kMaxLagGamma (analysis/fits.hpp),
// then gamma_rel against the rate as a power law (the paper: exponent 1.59 below gd_c).
// The transient is the flow curve's (the sigma_xy series); replicas are combined weighted.
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <dstmd/analysis/estimate.hpp>
#include <dstmd/analysis/fits.hpp>

namespace dstmd {

inline constexpr double kMaxLagGamma = 10.0;

struct TorquePoint {
  double rate = 0;
  std::size_t replicas = 0;
  double spacing_gamma = 0;   ///< between records
  Estimate relaxation;        ///< gamma_rel
  double fit_per_dof = 0;     ///< chi^2 / dof of the damped cosine (the largest)
  bool converged = true;      ///< every replica's fit converged
  /// converged, gamma_rel above the record spacing and known to better than 50 %: only
  /// such points enter the power law (a correlation gone within one record is not fitted).
  bool resolved = false;
  std::vector<double> lag, correlation;  ///< C of the first replica, for figures
};

struct TorqueCurve {
  std::string label;
  std::vector<TorquePoint> points;
  std::optional<PowerLawFit> relaxation_law;  ///< gamma_rel = a rate^n over converged points
  std::vector<std::string> notes;
};

std::vector<TorqueCurve> analyze_torque(const std::string& dir);
void write_torque_csv(const std::string& path, const std::vector<TorqueCurve>& curves);
void write_torque_report(std::ostream& out, const std::vector<TorqueCurve>& curves);

}  // namespace dstmd
