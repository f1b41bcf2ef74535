// `dstmd analyze DIR`, the flow curve (SPEC.md sections 4 and 7): from the observables of
// every stage of a sweep, or of every member of an ensemble, the stationary means against
// the shear rate with honest errors, the thickening located, and the branch laws fitted.
//
// Per stage (one member): the transient is discarded by the rule of analysis/time_series.hpp
// (twice the MSER-5 cut of the sigma_xy series, the same cut for every quantity); each
// quantity's mean has the larger of its two errors (integrated autocorrelation time, and
// blocks of 10 tau_int). Members that differ only in system.seed are replicas: their stage
// means are combined (weighted, the error raised by the Birge ratio when they disagree:
// one run's errors underestimate the scatter between runs). Members that differ in other
// keys (phi, N, mu) make separate flow curves.
//
// The thickening: the adjacent pair of rates where sigma_xy / rate^2 jumps up the most
// (analysis/flow_curve.hpp); if that jump exceeds kJumpFactor, a Bagnold power law is fitted
// below it and Herschel–Bulkley above it (analysis/fits.hpp), else one power law to all.
#pragma once

#include <cstddef>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <dstmd/analysis/estimate.hpp>
#include <dstmd/analysis/fits.hpp>
#include <dstmd/analysis/flow_curve.hpp>

namespace dstmd {

/// The quantities of a flow curve, by the names the CSV and the report use: derived from the
/// observables columns (analysis/observables.hpp).
const std::vector<std::string>& flow_curve_quantities();

/// One rate of one flow curve.
struct FlowPoint {
  double rate = 0;
  std::size_t replicas = 0;
  std::size_t samples = 0;    ///< records used per replica (the smallest)
  std::size_t discarded = 0;  ///< records discarded as transient (the largest)
  bool settled = true;        ///< every replica's transient rule found a stationary part
  double tau_int = 0;         ///< of sigma_xy, in records (the largest over replicas)
  std::vector<Estimate> values;  ///< in flow_curve_quantities() order
  /// Of sigma_xy over the replicas (NaN for one replica).
  ChiSquare replica_consistency;
};

struct FlowCurve {
  std::string label;  ///< the members' settings other than the seed ("" for a sweep)
  std::vector<std::string> members;  ///< directories
  std::vector<FlowPoint> points;     ///< ascending rate
  std::optional<StressJump> jump;
  bool discontinuous = false;        ///< the jump exceeds kJumpFactor
  std::optional<PowerLawFit> bagnold;            ///< below the jump (or all points)
  std::optional<HerschelBulkleyFit> herschel_bulkley;  ///< above the jump
  std::vector<std::string> notes;    ///< what could not be fitted, and why
};

/// sigma / rate^2 must jump by more than this for the thickening to count as discontinuous
/// (the paper: a stress jump of more than 10x; a continuous thickening changes the
/// Bagnold ratio smoothly over many rates).
inline constexpr double kJumpFactor = 3.0;

/// The flow curves of DIR (a sweep directory or an ensemble directory): finished stages
/// only. Throws InputError naming DIR, or the file, when it holds no sweep or unreadable
/// observables.
std::vector<FlowCurve> analyze_flow_curves(const std::string& dir);

/// flow_curve.csv: one row per (curve, rate), each quantity's mean and error.
void write_flow_curve_csv(const std::string& path, const std::vector<FlowCurve>& curves);
/// The markdown report: tables, fits, the located thickening, the rules used.
void write_flow_curve_report(std::ostream& out, const std::string& dir,
                             const std::vector<FlowCurve>& curves);

}  // namespace dstmd
