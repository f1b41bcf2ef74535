#include "levenberg_marquardt.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dstmd::detail {
namespace {

double weighted_squares(const Eigen::VectorXd& residuals, const Eigen::VectorXd& weights) {
  return (residuals.array().square() * weights.array()).sum();
}

bool negligible_step(const Eigen::VectorXd& step, const Eigen::VectorXd& parameters) {
  for (Eigen::Index j = 0; j < step.size(); ++j)
    if (std::abs(step[j]) > 1e-10 * (std::abs(parameters[j]) + 1e-300)) return false;
  return true;
}

}  // namespace

Eigen::MatrixXd inverse_curvature(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& weights) {
  const Eigen::MatrixXd curvature = jacobian.transpose() * weights.asDiagonal() * jacobian;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(curvature);
  const auto p = curvature.rows();
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
      (ldlt.vectorD().array() <= 1e-14 * ldlt.vectorD().cwiseAbs().maxCoeff()).any())
    return Eigen::MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
  return ldlt.solve(Eigen::MatrixXd::Identity(p, p));
}

LeastSquaresSolution levenberg_marquardt(const ModelEvaluation& model, const Eigen::VectorXd& y,
                                         const Eigen::VectorXd& weights, Eigen::VectorXd start,
                                         int max_iterations) {
  LeastSquaresSolution out;
  Eigen::VectorXd values(y.size()), trial_values(y.size());
  Eigen::MatrixXd jacobian(y.size(), start.size()), trial_jacobian(y.size(), start.size());
  model(start, values, jacobian);
  double chi_square = weighted_squares(y - values, weights);
  double damping = 1e-3;
  for (out.iterations = 0; out.iterations < max_iterations; ++out.iterations) {
    const Eigen::MatrixXd curvature = jacobian.transpose() * weights.asDiagonal() * jacobian;
    const Eigen::VectorXd gradient = jacobian.transpose() * (weights.asDiagonal() * (y - values));
    // A floor keeps the damped matrix invertible when a parameter has no effect.
    const double floor = 1e-12 * curvature.diagonal().cwiseAbs().maxCoeff() + 1e-300;
    Eigen::MatrixXd damped = curvature;
    damped.diagonal() += damping * curvature.diagonal().cwiseMax(floor);
    const Eigen::VectorXd step = damped.ldlt().solve(gradient);
    const Eigen::VectorXd trial = start + step;
    model(trial, trial_values, trial_jacobian);
    const double trial_chi_square = weighted_squares(y - trial_values, weights);
    if (std::isfinite(trial_chi_square) && trial_chi_square <= chi_square) {
      start = trial;
      values.swap(trial_values);
      jacobian.swap(trial_jacobian);
      chi_square = trial_chi_square;
      damping = std::max(damping * 0.1, 1e-12);
      if (negligible_step(step, start)) {
        out.converged = true;
        break;
      }
    } else {
      damping *= 10.0;
      if (damping > 1e16) {  // no descent at any damping: the minimum, to rounding
        out.converged = true;
        break;
      }
    }
  }
  out.parameters = start;
  out.chi_square = chi_square;
  out.inverse_curvature = inverse_curvature(jacobian, weights);
  return out;
}

}  // namespace dstmd::detail
