// A measured value with its error, and the goodness of a fit: the vocabulary of the
// statistics in this layer (time_series, fits, fluctuation_relation, joint_probability).
#pragma once

#include <limits>

namespace dstmd {

/// A value and its standard error: one standard deviation of the estimator, so that
/// [value - error, value + error] covers the truth about 68 % of the time when the
/// estimator is close to Gaussian. NaN where it cannot be estimated.
struct Estimate {
  double value = std::numeric_limits<double>::quiet_NaN();
  double error = std::numeric_limits<double>::quiet_NaN();
};

/// The chi-square of a fit (sum of squared weighted residuals) and its degrees of freedom
/// (points minus free parameters).
struct ChiSquare {
  double value = std::numeric_limits<double>::quiet_NaN();
  int degrees_of_freedom = 0;
  /// chi^2 / dof: near 1 when the model describes the data within their stated errors;
  /// NaN when dof <= 0.
  double per_dof() const {
    return degrees_of_freedom > 0 ? value / degrees_of_freedom
                                  : std::numeric_limits<double>::quiet_NaN();
  }
};

}  // namespace dstmd
