// The flow curve of a sweep (include/dstmd/app/flow_curve_analysis.hpp) on synthetic sweep
// directories with known answers: stage means within their errors, replicas combined, the
// thickening located between the right rates, Bagnold below and Herschel–Bulkley above; and
// on a real two-stage sweep, finite numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <dstmd/analysis/observables.hpp>
#include <dstmd/app/flow_curve_analysis.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

/// The truth: Bagnold sigma = 10 gd^2 below 2.5e-5, Herschel-Bulkley above.
double true_stress(double rate) {
  return rate < 2.5e-5 ? 10.0 * rate * rate : 1e-4 + 0.5 * std::pow(rate, 0.8);
}
const std::vector<double> kRates = {1e-5, 1.5e-5, 2e-5, 3e-5, 5e-5, 8e-5, 1.2e-4};

std::string fmt_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// observables.csv of one stage: sigma_n_xy = 0.8 sigma, the symmetric tangential part
/// 0.2 sigma (sigma_t_xy - sigma_t_yx = 1e-6), no kinetic part, each with AR(1) noise of 5 %
/// (phi 0.9), after an exponential transient of +50 % decaying over 100 records; z = 3.1.
void write_stage(const std::string& path, double rate, std::uint64_t seed, std::size_t rows) {
  test::SplitMix g{seed};
  std::ofstream f(path);
  const auto& cols = observable_columns();
  for (std::size_t k = 0; k < cols.size(); ++k) f << (k ? "," : "") << cols[k];
  f << "\n";
  const double s = true_stress(rate);
  double noise = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    noise = 0.9 * noise + std::sqrt(1 - 0.81) * 0.05 * g.gaussian();
    const double factor = 1 + noise + 0.5 * std::exp(-static_cast<double>(r) / 100.0);
    for (std::size_t k = 0; k < cols.size(); ++k) {
      double v = 0;
      const std::string& c = cols[k];
      if (c == "step") v = static_cast<double>(r);
      if (c == "sigma_n_xy") v = 0.8 * s * factor;
      if (c == "sigma_t_xy") v = 0.2 * s * factor + 5e-7;
      if (c == "sigma_t_yx") v = 0.2 * s * factor - 5e-7;
      if (c == "z") v = 3.1;
      if (c == "pressure") v = 3 * s * factor;
      f << (k ? "," : "") << fmt_double(v);
    }
    f << "\n";
  }
}

/// A finished sweep directory of kRates (its manifest and the stages' observables).
void write_sweep(const std::string& dir, std::uint64_t seed, std::size_t rows = 2000) {
  fs::create_directories(dir);
  std::string rates;
  for (const double r : kRates) rates += (rates.empty() ? "" : ", ") + fmt_double(r);
  SweepManifest m;
  m.version = "test";
  m.profile = "[system]\nn = 64\n[sweep]\nrates = [" + rates +
              "]\nstrain = 1\n[output.observables]\nevery = 10\n";
  m.status = "done";
  m.particles = 64;
  for (std::size_t k = 0; k < kRates.size(); ++k) {
    StageRecord s;
    s.index = k + 1;
    s.directory = "stage-0" + std::to_string(k + 1);
    s.rate = kRates[k];
    s.status = "done";
    fs::create_directories(dir + "/" + s.directory);
    write_stage(dir + "/" + s.directory + "/observables.csv", kRates[k], seed * 100 + k, rows);
    m.stages.push_back(s);
  }
  write_manifest(dir + "/sweep.json", m);
}

void expect_branches_recovered(const FlowCurve& c) {
  ASSERT_EQ(c.points.size(), kRates.size());
  int off = 0;
  for (const auto& p : c.points) {
    const double truth = true_stress(p.rate);
    const Estimate& s = p.values[0];  // sigma_xy
    EXPECT_GT(p.discarded, 0u) << p.rate;  // the transient went
    off += std::fabs(s.value - truth) > 2 * s.error;
    EXPECT_LT(std::fabs(s.value - truth), 4 * s.error) << p.rate;
    EXPECT_NEAR(p.values[12].value, 0.25, 1e-9);  // t / n = 0.2 / 0.8
    EXPECT_NEAR(p.values[3].value, 1e-6, 1e-12);  // couple stress
    EXPECT_NEAR(p.values[9].value, 3.1, 1e-12);   // z
  }
  EXPECT_LE(off, 2);
  ASSERT_TRUE(c.jump);
  EXPECT_EQ(c.jump->rate_below, 2e-5);
  EXPECT_EQ(c.jump->rate_above, 3e-5);
  EXPECT_TRUE(c.discontinuous);
  ASSERT_TRUE(c.bagnold);
  EXPECT_LT(std::fabs(c.bagnold->exponent.value - 2.0), 4 * c.bagnold->exponent.error)
      << c.bagnold->exponent.value << " +- " << c.bagnold->exponent.error;
  ASSERT_TRUE(c.herschel_bulkley);
  EXPECT_LT(std::fabs(c.herschel_bulkley->exponent.value - 0.8),
            4 * c.herschel_bulkley->exponent.error + 0.05)
      << c.herschel_bulkley->exponent.value;
}

TEST(FlowCurveAnalysis, ASweepGivesItsStationaryMeansTheJumpAndTheBranchLaws) {
  const std::string dir = test::make_temp_dir("flow_sweep") + "/sweep";
  write_sweep(dir, 1);
  const std::vector<FlowCurve> curves = analyze_flow_curves(dir);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_EQ(curves[0].points[0].replicas, 1u);
  expect_branches_recovered(curves[0]);
  const std::string csv = dir + "/flow.csv";
  write_flow_curve_csv(csv, curves);
  EXPECT_NE(test::read_file(csv).find("sigma_xy_over_rate2_error"), std::string::npos);
}

TEST(FlowCurveAnalysis, MembersThatDifferInTheirSeedAreReplicas) {
  const std::string dir = test::make_temp_dir("flow_ensemble");
  std::ofstream(dir + "/ensemble.json")
      << R"({"format": "dstmd-ensemble 1", "members": [
           {"index": 0, "directory": "member-0000", "settings": "system.seed = 1"},
           {"index": 1, "directory": "member-0001", "settings": "system.seed = 2"},
           {"index": 2, "directory": "member-0002", "settings": "system.seed = 3"}]})";
  for (int k = 0; k < 3; ++k) write_sweep(dir + "/member-000" + std::to_string(k), 10 + k);
  const std::vector<FlowCurve> curves = analyze_flow_curves(dir);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_EQ(curves[0].members.size(), 3u);
  EXPECT_EQ(curves[0].points[0].replicas, 3u);
  EXPECT_GT(curves[0].points[0].replica_consistency.degrees_of_freedom, 0);
  expect_branches_recovered(curves[0]);
  // Three replicas: errors about 1/sqrt(3) of one run's.
  const std::vector<FlowCurve> one = analyze_flow_curves(dir + "/member-0000");
  EXPECT_LT(curves[0].points[3].values[0].error, 0.8 * one[0].points[3].values[0].error);
}

TEST(FlowCurveAnalysis, ARealTwoStageSweepGivesFiniteNumbersAndADirectoryWithoutOneIsRefused) {
  const std::string dir = test::make_temp_dir("flow_real");
  std::ofstream(dir + "/s.toml")
      << "[system]\nn = 256\nphi = 0.8\n[sweep]\nrates = [1e-3, 5e-4]\nstrain = 0.5\n"
         "[output.observables]\nevery = 20\n";
  run_sweep(load_profile(dir + "/s.toml"), SweepOptions{});
  const std::vector<FlowCurve> curves = analyze_flow_curves(dir + "/s");
  ASSERT_EQ(curves.size(), 1u);
  ASSERT_EQ(curves[0].points.size(), 2u);
  for (const auto& p : curves[0].points)
    for (const auto& v : p.values) {
      EXPECT_TRUE(std::isfinite(v.value));
      EXPECT_TRUE(std::isfinite(v.error));
    }
  EXPECT_GT(curves[0].points[1].values[0].value, 0.0);  // sigma_xy > 0 in steady shear
  EXPECT_THROW(analyze_flow_curves(dir), InputError);
}

}  // namespace
}  // namespace dstmd
