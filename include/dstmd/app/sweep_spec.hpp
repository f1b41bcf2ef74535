// The [sweep] and [ensemble] tables of a profile (README "Sweeps", SPEC.md section 7).
//
// A sweep runs one system through stages of decreasing (or increasing) shear rate, each to
// a true strain `strain`, each starting from the previous stage's final state. An ensemble
// runs the same sweep for several members that differ in some profile keys (seed, phi, N,
// mu, ...), each member a sweep of its own in its own directory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dstmd {

struct SweepSpec {
  std::vector<double> rates;        ///< the stages' true strain rates, in order, all > 0
  double strain = 20.0;             ///< true strain of every stage (> 0)
  std::string directory;            ///< absolute: where the sweep's files go
  double checkpoint_minutes = 10.0;  ///< wall time between checkpoints (> 0)
};

/// One varied key: its dotted profile name and its values as TOML literals ("2", "0.81").
struct EnsembleAxis {
  std::string key;
  std::vector<std::string> values;
};

/// The members of an ensemble: the product of the axes (the first axis, in key order,
/// varies slowest) or, with combine = "list", member i takes value i of every axis.
struct EnsembleSpec {
  bool product = true;
  std::vector<EnsembleAxis> axes;

  std::size_t members() const;
  /// The (key, TOML literal) settings of member `index` (< members()).
  std::vector<std::pair<std::string, std::string>> member(std::size_t index) const;
};

/// The rates from `from` to `to` (both > 0), per_decade per decade, equally spaced in log
/// rate, both ends included; down when from > to. Throws std::invalid_argument (with the
/// nearest `to` that fits) unless per_decade * |log10(from / to)| is an integer.
std::vector<double> log_spaced_rates(double from, double to, double per_decade);

}  // namespace dstmd
