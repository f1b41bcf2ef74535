// A histogram in bins mirrored about 0, for comparing P(p) with P(-p) (the fluctuation
// relation, fluctuation_relation.hpp) and for the PDF of the local power (SPEC.md section 5).
#pragma once

#include <cstddef>
#include <vector>

namespace dstmd {

/// Bin k >= 0 on the positive side is [k w, (k+1) w), its mirror on the negative side
/// (-(k+1) w, -k w]: both have the centre +-(k + 1/2) w. An exact 0 belongs to neither side
/// (counted in zeros); |p| >= bins w is counted in overflow.
class SymmetricHistogram {
 public:
  /// Throws std::invalid_argument for a width that is not positive and finite.
  SymmetricHistogram(double bin_width, std::size_t bins_per_side);

  /// Throws std::invalid_argument for a non-finite sample (a NaN would vanish silently).
  void add(double p);
  /// Adds the counts of a histogram with the same binning (throws std::invalid_argument
  /// otherwise).
  SymmetricHistogram& operator+=(const SymmetricHistogram& other);

  double bin_width() const { return width_; }
  std::size_t bins_per_side() const { return positive_.size(); }
  /// |centre| of bin k, (k + 1/2) w.
  double centre(std::size_t k) const { return (static_cast<double>(k) + 0.5) * width_; }
  std::size_t positive(std::size_t k) const { return positive_[k]; }
  std::size_t negative(std::size_t k) const { return negative_[k]; }
  std::size_t zeros() const { return zeros_; }
  std::size_t overflow() const { return overflow_; }
  /// Every sample added: the bins, the zeros and the overflow.
  std::size_t total() const { return total_; }
  /// The PDF estimate count / (total w) at +centre(k) and -centre(k).
  double density_positive(std::size_t k) const;
  double density_negative(std::size_t k) const;

 private:
  double width_;
  std::vector<std::size_t> positive_, negative_;
  std::size_t zeros_ = 0, overflow_ = 0, total_ = 0;
};

/// All samples in bins of the given width, enough bins per side that nothing overflows.
/// Throws std::invalid_argument for a non-finite sample or width, or when that takes more
/// than 10^7 bins per side (a width far too small for the largest sample).
SymmetricHistogram symmetric_histogram(const std::vector<double>& samples, double bin_width);

/// Freedman–Diaconis width 2 IQR n^(-1/3) of the samples (type-7 quartiles): about s / 5
/// for 2000 Gaussian samples of sd s, where binning shifts ln P(p)/P(-p) by ~w^2 / (12 s^2)
/// of the slope. Throws std::invalid_argument for fewer than 2 samples or IQR = 0.
double freedman_diaconis_width(const std::vector<double>& samples);

}  // namespace dstmd
