#include <dstmd/analysis/symmetric_histogram.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dstmd {
namespace {

// Type-7 quantile (linear between order statistics) of sorted values.
double quantile_of_sorted(const std::vector<double>& sorted, double q) {
  const double h = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

SymmetricHistogram::SymmetricHistogram(double bin_width, std::size_t bins_per_side)
    : width_(bin_width), positive_(bins_per_side, 0), negative_(bins_per_side, 0) {
  if (!(bin_width > 0) || !std::isfinite(bin_width))
    throw std::invalid_argument("SymmetricHistogram: bin width must be positive and finite");
}

void SymmetricHistogram::add(double p) {
  if (!std::isfinite(p)) throw std::invalid_argument("SymmetricHistogram: a sample is not finite");
  ++total_;
  if (p == 0) {
    ++zeros_;
    return;
  }
  const double bin = std::floor(std::abs(p) / width_);
  if (!(bin < static_cast<double>(positive_.size()))) {
    ++overflow_;
    return;
  }
  ++(p > 0 ? positive_ : negative_)[static_cast<std::size_t>(bin)];
}

SymmetricHistogram& SymmetricHistogram::operator+=(const SymmetricHistogram& other) {
  if (other.width_ != width_ || other.positive_.size() != positive_.size())
    throw std::invalid_argument("SymmetricHistogram: adding a histogram of another binning");
  for (std::size_t k = 0; k < positive_.size(); ++k) {
    positive_[k] += other.positive_[k];
    negative_[k] += other.negative_[k];
  }
  zeros_ += other.zeros_;
  overflow_ += other.overflow_;
  total_ += other.total_;
  return *this;
}

double SymmetricHistogram::density_positive(std::size_t k) const {
  return static_cast<double>(positive_[k]) / (static_cast<double>(total_) * width_);
}

double SymmetricHistogram::density_negative(std::size_t k) const {
  return static_cast<double>(negative_[k]) / (static_cast<double>(total_) * width_);
}

SymmetricHistogram symmetric_histogram(const std::vector<double>& samples, double bin_width) {
  double largest = 0;
  for (double p : samples) {
    if (!std::isfinite(p))
      throw std::invalid_argument("symmetric_histogram: a sample is not finite");
    largest = std::max(largest, std::abs(p));
  }
  if (!(bin_width > 0) || !std::isfinite(bin_width))
    throw std::invalid_argument("symmetric_histogram: bin width must be positive and finite");
  const double bins = std::floor(largest / bin_width) + 1;
  if (!(bins <= 1e7))
    throw std::invalid_argument(
        "symmetric_histogram: more than 10^7 bins per side for the largest sample");
  SymmetricHistogram h(bin_width, static_cast<std::size_t>(bins));
  for (double p : samples) h.add(p);
  return h;
}

double freedman_diaconis_width(const std::vector<double>& samples) {
  if (samples.size() < 2)
    throw std::invalid_argument("freedman_diaconis_width: fewer than 2 samples");
  std::vector<double> sorted = samples;
  std::sort(sorted.begin(), sorted.end());
  const double iqr = quantile_of_sorted(sorted, 0.75) - quantile_of_sorted(sorted, 0.25);
  if (!(iqr > 0) || !std::isfinite(iqr))
    throw std::invalid_argument(
        "freedman_diaconis_width: the interquartile range is 0 or not finite");
  return 2.0 * iqr * std::pow(static_cast<double>(samples.size()), -1.0 / 3.0);
}

}  // namespace dstmd
