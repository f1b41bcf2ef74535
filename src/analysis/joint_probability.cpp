#include <dstmd/analysis/joint_probability.hpp>

#include <cmath>
#include <stdexcept>

namespace dstmd {
namespace {

// Per-snapshot fractions of the three events: [negative power, (ds-, gd+), (gd-, ds+)].
std::vector<std::vector<double>> snapshot_fractions(const std::vector<double>& couple,
                                                    const std::vector<double>& rate,
                                                    std::size_t per_snapshot,
                                                    NegativePowerCounts& counts) {
  const std::size_t snapshots = couple.size() / per_snapshot;
  std::vector<std::vector<double>> f(3, std::vector<double>(snapshots, 0.0));
  const double share = 1.0 / static_cast<double>(per_snapshot);
  for (std::size_t i = 0; i < couple.size(); ++i) {
    if (!std::isfinite(couple[i]) || !std::isfinite(rate[i]))
      throw std::invalid_argument("negative_power_probabilities: a value is not finite");
    const bool first = couple[i] < 0 && rate[i] > 0, second = rate[i] < 0 && couple[i] > 0;
    counts.couple_negative_rate_positive += first;
    counts.rate_negative_couple_positive += second;
    const std::size_t s = i / per_snapshot;
    f[1][s] += first ? share : 0.0;
    f[2][s] += second ? share : 0.0;
    f[0][s] += first || second ? share : 0.0;
  }
  counts.total = couple.size();
  counts.negative_power =
      counts.couple_negative_rate_positive + counts.rate_negative_couple_positive;
  return f;
}

Estimate probability(std::size_t count, std::size_t total, const std::vector<double>& fractions,
                     std::size_t block_length) {
  return {static_cast<double>(count) / static_cast<double>(total),
          block_average(fractions, block_length).error};
}

}  // namespace

NegativePowerProbabilities negative_power_probabilities(const std::vector<double>& couple_stress,
                                                        const std::vector<double>& shear_rate,
                                                        std::size_t samples_per_snapshot,
                                                        std::size_t snapshots_per_block,
                                                        const BlockLengthRule& rule) {
  if (couple_stress.size() != shear_rate.size())
    throw std::invalid_argument("negative_power_probabilities: the two series differ in size");
  if (samples_per_snapshot == 0 || couple_stress.size() % samples_per_snapshot != 0)
    throw std::invalid_argument(
        "negative_power_probabilities: the sample count is not a multiple of the samples per "
        "snapshot");
  NegativePowerProbabilities out;
  const std::vector<std::vector<double>> f =
      snapshot_fractions(couple_stress, shear_rate, samples_per_snapshot, out.counts);
  const std::size_t snapshots = f[0].size();
  if (snapshots < 2)
    throw std::invalid_argument("negative_power_probabilities: fewer than 2 blocks of snapshots");
  out.snapshots_per_block =
      snapshots_per_block > 0 ? snapshots_per_block : common_block_length(f, rule);
  out.block_count = snapshots / out.snapshots_per_block;
  if (out.block_count < 2)
    throw std::invalid_argument("negative_power_probabilities: fewer than 2 blocks of snapshots");
  const NegativePowerCounts& c = out.counts;
  out.negative_power = probability(c.negative_power, c.total, f[0], out.snapshots_per_block);
  out.couple_negative_rate_positive =
      probability(c.couple_negative_rate_positive, c.total, f[1], out.snapshots_per_block);
  out.rate_negative_couple_positive =
      probability(c.rate_negative_couple_positive, c.total, f[2], out.snapshots_per_block);
  return out;
}

}  // namespace dstmd
