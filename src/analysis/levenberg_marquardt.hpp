// Weighted nonlinear least squares by Levenberg–Marquardt with Marquardt's scaling (the
// damping proportional to diag(J^T W J), so parameters of very different size are damped
// alike). Private to the analysis layer: the fits (fits.cpp) hand it their models.
#pragma once

#include <Eigen/Dense>

#include <functional>

namespace dstmd::detail {

/// The model's values f_i(p) at every data point and its Jacobian df_i / dp_j.
using ModelEvaluation = std::function<void(const Eigen::VectorXd& parameters,
                                           Eigen::VectorXd& values, Eigen::MatrixXd& jacobian)>;

struct LeastSquaresSolution {
  Eigen::VectorXd parameters;
  /// (J^T W J)^-1 at the solution: the covariance when the weights are 1 / sigma^2 of
  /// correct errors; NaN when J^T W J is singular (a parameter the data do not fix).
  Eigen::MatrixXd inverse_curvature;
  double chi_square = 0;  ///< sum_i w_i (y_i - f_i)^2
  bool converged = false;
  int iterations = 0;
};

/// Minimises sum_i w_i (y_i - f_i(p))^2 from `start`. Converged: a step that changes no
/// parameter by more than 1e-10 of its size, or no step that lowers chi^2 at any damping
/// (a minimum to rounding). Stops after max_iterations accepted-or-rejected steps. A model
/// that returns non-finite values at a trial point just rejects that step.
LeastSquaresSolution levenberg_marquardt(const ModelEvaluation& model, const Eigen::VectorXd& y,
                                         const Eigen::VectorXd& weights, Eigen::VectorXd start,
                                         int max_iterations = 500);

/// (J^T W J)^-1, NaN-filled when the matrix is not positive definite.
Eigen::MatrixXd inverse_curvature(const Eigen::MatrixXd& jacobian, const Eigen::VectorXd& weights);

}  // namespace dstmd::detail
