// The mean-torque analysis (include/dstmd/app/torque_analysis.hpp) on synthetic sweeps: a
// torque whose autocorrelation is close to exp(-dgamma/gamma_rel) cos(pi dgamma) (an AR(2)
// process with poles exp(-d/gamma_rel +- i pi d), d the record spacing in gamma) gives
// gamma_rel back; white noise, decorrelated within one record, is reported unresolved.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/app/torque_analysis.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

/// A one-stage sweep whose observables hold `n` records spaced 0.1 gamma apart (Ly = 10,
/// d_small = 1: gamma = 10 x strain); torque from an AR(2) with relaxation gamma_rel (0:
/// white noise).
std::string write_sweep(const std::string& dir, double gamma_rel, std::size_t n) {
  fs::create_directories(dir + "/stage-01");
  test::SplitMix g{3};
  const double d = 0.1;
  const double r = gamma_rel > 0 ? std::exp(-d / gamma_rel) : 0.0;
  const double a1 = 2 * r * std::cos(M_PI * d), a2 = -r * r;
  std::ofstream f(dir + "/stage-01/observables.csv");
  f << "step,strain,sigma_n_xy,torque_mean\n";
  double x1 = 0, x2 = 0;
  for (std::size_t k = 0; k < n + 200; ++k) {
    const double x = a1 * x1 + a2 * x2 + g.gaussian();
    x2 = x1;
    x1 = x;
    if (k >= 200) f << k << "," << 0.01 * static_cast<double>(k - 200) << ",1e-3," << x << "\n";
  }
  SweepManifest m;
  m.profile = "[system]\nn = 64\n[sweep]\nrates = [1e-4]\nstrain = 1\n[output.observables]\nevery = 10\n";
  m.ly = 10;
  m.small_diameter = 1;
  StageRecord s;
  s.index = 1;
  s.directory = "stage-01";
  s.rate = 1e-4;
  s.status = "done";
  m.stages.push_back(s);
  write_manifest(dir + "/sweep.json", m);
  return dir;
}

TEST(TorqueAnalysis, ADampedOscillatingTorqueGivesItsRelaxationStrain) {
  const std::string dir = write_sweep(test::make_temp_dir("torque_ar2") + "/s", 2.0, 20000);
  const std::vector<TorqueCurve> c = analyze_torque(dir);
  ASSERT_EQ(c.size(), 1u);
  ASSERT_EQ(c[0].points.size(), 1u);
  const TorquePoint& p = c[0].points[0];
  EXPECT_NEAR(p.spacing_gamma, 0.1, 1e-9);
  EXPECT_TRUE(p.resolved);
  // The AR(2) correlation is r^k (cos k theta + c sin k theta), c ~ 0.15 here: close to
  // the fitted form, not equal to it.
  EXPECT_NEAR(p.relaxation.value, 2.0, 0.7) << p.relaxation.value << " +- " << p.relaxation.error;
  EXPECT_NEAR(p.correlation[0], 1.0, 1e-12);
}

TEST(TorqueAnalysis, WhiteNoiseIsReportedUnresolved) {
  const std::string dir = write_sweep(test::make_temp_dir("torque_white") + "/s", 0.0, 5000);
  const std::vector<TorqueCurve> c = analyze_torque(dir);
  ASSERT_EQ(c[0].points.size(), 1u);
  EXPECT_FALSE(c[0].points[0].resolved) << c[0].points[0].relaxation.value;
  EXPECT_FALSE(c[0].relaxation_law);
}

}  // namespace
}  // namespace dstmd
