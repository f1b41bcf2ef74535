#include <dstmd/analysis/fits.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "levenberg_marquardt.hpp"

namespace dstmd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Weights 1 / sigma^2 (ones without errors) after checking the data; the number of free
// parameters sets the points needed: one more than them to measure s^2 from the residuals.
Eigen::VectorXd checked_weights(const char* who, const std::vector<double>& x,
                                const std::vector<double>& y, const std::vector<double>& errors,
                                ErrorScale& scale, std::size_t parameters) {
  const std::string name(who);
  if (x.size() != y.size() || (!errors.empty() && errors.size() != y.size()))
    throw std::invalid_argument(name + ": x, y and errors differ in size");
  if (errors.empty()) scale = ErrorScale::from_residuals;
  const std::size_t needed = parameters + (scale == ErrorScale::from_residuals ? 1 : 0);
  if (y.size() < needed)
    throw std::invalid_argument(name + ": " + std::to_string(y.size()) + " points, " +
                                std::to_string(needed) + " needed");
  Eigen::VectorXd w = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(y.size()));
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw std::invalid_argument(name + ": point " + std::to_string(i) + " is not finite");
    if (errors.empty()) continue;
    if (!(errors[i] > 0) || !std::isfinite(errors[i]))
      throw std::invalid_argument(name + ": the error of point " + std::to_string(i) +
                                  " is not positive and finite");
    w[static_cast<Eigen::Index>(i)] = 1.0 / (errors[i] * errors[i]);
  }
  return w;
}

ChiSquare chi_square_of(double value, std::size_t points, std::size_t parameters) {
  return {value, static_cast<int>(points) - static_cast<int>(parameters)};
}

double error_scale(ErrorScale scale, const ChiSquare& chi) {
  return scale == ErrorScale::absolute ? 1.0 : chi.per_dof();
}

Eigen::VectorXd as_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

Estimate estimate(double value, double variance) { return {value, std::sqrt(variance)}; }

// --- Herschel–Bulkley in scaled units: y = a + b u^n, u = rate / rate_ref ----------------

void herschel_bulkley_model(const Eigen::VectorXd& u, const Eigen::VectorXd& p, Eigen::VectorXd& f,
                            Eigen::MatrixXd& j) {
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double un = std::pow(u[i], p[2]);
    f[i] = p[0] + p[1] * un;
    j(i, 0) = 1.0;
    j(i, 1) = un;
    j(i, 2) = p[1] * un * std::log(u[i]);
  }
}

// For a fixed exponent the model is linear in (a, b): the weighted 2 x 2 normal equations.
struct LinearPart {
  double a, b, chi_square;
};
LinearPart herschel_bulkley_linear_part(const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                                        const Eigen::VectorXd& w, double n) {
  const Eigen::ArrayXd un = u.array().pow(n);
  const double s = w.sum(), su = (w.array() * un).sum(), suu = (w.array() * un * un).sum();
  const double sy = (w.array() * y.array()).sum(), suy = (w.array() * un * y.array()).sum();
  const double det = s * suu - su * su;
  if (!(std::abs(det) > 0)) return {0, 0, std::numeric_limits<double>::infinity()};
  const double a = (suu * sy - su * suy) / det, b = (s * suy - su * sy) / det;
  const double chi = (w.array() * (y.array() - a - b * un).square()).sum();
  return {a, b, chi};
}

Eigen::VectorXd herschel_bulkley_start(const Eigen::VectorXd& u, const Eigen::VectorXd& y,
                                       const Eigen::VectorXd& w) {
  Eigen::VectorXd best(3);
  double best_chi = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= 249; ++k) {
    const double n = 0.02 + k * 0.02;
    const LinearPart part = herschel_bulkley_linear_part(u, y, w, n);
    if (part.chi_square < best_chi) {
      best_chi = part.chi_square;
      best << part.a, part.b, n;
    }
  }
  return best;
}

// --- damped cosine: f = exp(-x / r) cos(2 pi x / T), parameters (r[, T]) ----------------

void damped_cosine_model(const Eigen::VectorXd& x, double r, double period, bool free_period,
                         Eigen::VectorXd& f, Eigen::MatrixXd& j) {
  const double omega = 2.0 * kPi / period;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double decay = std::exp(-x[i] / r);
    f[i] = decay * std::cos(omega * x[i]);
    j(i, 0) = f[i] * x[i] / (r * r);
    if (free_period) j(i, 1) = decay * std::sin(omega * x[i]) * omega * x[i] / period;
  }
}

double damped_cosine_start(const Eigen::VectorXd& x, const Eigen::VectorXd& c,
                           const Eigen::VectorXd& w, double period) {
  const double reach = std::max(x.cwiseAbs().maxCoeff(), 1e-300);
  Eigen::VectorXd f(x.size());
  Eigen::MatrixXd j(x.size(), 1);
  double best_r = reach, best_chi = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= 100; ++k) {
    const double r = reach * std::pow(10.0, -3.0 + 0.05 * k);
    damped_cosine_model(x, r, period, false, f, j);
    const double chi = (w.array() * (c - f).array().square()).sum();
    if (chi < best_chi) {
      best_chi = chi;
      best_r = r;
    }
  }
  return best_r;
}

DampedCosineFit damped_cosine_fit(const char* who, const std::vector<double>& x_in,
                                  const std::vector<double>& c_in,
                                  const std::vector<double>& errors, ErrorScale scale,
                                  double period, bool free_period) {
  if (!(period > 0) || !std::isfinite(period))
    throw std::invalid_argument(std::string(who) + ": the period must be positive");
  const std::size_t parameters = free_period ? 2 : 1;
  const Eigen::VectorXd w = checked_weights(who, x_in, c_in, errors, scale, parameters);
  const Eigen::VectorXd x = as_vector(x_in), c = as_vector(c_in);
  Eigen::VectorXd start(parameters);
  start[0] = damped_cosine_start(x, c, w, period);
  if (free_period) start[1] = period;
  const auto model = [&](const Eigen::VectorXd& p, Eigen::VectorXd& f, Eigen::MatrixXd& j) {
    damped_cosine_model(x, p[0], free_period ? p[1] : period, free_period, f, j);
  };
  const detail::LeastSquaresSolution s = detail::levenberg_marquardt(model, c, w, start);
  DampedCosineFit out;
  out.chi_square = chi_square_of(s.chi_square, c.size(), parameters);
  const Eigen::MatrixXd cov = error_scale(scale, out.chi_square) * s.inverse_curvature;
  out.relaxation = estimate(s.parameters[0], cov(0, 0));
  out.period = free_period ? estimate(s.parameters[1], cov(1, 1)) : Estimate{period, 0.0};
  out.covariance_relaxation_period = free_period ? cov(0, 1) : 0.0;
  out.converged = s.converged;
  return out;
}

}  // namespace

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& y_errors, ErrorScale scale) {
  const Eigen::VectorXd data_w = checked_weights("fit_power_law", x, y, y_errors, scale, 2);
  const auto n = static_cast<Eigen::Index>(x.size());
  Eigen::VectorXd u(n), v(n), w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(x[i] > 0) || !(y[i] > 0))
      throw std::invalid_argument("fit_power_law: point " + std::to_string(i) +
                                  " has x <= 0 or y <= 0");
    u[i] = std::log(x[i]);
    v[i] = std::log(y[i]);
    w[i] = data_w[i] * y[i] * y[i];  // sigma(ln y) = sigma / y
  }
  // Centred on the weighted mean of ln x, slope and intercept there are uncorrelated.
  const double sw = w.sum(), u_mean = w.dot(u) / sw, v_mean = w.dot(v) / sw;
  const Eigen::VectorXd du = u.array() - u_mean;
  const double suu = (w.array() * du.array().square()).sum();
  if (!(suu > 0)) throw std::invalid_argument("fit_power_law: all x are equal");
  const double slope = (w.array() * du.array() * v.array()).sum() / suu;
  const double intercept = v_mean - slope * u_mean;
  PowerLawFit out;
  const Eigen::ArrayXd residual = v.array() - intercept - slope * u.array();
  out.chi_square = chi_square_of((w.array() * residual.square()).sum(), x.size(), 2);
  const double s2 = error_scale(scale, out.chi_square);
  out.exponent = estimate(slope, s2 / suu);
  out.log_amplitude = estimate(intercept, s2 * (1.0 / sw + u_mean * u_mean / suu));
  out.covariance_log_amplitude_exponent = -s2 * u_mean / suu;
  out.amplitude = {std::exp(intercept), std::exp(intercept) * out.log_amplitude.error};
  return out;
}

HerschelBulkleyFit fit_herschel_bulkley(const std::vector<double>& rate,
                                        const std::vector<double>& stress,
                                        const std::vector<double>& stress_errors,
                                        ErrorScale scale) {
  const Eigen::VectorXd data_w =
      checked_weights("fit_herschel_bulkley", rate, stress, stress_errors, scale, 3);
  const auto n = static_cast<Eigen::Index>(rate.size());
  double log_rate_sum = 0, stress_ref = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(rate[i] > 0))
      throw std::invalid_argument("fit_herschel_bulkley: rate " + std::to_string(i) +
                                  " is not positive");
    log_rate_sum += std::log(rate[i]);
    stress_ref = std::max(stress_ref, std::abs(stress[i]));
  }
  if (!(stress_ref > 0)) stress_ref = 1.0;
  const double rate_ref = std::exp(log_rate_sum / static_cast<double>(n));
  Eigen::VectorXd u(n), y(n), w(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    u[i] = rate[i] / rate_ref;
    y[i] = stress[i] / stress_ref;
    w[i] = data_w[i] * stress_ref * stress_ref;
  }
  const auto model = [&](const Eigen::VectorXd& p, Eigen::VectorXd& f, Eigen::MatrixXd& j) {
    herschel_bulkley_model(u, p, f, j);
  };
  const detail::LeastSquaresSolution s =
      detail::levenberg_marquardt(model, y, w, herschel_bulkley_start(u, y, w));
  HerschelBulkleyFit out;
  out.chi_square = chi_square_of(s.chi_square, rate.size(), 3);
  // Back to the caller's units: sigma_y = a S, k = b S R^-n, n = n (S, R the scales).
  const double a = s.parameters[0], b = s.parameters[1], e = s.parameters[2];
  const double k_scale = stress_ref * std::pow(rate_ref, -e);
  Eigen::Matrix3d t = Eigen::Matrix3d::Zero();
  t(0, 0) = stress_ref;
  t(1, 1) = k_scale;
  t(1, 2) = -b * k_scale * std::log(rate_ref);
  t(2, 2) = 1.0;
  const Eigen::Matrix3d cov =
      error_scale(scale, out.chi_square) * t * s.inverse_curvature * t.transpose();
  out.yield_stress = estimate(a * stress_ref, cov(0, 0));
  out.consistency = estimate(b * k_scale, cov(1, 1));
  out.exponent = estimate(e, cov(2, 2));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.covariance[r][c] = cov(r, c);
  out.converged = s.converged;
  return out;
}

DampedCosineFit fit_damped_cosine(const std::vector<double>& x, const std::vector<double>& c,
                                  const std::vector<double>& c_errors, ErrorScale scale,
                                  double period) {
  return damped_cosine_fit("fit_damped_cosine", x, c, c_errors, scale, period, false);
}

DampedCosineFit fit_damped_cosine_free_period(const std::vector<double>& x,
                                              const std::vector<double>& c,
                                              const std::vector<double>& c_errors, ErrorScale scale,
                                              double period_guess) {
  return damped_cosine_fit("fit_damped_cosine_free_period", x, c, c_errors, scale, period_guess,
                           true);
}

OriginLineFit fit_through_origin(const std::vector<double>& x, const std::vector<double>& y,
                                 const std::vector<double>& y_errors, ErrorScale scale) {
  const Eigen::VectorXd w = checked_weights("fit_through_origin", x, y, y_errors, scale, 1);
  const Eigen::VectorXd xv = as_vector(x), yv = as_vector(y);
  const double sxx = (w.array() * xv.array().square()).sum();
  if (!(sxx > 0)) throw std::invalid_argument("fit_through_origin: all x are 0");
  const double slope = (w.array() * xv.array() * yv.array()).sum() / sxx;
  OriginLineFit out;
  out.chi_square =
      chi_square_of((w.array() * (yv - slope * xv).array().square()).sum(), x.size(), 1);
  out.slope = estimate(slope, error_scale(scale, out.chi_square) / sxx);
  return out;
}

}  // namespace dstmd
