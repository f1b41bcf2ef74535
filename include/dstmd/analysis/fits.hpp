// Least-squares fits of the paper's analyses, each with parameter errors and a chi-square:
// a power law (Bagnold exponent, gamma_rel against rate), Herschel–Bulkley above the
// transition, the damped cosine of the torque autocorrelation (SPEC.md section 6) and a
// line through the origin (the fluctuation-relation slope).
//
// Every fit takes data errors sigma_i (empty: equal unknown errors, weights 1) and
// minimises chi^2 = sum_i (y_i - f_i)^2 / sigma_i^2. Parameter errors come from the
// curvature at the minimum, covariance = s^2 (J^T W J)^-1 with W = diag(1 / sigma^2) and
// J the model's Jacobian; s^2 depends on the ErrorScale below.
//
// Usage:
//   PowerLawFit bagnold = fit_power_law(rates, stress, stress_errors);  // exponent ~ 2
//   HerschelBulkleyFit hb = fit_herschel_bulkley(rates, stress, stress_errors);
//   DampedCosineFit torque = fit_damped_cosine(lags, correlation);     // gamma_rel
#pragma once

#include <array>
#include <vector>

#include <dstmd/analysis/estimate.hpp>

namespace dstmd {

/// s^2 in covariance = s^2 (J^T W J)^-1.
enum class ErrorScale {
  /// s^2 = chi^2 / dof: the stated errors are taken as relative weights and their scale is
  /// measured from the residuals (scipy's curve_fit default). A parameter's error then
  /// follows Student's t with dof degrees of freedom. Always used when no errors are given.
  from_residuals,
  /// s^2 = 1: the stated errors are trusted as absolute; chi^2 / dof checks them.
  absolute,
};

// --- power law ------------------------------------------------------------------------

/// y = a x^n, fitted as the straight line ln y = ln a + n ln x by weighted least squares
/// with sigma(ln y_i) = sigma_i / y_i (first order in the relative error).
struct PowerLawFit {
  Estimate exponent;       ///< n
  Estimate log_amplitude;  ///< ln a
  Estimate amplitude;      ///< a, with the first-order error a sigma(ln a)
  /// cov(ln a, n): strongly negative unless the x are centred on 1; needed for an error
  /// band of the line.
  double covariance_log_amplitude_exponent = 0;
  ChiSquare chi_square;  ///< in ln y, dof = points - 2
};

/// Requires >= 3 points with x > 0, y > 0 and errors > 0, all finite (>= 2 with
/// ErrorScale::absolute); throws std::invalid_argument otherwise.
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& y_errors = {},
                          ErrorScale scale = ErrorScale::from_residuals);

// --- Herschel–Bulkley ---------------------------------------------------------------------

/// sigma = sigma_y + k gd^n by Levenberg–Marquardt, started from the best n of a grid
/// over 0.02 .. 5 with (sigma_y, k) solved linearly for each n, so no starting guess is
/// needed. Rates and stresses are scaled internally by their typical sizes (geometric
/// mean of the rates, largest stress) so that J^T W J is well conditioned; the results
/// and covariance are in the caller's units.
struct HerschelBulkleyFit {
  Estimate yield_stress;  ///< sigma_y
  Estimate consistency;   ///< k
  Estimate exponent;      ///< n
  /// Covariance of (sigma_y, k, n), row-major; NaN when the data do not fix all three.
  std::array<std::array<double, 3>, 3> covariance{};
  ChiSquare chi_square;  ///< dof = points - 3
  bool converged = false;
};

/// Requires >= 4 points (>= 3 with ErrorScale::absolute) with rate > 0, errors > 0, all
/// finite; throws std::invalid_argument otherwise. Nothing constrains the signs: a
/// negative sigma_y says the data show no yield stress.
HerschelBulkleyFit fit_herschel_bulkley(const std::vector<double>& rate,
                                        const std::vector<double>& stress,
                                        const std::vector<double>& stress_errors = {},
                                        ErrorScale scale = ErrorScale::from_residuals);

// --- damped cosine ----------------------------------------------------------------------

/// C(x) = exp(-x / x_rel) cos(2 pi x / period) by Levenberg–Marquardt, started from the
/// best x_rel of a logarithmic grid over 1e-3 .. 1e2 times the largest x. The paper's
/// torque autocorrelation has period 2 (cos(pi dgamma), dgamma in small diameters).
struct DampedCosineFit {
  Estimate relaxation;                      ///< x_rel
  Estimate period;                          ///< the fitted period, or the fixed one with error 0
  double covariance_relaxation_period = 0;  ///< 0 when the period is fixed
  ChiSquare chi_square;                     ///< dof = points - free parameters
  bool converged = false;
};

/// The period fixed (2: exp(-x/x_rel) cos(pi x)), x_rel free. C(0) = 1 by normalisation
/// carries no information and has no error: leave lag 0 out when passing errors. On a grid
/// of integer x (snapshots every delta_gamma = 1) cos(pi x) = (-1)^x, so only x_rel is
/// determined. Requires >= 2 points (>= 1 with ErrorScale::absolute), finite values,
/// errors > 0; throws std::invalid_argument otherwise.
DampedCosineFit fit_damped_cosine(const std::vector<double>& x, const std::vector<double>& c,
                                  const std::vector<double>& c_errors = {},
                                  ErrorScale scale = ErrorScale::from_residuals,
                                  double period = 2.0);

/// x_rel and the period both free, the period started at period_guess. Needs x sampled
/// finer than half a period (on a grid of spacing 1 a period 2 is aliased with 2/3, 2/5,
/// ...: the fit finds the alias nearest the guess). Requires >= 3 points (>= 2 absolute).
DampedCosineFit fit_damped_cosine_free_period(const std::vector<double>& x,
                                              const std::vector<double>& c,
                                              const std::vector<double>& c_errors = {},
                                              ErrorScale scale = ErrorScale::from_residuals,
                                              double period_guess = 2.0);

// --- line through the origin -----------------------------------------------------------------

/// y = b x by weighted least squares: b = sum w x y / sum w x^2, var(b) = s^2 / sum w x^2.
struct OriginLineFit {
  Estimate slope;        ///< b
  ChiSquare chi_square;  ///< sum w (y - b x)^2, dof = points - 1
};

/// Requires >= 1 point (>= 2 with from_residuals) and sum x^2 > 0, finite values, errors
/// > 0; throws std::invalid_argument otherwise. Default ErrorScale::absolute: this fit is
/// used where the errors are known (Poisson counts) and chi^2 tests the model (without
/// errors the scale is from_residuals, as everywhere).
OriginLineFit fit_through_origin(const std::vector<double>& x, const std::vector<double>& y,
                                 const std::vector<double>& y_errors = {},
                                 ErrorScale scale = ErrorScale::absolute);

}  // namespace dstmd
