// The local-power analysis (include/dstmd/app/power_analysis.hpp) on a synthetic sweep with
// known answers: Gaussian strip powers of mean m and variance s^2 have 1/beta = s^2 / (2 m)
// exactly; independent Gaussian couple stress and shear rate have orthant probabilities
// Phi(.) Phi(.); and a real sweep with strips gives finite numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <dstmd/app/power_analysis.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

double phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

TEST(PowerAnalysis, GaussianStripPowersGiveTheirExactInverseBetaAndOrthantProbabilities) {
  const std::string dir = test::make_temp_dir("power_synthetic") + "/sweep";
  const double m = 1.0, s = 1.5;  // 1/beta = s^2 / (2 m) = 1.125
  const std::size_t strips = 20, snapshots = 600;
  fs::create_directories(dir + "/stage-01");
  test::SplitMix g{7};
  {
    std::ofstream f(dir + "/stage-01/strips.csv");
    f << "# synthetic\nstep,strip,power_n_lsq,power_t_lsq,couple_stress,shear_rate_lsq\n";
    for (std::size_t t = 0; t < snapshots; ++t)
      for (std::size_t k = 0; k < strips; ++k)
        f << t << "," << k << "," << m + s * g.gaussian() << ",0," << -0.5 + g.gaussian() << ","
          << 1.0 + g.gaussian() << "\n";
  }
  SweepManifest man;
  man.profile = "[system]\nn = 64\n[sweep]\nrates = [1e-3]\nstrain = 1\n[output.strips]\nevery = 10\n";
  StageRecord st;
  st.index = 1;
  st.directory = "stage-01";
  st.rate = 1e-3;
  st.status = "done";
  man.stages.push_back(st);
  write_manifest(dir + "/sweep.json", man);

  const std::vector<PowerCurve> curves = analyze_local_power(dir);
  ASSERT_EQ(curves.size(), 1u);
  ASSERT_EQ(curves[0].points.size(), 1u) << (curves[0].notes.empty() ? "" : curves[0].notes[0]);
  const PowerPoint& p = curves[0].points[0];
  EXPECT_EQ(p.strips, strips);
  EXPECT_LT(std::fabs(p.inverse_beta.value - s * s / (2 * m)), 4 * p.inverse_beta.error)
      << p.inverse_beta.value << " +- " << p.inverse_beta.error;
  EXPECT_LT(p.linearity_per_dof, 3.0);
  const double cn = phi(0.5) * phi(1.0), rn = phi(-1.0) * phi(-0.5);
  EXPECT_LT(std::fabs(p.couple_negative_rate_positive.value - cn),
            4 * p.couple_negative_rate_positive.error);
  EXPECT_LT(std::fabs(p.rate_negative_couple_positive.value - rn),
            4 * p.rate_negative_couple_positive.error);
  EXPECT_NEAR(p.negative_power.value,
              p.couple_negative_rate_positive.value + p.rate_negative_couple_positive.value, 1e-12);
}

TEST(PowerAnalysis, ARealSweepWithStripsGivesFiniteNumbers) {
  const std::string dir = test::make_temp_dir("power_real");
  std::ofstream(dir + "/s.toml")
      << "[system]\nn = 256\nphi = 0.8\n[sweep]\nrates = [1e-3, 5e-4]\nstrain = 0.5\n"
         "[output.strips]\nevery = 20\n";
  run_sweep(load_profile(dir + "/s.toml"), SweepOptions{});
  const std::vector<PowerCurve> curves = analyze_local_power(dir + "/s");
  ASSERT_EQ(curves.size(), 1u);
  ASSERT_EQ(curves[0].points.size(), 2u);
  for (const auto& p : curves[0].points) {
    EXPECT_TRUE(std::isfinite(p.inverse_beta.value));
    EXPECT_GT(p.negative_power.value, 0.0);
    EXPECT_LT(p.negative_power.value, 1.0);
  }
}

}  // namespace
}  // namespace dstmd
