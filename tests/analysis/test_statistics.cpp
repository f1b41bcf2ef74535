// The statistics of `dstmd analyze` against known answers: the integrated autocorrelation
// time, block averages and the transient rule on AR(1) series; replica combination; the
// power-law, Herschel–Bulkley, damped-cosine and origin-line fits; the fluctuation relation
// on distributions with an exactly linear ln P(p)/P(-p) and its block bootstrap; the
// negative-power probabilities against the orthant probabilities of a bivariate normal;
// the autocorrelation function; the stress jump of a flow curve.
//
// Coverage tests repeat an estimate over fixed seeds and count how often the 1-sigma
// interval holds the truth. With S seeds the rate's sd is sqrt(c (1 - c) / S) (0.015 at
// S = 1000); the bounds are 3.5 sd around the expected rate, which is 68.27 % for a
// Gaussian estimate with a known scale and P(|t_dof| < 1) where the scale is estimated from
// dof residuals. Each prints what it measured ("[ measured ]").
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <vector>

#include <dstmd/analysis/autocorrelation.hpp>
#include <dstmd/analysis/fits.hpp>
#include <dstmd/analysis/flow_curve.hpp>
#include <dstmd/analysis/fluctuation_relation.hpp>
#include <dstmd/analysis/joint_probability.hpp>
#include <dstmd/analysis/symmetric_histogram.hpp>
#include <dstmd/analysis/time_series.hpp>

#include "support/test_support.hpp"

namespace dstmd {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kOneSigma = 0.6826894921370859;  // P(|Z| < 1)

// --- generators and exact answers -------------------------------------------------------

// Gaussian numbers by Box–Muller on SplitMix (fully specified, unlike <random>).
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : bits_{seed} {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double radius = std::sqrt(-2.0 * std::log(1.0 - bits_.uniform()));
    const double angle = 2.0 * kPi * bits_.uniform();
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }
  double uniform() { return bits_.uniform(); }

 private:
  test::SplitMix bits_;
  double spare_ = 0;
  bool has_spare_ = false;
};

std::uint64_t seed_of(int test, int k) {
  return 0x5EEDull * 1000003ull + static_cast<std::uint64_t>(test) * 100000ull +
         static_cast<std::uint64_t>(k);
}

// x_t = phi x_{t-1} + e_t, e ~ N(0, 1), started in the stationary law N(0, 1/(1 - phi^2)).
std::vector<double> ar1(double phi, std::size_t n, Normal& normal) {
  std::vector<double> x(n);
  x[0] = normal() / std::sqrt(1.0 - phi * phi);
  for (std::size_t t = 1; t < n; ++t) x[t] = phi * x[t - 1] + normal();
  return x;
}

double ar1_tau_int(double phi) { return (1.0 + phi) / (2.0 * (1.0 - phi)); }

// var(mean of n) of the AR(1) series, exactly: (var / n^2) sum_{|k|<n} (n - |k|) phi^|k|.
double ar1_variance_of_mean(double phi, std::size_t n_samples) {
  const double n = static_cast<double>(n_samples), var = 1.0 / (1.0 - phi * phi);
  const double sum = (1.0 + phi) / (1.0 - phi) -
                     2.0 * phi * (1.0 - std::pow(phi, n)) / (n * (1.0 - phi) * (1.0 - phi));
  return var / n * sum;
}

// Simpson's rule on [a, b] with an even number of intervals.
double integrate(const std::function<double(double)>& f, double a, double b, int intervals = 4000) {
  const double h = (b - a) / intervals;
  double s = f(a) + f(b);
  for (int i = 1; i < intervals; ++i) s += (i % 2 ? 4.0 : 2.0) * f(a + i * h);
  return s * h / 3.0;
}

// P(|T| < bound) for Student's t with dof degrees of freedom.
double student_t_within(int dof, double bound) {
  const double nu = dof;
  const double norm =
      std::exp(std::lgamma((nu + 1) / 2) - std::lgamma(nu / 2)) / std::sqrt(nu * kPi);
  return integrate([&](double t) { return norm * std::pow(1 + t * t / nu, -(nu + 1) / 2); },
                   -bound, bound);
}
double student_t_within_one(int dof) { return student_t_within(dof, 1.0); }

double chi_square_pdf(double q, int dof) {
  if (q <= 0) return 0;
  const double k = dof / 2.0;
  return std::exp((k - 1) * std::log(q) - q / 2 - k * std::log(2.0) - std::lgamma(k));
}

void print_measured(const char* what, double value, double expected) {
  std::printf("[ measured ] %-60s %.4f (expected %.4f)\n", what, value, expected);
}

struct Coverage {
  int inside = 0, total = 0;
  void count(double estimate, double error, double truth) {
    inside += std::abs(estimate - truth) <= error;
    ++total;
  }
  void count_interval(double lower, double upper, double truth) {
    inside += lower <= truth && truth <= upper;
    ++total;
  }
  double rate() const { return static_cast<double>(inside) / total; }
  // Prints the rate and expects it within 3.5 binomial sd of `expected`.
  void expect(const char* what, double expected) const {
    print_measured(what, rate(), expected);
    EXPECT_NEAR(rate(), expected, 3.5 * std::sqrt(expected * (1 - expected) / total)) << what;
  }
};

// --- integrated autocorrelation time, block averages ------------------------------------------

constexpr double kPhi = 0.8;           // tau_int = 4.5
constexpr std::size_t kSeries = 2000;  // 444 tau_int
constexpr int kSeeds = 1000;

TEST(StatisticsAutocorrelationTime, Ar1EstimateMatchesTheExactTauAndItsStatedError) {
  double sum = 0, squares = 0, stated = 0;
  for (int k = 0; k < kSeeds; ++k) {
    Normal normal(seed_of(1, k));
    const IntegratedAutocorrelationTime tau =
        integrated_autocorrelation_time(ar1(kPhi, kSeries, normal));
    ASSERT_TRUE(tau.window_found);
    ASSERT_TRUE(tau.reliable);
    EXPECT_GE(static_cast<double>(tau.window), 6.0 * tau.tau);
    sum += tau.tau;
    squares += tau.tau * tau.tau;
    stated += tau.error;
  }
  const double mean = sum / kSeeds, sd = std::sqrt(squares / kSeeds - mean * mean);
  print_measured("AR(1) phi 0.8, n 2000: mean tau_int over the seeds", mean, ar1_tau_int(kPhi));
  print_measured("AR(1): sd of tau_int over the seeds / mean stated error", sd / (stated / kSeeds),
                 1.0);
  // The estimator is biased low by O(M tau / n) (mean subtraction, window): a few % here.
  EXPECT_NEAR(mean, ar1_tau_int(kPhi), 0.04 * ar1_tau_int(kPhi));
  // The Madras–Sokal error is an asymptotic formula: on the safe side here (~0.8).
  EXPECT_GT(sd / (stated / kSeeds), 0.6);
  EXPECT_LT(sd / (stated / kSeeds), 1.1);
}

TEST(StatisticsAutocorrelationTime, IndependentSamplesHaveOneHalf) {
  double sum = 0;
  for (int k = 0; k < 100; ++k) {
    Normal normal(seed_of(2, k));
    sum += integrated_autocorrelation_time(ar1(0.0, kSeries, normal)).tau;
  }
  EXPECT_NEAR(sum / 100, 0.5, 0.02);
  EXPECT_THROW(integrated_autocorrelation_time({1.0}), std::invalid_argument);
  EXPECT_THROW(integrated_autocorrelation_time({1.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(integrated_autocorrelation_time({1.0, NAN, 2.0}), std::invalid_argument);
}

TEST(StatisticsStationaryMean, ErrorsOfAr1MatchTheExactVarianceOfTheMeanAndCover) {
  const double exact = ar1_variance_of_mean(kPhi, kSeries);
  Coverage tau_coverage, block_coverage;
  double tau_variance = 0, block_variance = 0, means = 0, means_squared = 0;
  for (int k = 0; k < kSeeds; ++k) {
    Normal normal(seed_of(3, k));
    const StationaryMean m = stationary_mean(ar1(kPhi, kSeries, normal));
    ASSERT_EQ(m.blocks.block_length, static_cast<std::size_t>(std::ceil(10 * m.tau.tau)));
    ASSERT_GE(m.blocks.block_count, 10u);  // BlockLengthRule::min_blocks
    ASSERT_TRUE(m.blocks_long_enough);
    tau_coverage.count(m.mean, m.error, 0.0);
    block_coverage.count(m.blocks.mean, m.blocks.error, 0.0);
    tau_variance += m.error * m.error / kSeeds;
    block_variance += m.blocks.error * m.blocks.error / kSeeds;
    means += m.mean / kSeeds;
    means_squared += m.mean * m.mean / kSeeds;
  }
  print_measured("AR(1): mean of error^2 (tau_int) / exact var(mean)", tau_variance / exact, 1.0);
  print_measured("AR(1): mean of error^2 (blocks of 10 tau_int) / exact", block_variance / exact,
                 1.0 - ar1_tau_int(kPhi) / 45.0);
  print_measured("AR(1): variance of the means over the seeds / exact",
                 (means_squared - means * means) / exact, 1.0);
  // Blocks of b samples miss ~tau_int / b of the variance (BlockLengthRule).
  EXPECT_NEAR(tau_variance / exact, 1.0, 0.06);
  EXPECT_NEAR(block_variance / exact, 1.0 - ar1_tau_int(kPhi) / 45.0, 0.06);
  // The seeds' own scatter: chi-square with 1000 dof, relative sd 4.5 %.
  EXPECT_NEAR((means_squared - means * means) / exact, 1.0, 0.16);
  tau_coverage.expect("AR(1): coverage of mean +- error (tau_int)", kOneSigma);
  // The block error has ~43 dof and misses tau_int / b of the variance.
  block_coverage.expect("AR(1): coverage of mean +- error (blocks; t_43 within 0.95)",
                        student_t_within(43, std::sqrt(1.0 - ar1_tau_int(kPhi) / 45.0)));
}

TEST(StatisticsBlockAverage, KnownAnswerLeavesTheOldestSamplesOut) {
  // 7 samples in blocks of 2: the first (oldest) is left out; block means 1.5, 3.5, 5.5.
  const BlockAverage b = block_average({100.0, 1, 2, 3, 4, 5, 6}, 2);
  EXPECT_EQ(b.block_count, 3u);
  EXPECT_DOUBLE_EQ(b.mean, 3.5);
  EXPECT_DOUBLE_EQ(b.error, 2.0 / std::sqrt(3.0));  // sd 2 of the block means
  EXPECT_DOUBLE_EQ(b.error_of_error, b.error / 2.0);
  EXPECT_THROW(block_average({1.0, 2, 3}, 2), std::invalid_argument);
  EXPECT_THROW(block_average({1.0, 2, 3}, 0), std::invalid_argument);
}

TEST(StatisticsBlockAverage, BlockingCurveRisesFromTheNaiveErrorToThePlateau) {
  const double exact = ar1_variance_of_mean(kPhi, kSeries);
  constexpr int seeds = 200;
  double naive = 0, plateau = 0;
  for (int k = 0; k < seeds; ++k) {
    Normal normal(seed_of(4, k));
    const std::vector<BlockAverage> curve = blocking_curve(ar1(kPhi, kSeries, normal));
    ASSERT_EQ(curve.size(), 10u);  // lengths 1 .. 512 (3 blocks)
    EXPECT_EQ(curve[7].block_length, 128u);
    naive += curve[0].error * curve[0].error / seeds;
    plateau += curve[7].error * curve[7].error / seeds;  // 15 blocks of 28 tau_int
  }
  // Level 0 is the naive error of independent samples: var / n = exact / (2 tau_int).
  print_measured("blocking curve: level 0 error^2 x 2 tau_int / exact",
                 naive * 2.0 * ar1_tau_int(kPhi) / exact, 1.0);
  print_measured("blocking curve: blocks of 128, error^2 / exact", plateau / exact,
                 1.0 - ar1_tau_int(kPhi) / 128.0);
  EXPECT_NEAR(naive * 2.0 * ar1_tau_int(kPhi) / exact, 1.0, 0.05);
  EXPECT_NEAR(plateau / exact, 1.0 - ar1_tau_int(kPhi) / 128.0, 0.09);  // 14 dof per seed
}

TEST(StatisticsBlockAverage, BlockLengthIsTenTauIntWithAtLeastTenBlocks) {
  EXPECT_EQ(block_length_for(4.5, 2000), 45u);
  EXPECT_EQ(block_length_for(4.5, 300), 30u);  // 45 would leave 6 blocks
  EXPECT_EQ(block_length_for(0.1, 2000), 5u);  // tau_int below 1/2 counts as 1/2
  EXPECT_EQ(block_length_for(100.0, 50), 5u);
  EXPECT_EQ(block_length_for(1.0, 5), 1u);
  EXPECT_EQ(block_length_for(4.5, 2000, {4.0, 10}), 18u);
  // A series too short for blocks of 10 tau_int says so.
  Normal normal(seed_of(5, 0));
  const StationaryMean m = stationary_mean(ar1(0.95, 300, normal));
  EXPECT_FALSE(m.blocks_long_enough);
  EXPECT_EQ(m.blocks.block_count, 10u);
  EXPECT_THROW(stationary_mean(std::vector<double>(19, 1.0)), std::invalid_argument);
  const StationaryMean constant = stationary_mean(std::vector<double>(40, 2.5));
  EXPECT_EQ(constant.mean, 2.5);
  EXPECT_EQ(constant.error, 0.0);
  EXPECT_EQ(constant.blocks.error, 0.0);
}

// --- the transient --------------------------------------------------------------------------

// AR(1) phi 0.5 (sd 1.15) of n = 5000 samples plus amplitude exp(-t / decay): over the seeds,
// the bias the transient leaves in the kept mean, the kept fraction, and whether the kept
// mean +- its error covers the stationary mean 0.
void expect_transient_removed(double amplitude, double decay, double least_kept, int test) {
  constexpr std::size_t n = 5000;
  constexpr int seeds = 1000;
  double mean_bias = 0, largest_bias = 0, kept = 0;
  Coverage coverage;
  for (int k = 0; k < seeds; ++k) {
    Normal normal(seed_of(test, k));
    std::vector<double> x = ar1(0.5, n, normal);
    for (std::size_t t = 0; t < n; ++t)
      x[t] += amplitude * std::exp(-static_cast<double>(t) / decay);
    const TransientCut cut = transient_cut(x);
    ASSERT_TRUE(cut.settled);
    ASSERT_EQ(cut.discarded, 2 * cut.mser_cut);
    const StationaryMean m = stationary_mean({x.begin() + cut.discarded, x.end()});
    double bias = 0;  // what the transient still adds to the kept mean
    for (std::size_t t = cut.discarded; t < n; ++t)
      bias += amplitude * std::exp(-static_cast<double>(t) / decay);
    bias /= static_cast<double>(n - cut.discarded) * m.error;
    mean_bias += bias / seeds;
    largest_bias = std::max(largest_bias, bias);
    kept += static_cast<double>(n - cut.discarded) / (n * seeds);
    coverage.count(m.mean, m.error, 0.0);
  }
  std::printf(
      "[ measured ] transient %.0f exp(-t/%.0f): kept %.3f, bias left %.3f error (largest %.3f)\n",
      amplitude, decay, kept, mean_bias, largest_bias);
  EXPECT_LT(mean_bias, 0.3);
  EXPECT_LT(largest_bias, 1.0);
  EXPECT_GT(kept, least_kept);
  coverage.expect("  coverage of the kept mean +- error", kOneSigma);
}

TEST(StatisticsTransient, TransientCutRemovesAFastExponentialTransient) {
  // 10 sd decaying over 2 % of the series: MSER-5 alone leaves ~0.6 errors of bias.
  expect_transient_removed(10.0, 100.0, 0.88, 6);
}

TEST(StatisticsTransient, TransientCutRemovesASlowExponentialTransient) {
  // Decaying over 6 % of the series: MSER-5 alone leaves ~2 errors of bias (coverage 25 %).
  expect_transient_removed(10.0, 300.0, 0.65, 24);
}

TEST(StatisticsTransient, TransientCutKeepsAStationarySeriesNearlyWhole) {
  double discarded = 0;
  int settled = 0;
  for (int k = 0; k < 100; ++k) {
    Normal normal(seed_of(7, k));
    const TransientCut cut = transient_cut(ar1(0.5, 5000, normal));
    discarded += static_cast<double>(cut.discarded) / (5000 * 100.0);
    settled += cut.settled;
  }
  print_measured("doubled MSER-5 on a stationary AR(1): mean fraction discarded", discarded, 0.0);
  EXPECT_LT(discarded, 0.05);
  EXPECT_GE(settled, 95);
  // A series that drifts all along has not settled; nor has one mostly transient.
  std::vector<double> drift(1000), slow(1000);
  for (std::size_t t = 0; t < drift.size(); ++t) {
    drift[t] = -static_cast<double>(t);
    slow[t] = 100.0 * std::exp(-static_cast<double>(t) / 300.0) + (t % 2 ? 0.1 : -0.1);
  }
  EXPECT_FALSE(transient_cut(drift).settled);
  EXPECT_LE(transient_cut(drift).discarded, 500u);
  EXPECT_FALSE(transient_cut(slow).settled);
  EXPECT_FALSE(transient_cut({1.0, 2.0, 3.0}).settled);
  EXPECT_EQ(transient_cut({1.0, 2.0, 3.0}).discarded, 0u);
}

// --- replicas -----------------------------------------------------------------------------

TEST(StatisticsReplicas, KnownAnswers) {
  const ReplicaMean plain = combine_replicas({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(plain.mean.value, 2.5);
  EXPECT_DOUBLE_EQ(plain.mean.error, std::sqrt(5.0 / 3.0) / 2.0);  // sd sqrt(5/3), R = 4
  EXPECT_TRUE(std::isnan(plain.internal_error));

  const ReplicaMean apart = combine_replicas({1.0, 3.0}, {1.0, 1.0});  // 2 errors apart
  EXPECT_DOUBLE_EQ(apart.mean.value, 2.0);
  EXPECT_DOUBLE_EQ(apart.internal_error, 1.0 / std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(apart.consistency.value, 2.0);
  EXPECT_EQ(apart.consistency.degrees_of_freedom, 1);
  EXPECT_DOUBLE_EQ(apart.mean.error, 1.0);  // scatter: internal x sqrt(chi^2 / dof)

  const ReplicaMean close = combine_replicas({1.0, 3.0}, {1.0, 2.0});  // weights 1, 1/4
  EXPECT_DOUBLE_EQ(close.mean.value, 1.4);
  EXPECT_DOUBLE_EQ(close.consistency.value, 0.8);
  EXPECT_DOUBLE_EQ(close.mean.error, close.internal_error);  // chi^2 / dof < 1: internal
  EXPECT_DOUBLE_EQ(close.internal_error, 1.0 / std::sqrt(1.25));

  EXPECT_THROW(combine_replicas({1.0}), std::invalid_argument);
  EXPECT_THROW(combine_replicas({1.0, 2.0}, {1.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(combine_replicas({1.0, 2.0}, {1.0}), std::invalid_argument);
}

// R replicas of a quantity with spread 1 reporting `stated` errors; the coverage of the
// combined mean +- error over many seeds.
struct ReplicaTrial {
  Coverage plain, weighted, internal;
  double mean_chi_square_per_dof;
};
ReplicaTrial replica_trial(int test, int replicas, double stated, int seeds) {
  Coverage plain, weighted, internal;
  double chi = 0;
  for (int k = 0; k < seeds; ++k) {
    Normal normal(seed_of(test, k));
    std::vector<double> means(replicas), errors(replicas, stated);
    for (double& m : means) m = normal();
    const ReplicaMean p = combine_replicas(means), w = combine_replicas(means, errors);
    plain.count(p.mean.value, p.mean.error, 0.0);
    weighted.count(w.mean.value, w.mean.error, 0.0);
    internal.count(w.mean.value, w.internal_error, 0.0);
    chi += w.consistency.per_dof() / seeds;
  }
  return {plain, weighted, internal, chi};
}

TEST(StatisticsReplicas, ConsistentReplicasCoverAtTheirNominalRate) {
  const ReplicaTrial t = replica_trial(8, 8, 1.0, 2000);
  // With right errors the mean is N(0, 1/R), independent of chi^2 (7 dof): the quoted
  // max(1, sqrt(chi^2/7)) x internal error covers with E[P(|Z| < max(1, sqrt(Q/7)))].
  const double birge = integrate(
      [](double q) {
        return chi_square_pdf(q, 7) * std::erf(std::max(1.0, std::sqrt(q / 7)) / std::sqrt(2.0));
      },
      0.0, 80.0);
  print_measured("8 consistent replicas: mean chi^2 / dof", t.mean_chi_square_per_dof, 1.0);
  EXPECT_NEAR(t.mean_chi_square_per_dof, 1.0, 0.06);  // sd sqrt(2/7) / sqrt(2000)
  t.plain.expect("8 consistent replicas: coverage, plain mean (t_7)", student_t_within_one(7));
  t.weighted.expect("8 consistent replicas: coverage, weighted with the Birge rule", birge);
  t.internal.expect("8 consistent replicas: coverage, internal error", kOneSigma);
}

TEST(StatisticsReplicas, ReplicasThatUnderstateTheirErrorsGetTheScatterError) {
  // Each replica claims an error 6 times too small (the two runs, 6 block errors
  // apart): chi^2 / dof ~ 36, and the quoted error becomes the scatter error.
  const ReplicaTrial t = replica_trial(9, 8, 1.0 / 6.0, 2000);
  print_measured("8 replicas, errors 6x too small: mean chi^2 / dof", t.mean_chi_square_per_dof,
                 36.0);
  EXPECT_NEAR(t.mean_chi_square_per_dof, 36.0, 36.0 * 0.06);
  t.weighted.expect("8 replicas, errors 6x too small: coverage, quoted (t_7)",
                    student_t_within_one(7));
  t.internal.expect("8 replicas, errors 6x too small: coverage, internal",
                    std::erf(1.0 / 6.0 / std::sqrt(2.0)));
}

// --- fits -------------------------------------------------------------------------------

std::vector<double> log_spaced(double first, double last, int points) {
  std::vector<double> x(points);
  for (int i = 0; i < points; ++i)
    x[i] = first * std::pow(last / first, static_cast<double>(i) / (points - 1));
  return x;
}

TEST(StatisticsPowerLawFit, ExactDataGiveTheExactParameters) {
  const std::vector<double> x = log_spaced(1e-6, 1e-4, 9);
  std::vector<double> y;
  for (double v : x) y.push_back(3.0e4 * std::pow(v, 1.59));
  const PowerLawFit f = fit_power_law(x, y);
  EXPECT_NEAR(f.exponent.value, 1.59, 1e-12);
  EXPECT_NEAR(f.amplitude.value / 3.0e4, 1.0, 1e-10);
  EXPECT_LT(f.chi_square.value, 1e-20);
  EXPECT_EQ(f.chi_square.degrees_of_freedom, 7);
  EXPECT_THROW(fit_power_law({1.0, 2.0}, {1.0, 2.0}), std::invalid_argument);  // no dof
  EXPECT_THROW(fit_power_law({1.0, 2.0, -3.0}, {1.0, 2.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(fit_power_law({1.0, 2.0, 3.0}, {1.0, 2.0, 3.0}, {1.0, 1.0}), std::invalid_argument);
}

TEST(StatisticsPowerLawFit, RecoversParametersWithinErrorsThatCoverAtTheNominalRate) {
  // Bagnold y = a x^2 on 12 rates, 5 % log-normal noise with its exact sigma(ln y) = 0.05.
  const std::vector<double> x = log_spaced(1e-6, 1e-5, 12);
  const double a = 2.0e3, n = 2.0, noise = 0.05;
  Coverage absolute_n, absolute_a, residual_n, residual_a;
  double mean_n = 0;
  for (int k = 0; k < 2000; ++k) {
    Normal normal(seed_of(10, k));
    std::vector<double> y, e;
    for (double v : x) {
      y.push_back(a * std::pow(v, n) * std::exp(noise * normal()));
      e.push_back(noise * y.back());
    }
    const PowerLawFit abs_fit = fit_power_law(x, y, e, ErrorScale::absolute);
    const PowerLawFit res_fit = fit_power_law(x, y, e, ErrorScale::from_residuals);
    absolute_n.count(abs_fit.exponent.value, abs_fit.exponent.error, n);
    absolute_a.count(abs_fit.log_amplitude.value, abs_fit.log_amplitude.error, std::log(a));
    residual_n.count(res_fit.exponent.value, res_fit.exponent.error, n);
    residual_a.count(res_fit.log_amplitude.value, res_fit.log_amplitude.error, std::log(a));
    mean_n += abs_fit.exponent.value / 2000;
  }
  const double t10 = student_t_within_one(10);
  EXPECT_NEAR(mean_n, n, 0.005);  // sd of one fit ~0.05, of the mean over the seeds 0.0016
  absolute_n.expect("power law: coverage of n, absolute errors", kOneSigma);
  absolute_a.expect("power law: coverage of ln a, absolute errors", kOneSigma);
  residual_n.expect("power law: coverage of n, errors from residuals (t_10)", t10);
  residual_a.expect("power law: coverage of ln a, errors from residuals (t_10)", t10);
}

// Above the transition: sigma = 1e-3 + 0.5 gd^0.8 on 10 rates from 1e-5 to 1e-4.
constexpr double kYield = 1e-3, kConsistency = 0.5, kHbExponent = 0.8;
double herschel_bulkley(double gd) { return kYield + kConsistency * std::pow(gd, kHbExponent); }

TEST(StatisticsHerschelBulkleyFit, ExactDataGiveTheExactParameters) {
  const std::vector<double> rate = log_spaced(1e-5, 1e-4, 10);
  std::vector<double> stress;
  for (double gd : rate) stress.push_back(herschel_bulkley(gd));
  const HerschelBulkleyFit f = fit_herschel_bulkley(rate, stress);
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.yield_stress.value / kYield, 1.0, 1e-7);
  EXPECT_NEAR(f.consistency.value / kConsistency, 1.0, 1e-7);
  EXPECT_NEAR(f.exponent.value, kHbExponent, 1e-8);
  EXPECT_EQ(f.chi_square.degrees_of_freedom, 7);
}

TEST(StatisticsHerschelBulkleyFit, RecoversParametersWithinErrorsThatCoverAtTheNominalRate) {
  const std::vector<double> rate = log_spaced(1e-5, 1e-4, 10);
  Coverage yield, consistency, exponent, yield_absolute;
  for (int k = 0; k < 2000; ++k) {
    Normal normal(seed_of(11, k));
    std::vector<double> stress, errors;
    for (double gd : rate) {
      errors.push_back(0.005 * herschel_bulkley(gd));  // 0.5 % errors
      stress.push_back(herschel_bulkley(gd) + errors.back() * normal());
    }
    const HerschelBulkleyFit f = fit_herschel_bulkley(rate, stress, errors);
    ASSERT_TRUE(f.converged) << k;
    yield.count(f.yield_stress.value, f.yield_stress.error, kYield);
    consistency.count(f.consistency.value, f.consistency.error, kConsistency);
    exponent.count(f.exponent.value, f.exponent.error, kHbExponent);
    const HerschelBulkleyFit a = fit_herschel_bulkley(rate, stress, errors, ErrorScale::absolute);
    yield_absolute.count(a.yield_stress.value, a.yield_stress.error, kYield);
  }
  const double t7 = student_t_within_one(7);
  yield.expect("Herschel-Bulkley: coverage of sigma_y (t_7)", t7);
  consistency.expect("Herschel-Bulkley: coverage of k (t_7)", t7);
  exponent.expect("Herschel-Bulkley: coverage of n (t_7)", t7);
  yield_absolute.expect("Herschel-Bulkley: coverage of sigma_y, absolute errors", kOneSigma);
}

double damped_cosine(double x, double relaxation, double period) {
  return std::exp(-x / relaxation) * std::cos(2.0 * kPi * x / period);
}

TEST(StatisticsDampedCosineFit, ExactDataGiveTheExactRelaxation) {
  std::vector<double> x, c;
  for (int i = 1; i <= 30; ++i) {
    x.push_back(0.25 * i);
    c.push_back(damped_cosine(x.back(), 3.0, 2.0));
  }
  const DampedCosineFit fixed = fit_damped_cosine(x, c);
  EXPECT_TRUE(fixed.converged);
  EXPECT_NEAR(fixed.relaxation.value, 3.0, 1e-9);
  EXPECT_EQ(fixed.period.value, 2.0);
  EXPECT_EQ(fixed.period.error, 0.0);
  const DampedCosineFit free =
      fit_damped_cosine_free_period(x, c, {}, ErrorScale::from_residuals, 1.8);
  EXPECT_NEAR(free.relaxation.value, 3.0, 1e-9);
  EXPECT_NEAR(free.period.value, 2.0, 1e-10);
}

TEST(StatisticsDampedCosineFit, RecoversTheRelaxationWithinErrorsThatCover) {
  // C on lags 0.25 .. 10 (snapshots finer than the period), and on whole lags 1 .. 15
  // (the paper's delta_gamma = 1, where cos(pi x) = (-1)^x), noise 0.02.
  constexpr double relaxation = 3.0, noise = 0.02;
  constexpr int seeds = 1000;
  Coverage fine_fixed, fine_free_rel, fine_free_period, whole;
  for (int k = 0; k < seeds; ++k) {
    Normal normal(seed_of(12, k));
    std::vector<double> x, c, e, xw, cw;
    for (int i = 1; i <= 40; ++i) {
      x.push_back(0.25 * i);
      c.push_back(damped_cosine(x.back(), relaxation, 2.0) + noise * normal());
      e.push_back(noise);
    }
    for (int i = 1; i <= 15; ++i) {
      xw.push_back(i);
      cw.push_back(damped_cosine(i, relaxation, 2.0) + noise * normal());
    }
    const DampedCosineFit f = fit_damped_cosine(x, c, e, ErrorScale::absolute);
    fine_fixed.count(f.relaxation.value, f.relaxation.error, relaxation);
    const DampedCosineFit g = fit_damped_cosine_free_period(x, c, e, ErrorScale::absolute);
    ASSERT_TRUE(g.converged);
    fine_free_rel.count(g.relaxation.value, g.relaxation.error, relaxation);
    fine_free_period.count(g.period.value, g.period.error, 2.0);
    const DampedCosineFit h = fit_damped_cosine(xw, cw);
    whole.count(h.relaxation.value, h.relaxation.error, relaxation);
  }
  fine_fixed.expect("damped cosine, lags 0.25..10: coverage of x_rel", kOneSigma);
  fine_free_rel.expect("damped cosine, free period: coverage of x_rel", kOneSigma);
  fine_free_period.expect("damped cosine, free period: coverage of the period", kOneSigma);
  whole.expect("damped cosine, whole lags 1..15: coverage of x_rel (t_14)",
               student_t_within_one(14));
}

TEST(StatisticsOriginLineFit, KnownAnswer) {
  // Weights 100, 100, 25: b = 1462.5 / 725, var(b) = 1 / 725.
  const OriginLineFit f = fit_through_origin({1, 2, 3}, {2, 4.1, 5.9}, {0.1, 0.1, 0.2});
  EXPECT_DOUBLE_EQ(f.slope.value, 1462.5 / 725.0);
  EXPECT_DOUBLE_EQ(f.slope.error, 1.0 / std::sqrt(725.0));
  EXPECT_NEAR(f.chi_square.value, 1.0344827586206788, 1e-12);
  EXPECT_EQ(f.chi_square.degrees_of_freedom, 2);
  const OriginLineFit scaled =
      fit_through_origin({1, 2, 3}, {2, 4.1, 5.9}, {0.1, 0.1, 0.2}, ErrorScale::from_residuals);
  EXPECT_NEAR(scaled.slope.error, std::sqrt(1.0344827586206788 / 2 / 725.0), 1e-14);
  EXPECT_THROW(fit_through_origin({0.0, 0.0}, {1.0, 2.0}, {1.0, 1.0}), std::invalid_argument);
}

// --- fluctuation relation -------------------------------------------------------------------

TEST(StatisticsSymmetricHistogram, MirroredBinsZerosAndOverflow) {
  SymmetricHistogram h(0.5, 3);
  for (double p : {0.0, -0.0, 0.2, -0.2, 0.5, -0.5, 1.49, -1.5, 2.0, 1e-300}) h.add(p);
  EXPECT_EQ(h.positive(0), 2u);  // 0.2, 1e-300
  EXPECT_EQ(h.negative(0), 1u);  // -0.2
  EXPECT_EQ(h.positive(1), 1u);  // 0.5: [0.5, 1)
  EXPECT_EQ(h.negative(1), 1u);  // -0.5: (-1, -0.5]
  EXPECT_EQ(h.positive(2), 1u);  // 1.49
  EXPECT_EQ(h.negative(2), 0u);
  EXPECT_EQ(h.zeros(), 2u);
  EXPECT_EQ(h.overflow(), 2u);  // -1.5, 2.0
  EXPECT_EQ(h.total(), 10u);
  EXPECT_DOUBLE_EQ(h.centre(2), 1.25);
  EXPECT_DOUBLE_EQ(h.density_positive(0), 2.0 / (10 * 0.5));
  EXPECT_THROW(h.add(NAN), std::invalid_argument);
  EXPECT_THROW(h += SymmetricHistogram(0.25, 3), std::invalid_argument);
  const SymmetricHistogram all = symmetric_histogram({-1.5, 0.1, 2.0}, 0.5);
  EXPECT_EQ(all.bins_per_side(), 5u);
  EXPECT_EQ(all.overflow(), 0u);
}

// Samples of p whose ln P(p)/P(-p) is exactly beta p.
struct PowerLaw {
  std::function<double(Normal&)> sample;
  double beta;
};
// N(m, s^2): ln P(p)/P(-p) = 2 m p / s^2.
PowerLaw gaussian_power(double m, double s) {
  return {[=](Normal& g) { return m + s * g(); }, 2.0 * m / (s * s)};
}
// Density e^{-p/up} / (up + down) for p > 0 and e^{p/down} / (up + down) for p < 0 (continuous
// at 0): ln P(p)/P(-p) = (1/down - 1/up) p.
PowerLaw two_sided_exponential_power(double up, double down) {
  return {[=](Normal& g) {
            const double e = -std::log(1.0 - g.uniform());
            return g.uniform() < up / (up + down) ? up * e : -down * e;
          },
          1.0 / down - 1.0 / up};
}

std::vector<double> draw(const PowerLaw& law, std::size_t n, Normal& g) {
  std::vector<double> p(n);
  for (double& v : p) v = law.sample(g);
  return p;
}

void expect_large_sample_slope(const PowerLaw& law, double bin_width, int test) {
  Normal g(seed_of(test, 0));
  const FluctuationRelationFit f = fit_fluctuation_relation(draw(law, 200000, g), {bin_width, 10});
  ASSERT_GE(f.bins.size(), 10u);
  for (const FluctuationBin& b : f.bins) {  // n min(q, 1 - q) >= K at the fitted beta
    const double n = static_cast<double>(b.positive + b.negative);
    EXPECT_GE(n / (1 + std::exp(std::abs(f.beta.value) * b.p)), 10.0) << b.p;
  }
  EXPECT_NEAR(f.beta.value, law.beta, 3 * f.beta.error);
  EXPECT_LT(f.beta.error, 0.02 * law.beta);
  EXPECT_NEAR(f.inverse_beta.value, 1.0 / law.beta, 3 * f.inverse_beta.error);
  EXPECT_NEAR(f.linearity.per_dof(), 1.0, 4 * std::sqrt(2.0 / f.linearity.degrees_of_freedom));
}

TEST(StatisticsFluctuationRelation, GaussianPowerHasSlopeTwoMeanOverVariance) {
  expect_large_sample_slope(gaussian_power(0.5, 1.0), 0.1, 13);
}

TEST(StatisticsFluctuationRelation, TwoSidedExponentialPowerHasTheDifferenceOfItsDecayRates) {
  expect_large_sample_slope(two_sided_exponential_power(1.0, 0.5), 0.1, 14);
}

// Over seeds of 2000 independent samples (automatic bin width): coverage of the Poisson error
// and the mean chi^2 / dof of the linear fit.
void expect_poisson_coverage(const PowerLaw& law, int test, const char* name) {
  constexpr int seeds = 1000;
  Coverage poisson;
  double chi = 0, beta = 0;
  for (int k = 0; k < seeds; ++k) {
    Normal g(seed_of(test, k));
    const FluctuationRelationFit f = fit_fluctuation_relation(draw(law, 2000, g));
    ASSERT_GE(f.linearity.degrees_of_freedom, 2);
    poisson.count(f.beta.value, f.beta.error, law.beta);
    chi += f.linearity.per_dof() / seeds;
    beta += f.beta.value / seeds;
  }
  std::printf("[ measured ] %s, 2000 samples x %d seeds:\n", name, seeds);
  print_measured("  mean beta", beta, law.beta);
  print_measured("  mean chi^2 / dof of the line", chi, 1.0);
  EXPECT_NEAR(beta, law.beta, 0.01 * law.beta);  // sd of the mean over the seeds ~0.25 %
  EXPECT_NEAR(chi, 1.0, 0.1);
  poisson.expect("  coverage of beta +- Poisson error", kOneSigma);
}

TEST(StatisticsFluctuationRelation, PoissonErrorCoversForIndependentGaussianSamples) {
  expect_poisson_coverage(gaussian_power(0.5, 1.0), 15, "Gaussian m 0.5 s 1");
}

TEST(StatisticsFluctuationRelation, PoissonErrorCoversForIndependentTwoSidedExponentialSamples) {
  expect_poisson_coverage(two_sided_exponential_power(1.0, 0.5), 16,
                          "two-sided exponential 1, 0.5");
}

// S snapshots x m strips of N(mu, s^2) power whose strips share a snapshot term that is
// AR(1) in time: p = mu + s (sqrt(r) z_snapshot + sqrt(1 - r) e_strip). Each sample is still
// N(mu, s^2), so beta = 2 mu / s^2 exactly, but the samples are far from independent.
std::vector<double> correlated_power(std::size_t snapshots, std::size_t strips, double mu, double s,
                                     Normal& g) {
  constexpr double shared = 0.3, phi = 0.6;
  std::vector<double> p;
  double z = g();
  for (std::size_t t = 0; t < snapshots; ++t) {
    z = phi * z + std::sqrt(1 - phi * phi) * g();
    for (std::size_t k = 0; k < strips; ++k)
      p.push_back(mu + s * (std::sqrt(shared) * z + std::sqrt(1 - shared) * g()));
  }
  return p;
}

TEST(StatisticsFluctuationRelation, BlockBootstrapCoversWhereThePoissonErrorDoesNot) {
  constexpr double mu = 0.5, s = 1.0, beta = 1.0;
  constexpr int seeds = 300;
  Coverage poisson, bootstrap_sd, bootstrap_interval, inverse_interval;
  std::size_t shortest = 1000, longest = 0, fewest_blocks = 1000;
  for (int k = 0; k < seeds; ++k) {
    Normal g(seed_of(17, k));
    const std::vector<double> p = correlated_power(400, 5, mu, s, g);
    BlockBootstrapOptions options;
    options.replicates = 400;
    options.seed = 1000 + k;
    const FluctuationRelationBootstrap b = bootstrap_fluctuation_relation(p, 5, {}, options);
    shortest = std::min(shortest, b.snapshots_per_block);
    longest = std::max(longest, b.snapshots_per_block);
    fewest_blocks = std::min(fewest_blocks, b.block_count);
    ASSERT_EQ(b.replicates, 400u);
    poisson.count(b.fit.beta.value, b.fit.beta.error, beta);
    bootstrap_sd.count(b.beta.value, b.beta.error, beta);
    bootstrap_interval.count_interval(b.beta_interval.lower, b.beta_interval.upper, beta);
    inverse_interval.count_interval(b.inverse_beta_interval.lower, b.inverse_beta_interval.upper,
                                    1 / beta);
  }
  std::printf(
      "[ measured ] correlated power, 400 snapshots x 5 strips: blocks of %zu .. %zu "
      "snapshots, >= %zu blocks\n",
      shortest, longest, fewest_blocks);
  print_measured("  coverage of beta +- Poisson error", poisson.rate(), kOneSigma);
  EXPECT_LT(poisson.rate(), 0.55);
  bootstrap_sd.expect("  coverage of beta +- bootstrap sd", kOneSigma);
  bootstrap_interval.expect("  coverage of the bootstrap 68 % interval of beta", kOneSigma);
  inverse_interval.expect("  coverage of the bootstrap 68 % interval of 1/beta", kOneSigma);
}

TEST(StatisticsFluctuationRelation, BootstrapIsBitwiseReproducibleForASeed) {
  Normal g(seed_of(18, 0));
  const std::vector<double> p = correlated_power(100, 10, 0.5, 1.0, g);
  BlockBootstrapOptions options;
  options.replicates = 100;
  options.snapshots_per_block = 7;  // 14 blocks, 2 oldest snapshots left out
  const FluctuationRelationBootstrap a = bootstrap_fluctuation_relation(p, 10, {}, options);
  const FluctuationRelationBootstrap b = bootstrap_fluctuation_relation(p, 10, {}, options);
  EXPECT_EQ(a.block_count, 14u);
  EXPECT_EQ(a.beta.error, b.beta.error);
  EXPECT_EQ(a.beta_interval.lower, b.beta_interval.lower);
  options.seed = 2;
  const FluctuationRelationBootstrap c = bootstrap_fluctuation_relation(p, 10, {}, options);
  EXPECT_NE(a.beta.error, c.beta.error);
  EXPECT_EQ(a.beta.value, c.beta.value);  // the full-sample fit does not depend on the seed
  EXPECT_THROW(bootstrap_fluctuation_relation(p, 7), std::invalid_argument);
  options.snapshots_per_block = 60;
  EXPECT_THROW(bootstrap_fluctuation_relation(p, 10, {}, options), std::invalid_argument);
}

TEST(StatisticsFluctuationRelation, SelectingBinsByObservedCountsBiasesBetaLow) {
  // 2000 Gaussian samples in bins of s/10: a tail bin enters the literal rule when its
  // minority side fluctuates up. The default selects by the counts the line expects.
  const PowerLaw law = gaussian_power(0.5, 1.0);
  constexpr int seeds = 1000;
  double observed = 0, expected = 0;
  for (int k = 0; k < seeds; ++k) {
    Normal g(seed_of(23, k));
    const std::vector<double> p = draw(law, 2000, g);
    observed += fit_fluctuation_relation(p, {0.1, 10, FluctuationBinSelection::observed_counts})
                    .beta.value /
                seeds;
    expected += fit_fluctuation_relation(p, {0.1, 10}).beta.value / seeds;
  }
  print_measured("FR, 2000 samples, bins s/10: mean beta, observed-count bins", observed, law.beta);
  print_measured("FR, 2000 samples, bins s/10: mean beta, expected-count bins", expected, law.beta);
  EXPECT_LT(observed, 0.98 * law.beta);  // sd of the means ~0.25 %
  EXPECT_NEAR(expected, law.beta, 0.008 * law.beta);
}

TEST(StatisticsFluctuationRelation, NoBinPairWithEnoughCountsGivesNaN) {
  std::vector<double> p(1000);
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = 0.01 * (i + 1.0);  // all positive
  const FluctuationRelationFit f = fit_fluctuation_relation(p, {0.1, 10});
  EXPECT_TRUE(f.bins.empty());
  EXPECT_TRUE(std::isnan(f.beta.value));
  EXPECT_THROW(fit_fluctuation_relation(p, {-1.0, 10}), std::invalid_argument);
}

// --- negative-power probabilities ------------------------------------------------------------

TEST(StatisticsNegativePower, DecompositionAddsUpExactlyIncludingZerosAndUnderflow) {
  // (delta_sigma, gd) per strip, 2 strips x 4 snapshots. 1e-200 x -1e-200 underflows to -0.
  const std::vector<double> couple = {-1, 1, -1e-200, 0, 2, -2, -0.0, 3};
  const std::vector<double> rate = {1, -1, 1e-200, 5, 3, -3, 1, 4};
  const NegativePowerProbabilities p = negative_power_probabilities(couple, rate, 2, 1);
  EXPECT_EQ(p.counts.total, 8u);
  EXPECT_EQ(p.counts.couple_negative_rate_positive, 2u);  // (-1, 1), (-1e-200, 1e-200)
  EXPECT_EQ(p.counts.rate_negative_couple_positive, 1u);  // (1, -1)
  EXPECT_EQ(p.counts.negative_power, 3u);
  EXPECT_EQ(p.negative_power.value, 3.0 / 8.0);
  EXPECT_EQ(p.couple_negative_rate_positive.value + p.rate_negative_couple_positive.value,
            p.negative_power.value);
  EXPECT_EQ(p.block_count, 4u);
  // Per-snapshot fractions of p_t < 0: 1, 0.5, 0, 0: sd 0.4787 / 2.
  EXPECT_NEAR(p.negative_power.error, std::sqrt((0.390625 + 0.015625 + 2 * 0.140625) / 3) / 2,
              1e-15);
  EXPECT_THROW(negative_power_probabilities(couple, rate, 3), std::invalid_argument);
  EXPECT_THROW(negative_power_probabilities(couple, {1.0}, 2), std::invalid_argument);
}

// (delta_sigma, gd) standard normal with correlation rho: P(x < 0, y > 0) = 1/4 - asin(rho)/(2 pi).
void correlated_pairs(double rho, std::size_t n, Normal& g, std::vector<double>& x,
                      std::vector<double>& y) {
  x.resize(n);
  y.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = g();
    y[i] = rho * x[i] + std::sqrt(1 - rho * rho) * g();
  }
}

TEST(StatisticsNegativePower, MatchesTheOrthantProbabilitiesOfABivariateNormal) {
  for (double rho : {0.6, -0.3}) {
    const double quadrant = 0.25 - std::asin(rho) / (2 * kPi);
    Normal g(seed_of(19, rho > 0));
    std::vector<double> couple, rate;
    correlated_pairs(rho, 100000, g, couple, rate);
    const NegativePowerProbabilities p = negative_power_probabilities(couple, rate, 50);
    const double binomial = std::sqrt(quadrant * (1 - quadrant) / 100000);
    EXPECT_NEAR(p.couple_negative_rate_positive.value, quadrant,
                3 * p.couple_negative_rate_positive.error);
    EXPECT_NEAR(p.rate_negative_couple_positive.value, quadrant,
                3 * p.rate_negative_couple_positive.error);
    EXPECT_NEAR(p.negative_power.value, 2 * quadrant, 3 * p.negative_power.error);
    // Independent samples: the block error is the binomial one (block error noise ~15 %).
    EXPECT_NEAR(p.couple_negative_rate_positive.error / binomial, 1.0, 0.35) << rho;
  }
  // Over seeds of 100 snapshots x 20 strips (independent): the errors cover.
  const double rho = 0.6, quadrant = 0.25 - std::asin(rho) / (2 * kPi);
  Coverage first, second, total;
  for (int k = 0; k < 1000; ++k) {
    Normal g(seed_of(20, k));
    std::vector<double> couple, rate;
    correlated_pairs(rho, 2000, g, couple, rate);
    const NegativePowerProbabilities p = negative_power_probabilities(couple, rate, 20);
    first.count(p.couple_negative_rate_positive.value, p.couple_negative_rate_positive.error,
                quadrant);
    second.count(p.rate_negative_couple_positive.value, p.rate_negative_couple_positive.error,
                 quadrant);
    total.count(p.negative_power.value, p.negative_power.error, 2 * quadrant);
  }
  // 20 blocks of 5 snapshots: the block error has 19 dof.
  const double t19 = student_t_within_one(19);
  first.expect("P(ds-, gd+), rho 0.6: coverage of +- block error (t_19)", t19);
  second.expect("P(gd-, ds+), rho 0.6: coverage of +- block error (t_19)", t19);
  total.expect("P(p_t < 0), rho 0.6: coverage of +- block error (t_19)", t19);
}

// --- autocorrelation function -----------------------------------------------------------------

TEST(StatisticsAutocorrelation, KnownAnswersOfBothDivisorsAndWithoutTheMean) {
  const std::vector<double> alternating = {1, -1, 1, -1};
  const std::vector<double> biased = autocorrelation(alternating, 10);
  ASSERT_EQ(biased.size(), 4u);  // lags clipped to n - 1
  EXPECT_DOUBLE_EQ(biased[1], -0.75);
  EXPECT_DOUBLE_EQ(biased[2], 0.5);
  EXPECT_DOUBLE_EQ(biased[3], -0.25);
  const std::vector<double> unbiased =
      autocorrelation(alternating, 3, {true, AutocovarianceDivisor::n_minus_lag});
  EXPECT_DOUBLE_EQ(unbiased[1], -1.0);
  EXPECT_DOUBLE_EQ(unbiased[2], 1.0);
  // Without the mean subtraction, SPEC.md's <T(g) T(g + dg)> / <T^2> of a constant is 1.
  const std::vector<double> raw =
      autocorrelation({2, 2, 2, 2}, 3, {false, AutocovarianceDivisor::n_minus_lag});
  EXPECT_DOUBLE_EQ(raw[3], 1.0);
  EXPECT_THROW(autocorrelation({2, 2, 2}, 1), std::invalid_argument);
  EXPECT_THROW(autocorrelation({}, 1), std::invalid_argument);
}

TEST(StatisticsAutocorrelation, Ar1DecaysAsPhiToTheLag) {
  std::vector<double> mean(6, 0.0);
  for (int k = 0; k < 100; ++k) {
    Normal g(seed_of(21, k));
    const std::vector<double> c = autocorrelation(ar1(kPhi, 10000, g), 5);
    for (int lag = 0; lag <= 5; ++lag) mean[lag] += c[lag] / 100;
  }
  for (int lag = 0; lag <= 5; ++lag) EXPECT_NEAR(mean[lag], std::pow(kPhi, lag), 0.01) << lag;
}

TEST(StatisticsAutocorrelation, StrainGridInterpolatesIrregularRecords) {
  Normal g(seed_of(22, 0));
  const std::vector<double> x = ar1(0.5, 200, g);
  std::vector<double> whole(200), irregular(200), linear(200), on_grid;
  for (std::size_t i = 0; i < 200; ++i) {
    whole[i] = 3.0 + i;
    irregular[i] = 3.0 + i + (i > 0 && i < 199 ? 0.3 * g.uniform() : 0.0);
    linear[i] = 1.0 + 0.5 * irregular[i];
  }
  // Records already on the grid: the plain autocorrelation.
  const StrainCorrelation same = autocorrelation_on_strain_grid(whole, x, 1.0, 10.0);
  const std::vector<double> plain = autocorrelation(x, 10);
  ASSERT_EQ(same.correlation.size(), 11u);
  for (std::size_t k = 0; k <= 10; ++k) EXPECT_DOUBLE_EQ(same.correlation[k], plain[k]) << k;
  EXPECT_DOUBLE_EQ(same.lag[10], 10.0);
  // Irregular records of a linear function: the grid gets its exact values.
  for (double g0 = 3.0; g0 <= 202.0; g0 += 1.0) on_grid.push_back(1.0 + 0.5 * g0);
  const StrainCorrelation resampled = autocorrelation_on_strain_grid(irregular, linear, 1.0, 5.0);
  const std::vector<double> expected = autocorrelation(on_grid, 5);
  ASSERT_EQ(resampled.correlation.size(), 6u);
  for (std::size_t k = 0; k <= 5; ++k)
    EXPECT_NEAR(resampled.correlation[k], expected[k], 1e-12) << k;
  EXPECT_THROW(autocorrelation_on_strain_grid({0, 1, 1}, {1, 2, 3}, 1.0, 1.0),
               std::invalid_argument);
}

// --- flow curve ------------------------------------------------------------------------------

TEST(StatisticsStressJump, LocatesTheThickeningBetweenAdjacentRates) {
  // Bagnold 7e5 gd^2 up to 10^-5, Herschel–Bulkley from 10^-4.8 on (a 15x jump), given in
  // descending order as a sweep runs.
  std::vector<double> rate, stress, errors;
  for (int k = 0; k <= 10; ++k) {
    const double gd = std::pow(10.0, -4.0 - 0.2 * k);
    rate.push_back(gd);
    stress.push_back(gd > 1e-5 ? herschel_bulkley(gd) : 7e5 * gd * gd);
    errors.push_back(0.02 * stress.back());
  }
  const StressJump j = locate_stress_jump(rate, stress, errors);
  EXPECT_EQ(j.above, 4u);  // 10^-4.8
  EXPECT_EQ(j.below, 5u);  // 10^-5
  EXPECT_DOUBLE_EQ(j.critical_rate, std::sqrt(rate[4] * rate[5]));
  EXPECT_DOUBLE_EQ(j.stress_ratio.value, stress[4] / stress[5]);
  EXPECT_NEAR(j.stress_ratio.error, j.stress_ratio.value * 0.02 * std::sqrt(2.0), 1e-12);
  EXPECT_GT(j.stress_ratio.value, 10.0);
  EXPECT_TRUE(std::isnan(locate_stress_jump(rate, stress).stress_ratio.error));
  EXPECT_THROW(locate_stress_jump({1.0, 1.0}, {1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(locate_stress_jump({1.0, 2.0}, {1.0, -2.0}), std::invalid_argument);
}

}  // namespace
}  // namespace dstmd
