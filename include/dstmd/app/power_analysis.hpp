// `dstmd analyze DIR`, the local power (SPEC.md section 5): from the strip profiles of every
// finished stage, per rate, the fluctuation relation of p = p_n + p_t (1/beta = T_e / tau_e
// with its block-bootstrap error over snapshots, and the linearity of ln P(p)/P(-p)) and the
// probabilities of negative tangential power, P(p_t < 0) = P(delta_sigma < 0, gd > 0) +
// P(gd < 0, delta_sigma > 0), with block errors. The local shear rate is the least-squares
// estimator (shear_rate_lsq, power_*_lsq of the strips file). Snapshots of the transient are
// discarded by the rule of the flow curve applied to the per-snapshot mean of p. Replicas
// (members differing only in system.seed) are combined as weighted means.
#pragma once

#include <cstddef>
#include <ostream>
#include <string>
#include <vector>

#include <dstmd/analysis/estimate.hpp>

namespace dstmd {

struct PowerPoint {
  double rate = 0;
  std::size_t replicas = 0;
  std::size_t snapshots = 0;  ///< after the transient (the smallest over replicas)
  std::size_t strips = 0;
  Estimate inverse_beta;      ///< T_e / tau_e
  double linearity_per_dof = 0;  ///< chi^2 / dof of the line (the largest over replicas)
  std::size_t bins = 0;          ///< bin pairs fitted (the smallest over replicas)
  Estimate negative_power, couple_negative_rate_positive, rate_negative_couple_positive;
};

struct PowerCurve {
  std::string label;
  std::vector<PowerPoint> points;  ///< ascending rate
  std::vector<std::string> notes;
};

/// The local-power analysis of DIR (a sweep or an ensemble); stages without a strips file
/// are skipped with a note.
std::vector<PowerCurve> analyze_local_power(const std::string& dir);

void write_power_csv(const std::string& path, const std::vector<PowerCurve>& curves);
void write_power_report(std::ostream& out, const std::vector<PowerCurve>& curves);

}  // namespace dstmd
