// Lees–Edwards geometry: offset exactness, images, crossings (SPEC.md section 3).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"
#include <dstmd/engine/time_step_stability.hpp>

namespace dstmd {
namespace {

// Exact (n * u) mod L with integer arithmetic on the binary mantissas, rounded once.
double exact_offset(std::int64_t n, double u, double lx) {
  int eu, el;
  const double mu = std::frexp(u, &eu), ml = std::frexp(lx, &el);
  // u = Mu 2^(eu-53), L = Ml 2^(el-53) with integer mantissas.
  const auto Mu = static_cast<__int128>(std::ldexp(mu, 53));
  const auto Ml = static_cast<__int128>(std::ldexp(ml, 53));
  const int shift = el - eu;  // L = Ml 2^shift in units of 2^(eu-53)
  EXPECT_GE(shift, 0);
  EXPECT_LT(shift, 30);
  const __int128 L = Ml << shift;
  const __int128 r = (static_cast<__int128>(n) * Mu) % L;
  return std::ldexp(static_cast<double>(r), eu - 53);
}

TEST(LeesEdwardsBox, OffsetIsExactAtAStrainOfOneMillion) {
  const double l = 38.335, rate = 1e-4, dt = 0.05;
  const LeesEdwardsBox box(l, l, rate, dt);
  const double u = box.step_displacement();
  const std::int64_t steps_to_1e6 = std::llround(1e6 / (rate * dt));
  for (std::int64_t n : {std::int64_t{1}, std::int64_t{12345}, std::int64_t{999'999'937},
                         steps_to_1e6 - 7, steps_to_1e6, steps_to_1e6 + 1}) {
    const double want = exact_offset(n, u, l);
    EXPECT_NEAR(box.offset(n), want, 4 * std::numeric_limits<double>::epsilon() * l)
        << "step " << n;
  }
  EXPECT_NEAR(box.strain(steps_to_1e6), 1e6, 1e-6);
  // Naive accumulation would be off by far more: show the test can tell.
  double acc = 0;
  for (int k = 0; k < 10'000'000; ++k) acc = std::fmod(acc + u, l);
  EXPECT_GT(std::fabs(acc - exact_offset(10'000'000, u, l)), 1e-10);
}

TEST(LeesEdwardsBox, OffsetStaysInTheCellWhenTheProductOverflowsItsPrecision) {
  // n u far beyond 2^53 Lx (a restored step near 2^53 at an absurd rate): the rounding
  // error of the product is then many box lengths, and folding it by repeated additions of
  // Lx took ~1e12 iterations (found by tests/fuzz/fuzz_checkpoint).
  const LeesEdwardsBox box(10.0, 10.0, 1e14, 0.05);  // u = 5e13 per step
  for (std::int64_t n : {std::int64_t{1} << 53, -(std::int64_t{1} << 53), std::int64_t{3}}) {
    const double s = box.offset(n);
    EXPECT_GE(s, 0.0) << n;
    EXPECT_LT(s, 10.0) << n;
  }
}

TEST(LeesEdwardsBox, AnOverflowingBoundaryDisplacementStopsTheRunAtTheListBuild) {
  // rate x Ly x dt = inf: the offset is NaN, and the cell stencil would cast it to an int
  // (undefined behaviour, found by tests/fuzz/fuzz_checkpoint). The build refuses it.
  const auto scene = test::random_scene(40, 12.0, 12.0, 3);
  Simulation sim(scene.particles, LeesEdwardsBox(12.0, 12.0, 1e308, 0.05), EngineSettings{});
  try {
    sim.run(1);
    FAIL() << "expected NumericalInstability";
  } catch (const NumericalInstability& e) {
    EXPECT_NE(std::string(e.what()).find("Lees-Edwards offset"), std::string::npos) << e.what();
  }
}

TEST(LeesEdwardsBox, OffsetNearIsContinuousAcrossTheWrapOfTheOffset) {
  const LeesEdwardsBox box(10.0, 10.0, 0.01, 0.5);  // u = 0.05 per step
  // Start near the wrap of s at Lx: 190 steps of 0.05 bring s to 9.5, then it wraps to 0.
  const double reference = box.offset(190);
  double prev = reference;
  for (int n = 191; n < 250; ++n) {
    const double s = box.offset_near(n, reference);
    EXPECT_NEAR(s - prev, 0.05, 1e-12) << n;
    prev = s;
  }
  EXPECT_GT(prev, 10.0);  // beyond Lx: continuous, not wrapped
  // Origin step and rate change keep the geometry continuous.
  const LeesEdwardsBox b2 = box.with_shear_rate(0.002, 100);
  EXPECT_NEAR(b2.offset(100), box.offset(100), 1e-15);
  EXPECT_NEAR(b2.offset(101) - b2.offset(100), 0.002 * 10 * 0.5, 1e-14);
}

TEST(ShiftTable, ImagePositionsAndVelocitiesFollowTheLeesEdwardsRule) {
  const double lx = 12.0, ly = 9.0, s = 3.7, vb = 0.25;
  const ShiftTable t = ShiftTable::make(lx, ly, s, vb);
  for (int ky = -1; ky <= 1; ++ky) {
    for (int kx = -2; kx <= 2; ++kx) {
      const auto k = shift_index(kx, ky);
      EXPECT_EQ(shift_kx(k), kx);
      EXPECT_EQ(shift_ky(k), ky);
      EXPECT_DOUBLE_EQ(t.x[k], kx * lx + ky * s);
      EXPECT_DOUBLE_EQ(t.y[k], ky * ly);
      EXPECT_DOUBLE_EQ(t.vx[k], ky * vb);
    }
  }
}

TEST(LeesEdwardsImages, ContactAcrossTheBoundarySeesTheVelocityJump) {
  // i just below the top, j just above the bottom, directly under i's upper neighbour
  // image: j's image at (x_j + s, y_j + Ly) overlaps i. Everything at rest in the lab frame,
  // so the relative velocity is -rate Ly in x and the tangential dashpot pushes i along +x.
  const double l = 20.0, rate = 1e-3, dt = 0.05;
  Particles p = test::make_particles(2, 0.5);
  const LeesEdwardsBox box(l, l, rate, dt, 7.3);
  p.x[0] = 5.0, p.y[0] = l - 0.45;
  p.x[1] = 5.0 - 7.3 + l, p.y[1] = 0.5;  // image at x = 5.0, y = l + 0.5
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 1.0, true, true};
  Simulation sim(p, box, s);
  sim.setup();
  const auto& q = sim.particles();
  const double meff = q.mass[0] / 2;
  const double overlap = 1.0 - 0.95;
  // Normal: spring pushes i down (n from image j to i is -y); tangential: dashpot only.
  EXPECT_NEAR(q.fy[0], -1.0 * overlap, 1e-14);
  EXPECT_NEAR(q.fx[0], meff * 1.0 * rate * l, 1e-14);
  EXPECT_NEAR(q.fx[1], -q.fx[0], 0.0);
  // Both disks are turned the same way by the tangential force (tau = -R (n x F_t)).
  EXPECT_NEAR(q.torque[0], q.torque[1], 1e-18);
  EXPECT_NEAR(q.torque[0], -0.5 * q.fx[0], 1e-16);
}

TEST(LeesEdwardsImages, WrappingACrossingParticleKeepsItsUnfoldedTrajectory) {
  // A free particle crossing the top boundary is moved down by Ly, left by s and slowed by
  // rate Ly. Unfolding with the offset of the geometry at hand recovers free flight.
  const double lx = 15.0, ly = 12.0, rate = 2e-3, dt = 0.05;
  const LeesEdwardsBox box(lx, ly, rate, dt, 1.25);
  Particles p = test::make_particles(1, 0.5);
  p.x[0] = 3.0, p.y[0] = ly - 0.2;
  p.vx[0] = 0.01, p.vy[0] = 0.03;
  EngineSettings s;
  s.neighbours.rebuild_every_step = true;  // wrap at every step
  Simulation sim(p, box, s);
  const double x0 = 3.0, y0 = ly - 0.2;
  for (int n = 1; n <= 400; ++n) {
    sim.step();
    const auto& q = sim.particles();
    const double t = n * dt;
    // The state after step n belongs to geometry s(n-1) (the one-step lag), and the next
    // force evaluation wraps with s(n); compare in the primary cell.
    const double ku = std::floor((y0 + 0.03 * t) / ly);
    const double y_expected = y0 + 0.03 * t - ku * ly;
    EXPECT_NEAR(q.y[0], y_expected, 1e-12) << n;
    EXPECT_NEAR(q.vx[0], 0.01 - ku * box.boundary_velocity(), 1e-15) << n;
    // x: free flight minus k times the offset at the wrap, i.e. the unfolded image.
  }
  EXPECT_EQ(sim.boundary_crossings(), 1);
  // Crossing at step m wraps with s(m-1): image x = x - s(m - 1). Check the x at the end.
  const auto& q = sim.particles();
  int m = 0;
  for (int n = 1; n <= 400 && m == 0; ++n)
    if (y0 + 0.03 * n * dt >= ly) m = n;
  // Before the wrap it flies with vx, after it with vx - rate Ly (lab frame).
  const double vb = box.boundary_velocity();
  double x_expected =
      std::fmod(x0 + 0.01 * m * dt - box.offset(m - 1) + (0.01 - vb) * (400 - m) * dt + 2 * lx, lx);
  EXPECT_NEAR(q.x[0], x_expected, 1e-12);
}

TEST(LeesEdwardsImages, WrapIntoPrimaryCellMapsBothWays) {
  const LeesEdwardsBox box(10.0, 8.0, 0.1, 0.05);
  Particles p = test::make_particles(3, 0.5);
  p.x[0] = 9.5, p.y[0] = 8.1, p.vx[0] = 1.0;
  p.x[1] = 0.5, p.y[1] = -0.1, p.vx[1] = 1.0;
  p.x[2] = -0.25, p.y[2] = 4.0, p.vx[2] = 1.0;
  const auto w = wrap_into_primary_cell(p, box, 3.0, 0);
  EXPECT_EQ(w.crossings, 2);
  EXPECT_NEAR(p.x[0], 6.5, 1e-14);
  EXPECT_NEAR(p.y[0], 0.1, 1e-14);
  EXPECT_NEAR(p.vx[0], 1.0 - 0.8, 1e-15);
  EXPECT_NEAR(p.x[1], 3.5, 1e-14);
  EXPECT_NEAR(p.y[1], 7.9, 1e-14);
  EXPECT_NEAR(p.vx[1], 1.8, 1e-15);
  EXPECT_NEAR(p.x[2], 9.75, 1e-14);
  EXPECT_NEAR(w.kinetic_energy_change,
              0.5 * p.mass[0] * (0.2 * 0.2 - 1.0) + 0.5 * p.mass[1] * (1.8 * 1.8 - 1.0), 1e-14);
}

TEST(LeesEdwardsImages, WrapOfManyParticlesIsTheSerialOneForAnyThreadCount) {
  // 5000 particles (three of the wrap's chunks), a third of them outside the cell in y, in
  // x or both: positions, velocities, the crossing count and the kinetic energy change must
  // be bitwise those of the serial definition, for 1, 2 and 3 threads.
  const double lx = 40.0, ly = 30.0, offset = 7.3;
  const LeesEdwardsBox box(lx, ly, 0.02, 0.05);
  test::SplitMix rng{11};
  auto u = [&] { return -0.5 + 2.0 * rng.uniform(); };  // [-0.5, 1.5)
  auto v = [&] { return rng.symmetric(); };
  Particles start = test::make_particles(5000, 0.5);
  for (std::size_t a = 0; a < start.size(); ++a) {
    const bool inside = a % 3 != 0;
    start.x[a] = (inside ? 0.5 + 0.5 * v() : u()) * lx;
    start.y[a] = (inside ? 0.5 + 0.5 * v() : u()) * ly;
    start.vx[a] = v();
    start.mass[a] = 0.5 + 0.25 * (a % 4);
  }
  // The serial definition (SPEC.md section 3), particle by particle.
  Particles expected = start;
  std::int64_t crossings = 0;
  double energy = 0.0;
  const double vb = box.boundary_velocity();
  for (std::size_t a = 0; a < expected.size(); ++a) {
    const double before = expected.vx[a];
    while (expected.y[a] >= ly) {
      expected.y[a] -= ly, expected.x[a] -= offset, expected.vx[a] -= vb, ++crossings;
    }
    while (expected.y[a] < 0.0) {
      expected.y[a] += ly, expected.x[a] += offset, expected.vx[a] += vb, ++crossings;
    }
    energy += 0.5 * expected.mass[a] * (expected.vx[a] * expected.vx[a] - before * before);
    expected.x[a] = std::fmod(expected.x[a], lx);
    if (expected.x[a] < 0.0) expected.x[a] += lx;
  }
  ASSERT_GT(crossings, 500);  // about 5000 / 3 / 2
  for (int threads : {1, 2, 3}) {
    test::ThreadCount use(threads);
    Particles p = start;
    const auto w = wrap_into_primary_cell(p, box, offset, 0);
    EXPECT_EQ(w.crossings, crossings) << threads << " threads";
    EXPECT_EQ(w.kinetic_energy_change, energy) << threads << " threads";
    for (std::size_t a = 0; a < p.size(); ++a) {
      ASSERT_EQ(p.x[a], expected.x[a]) << "particle " << a << ", " << threads << " threads";
      ASSERT_EQ(p.y[a], expected.y[a]) << "particle " << a;
      ASSERT_EQ(p.vx[a], expected.vx[a]) << "particle " << a;
    }
  }
}

TEST(LeesEdwardsImages, WrapNamesTheFirstParticleTooFarOutForAnyThreadCount) {
  // Two blown-up particles in different chunks of the parallel wrap: the error names the
  // first in particle order, as the serial loop did, whichever thread finds which.
  const LeesEdwardsBox box(40.0, 30.0, 0.02, 0.05);
  for (int threads : {1, 2, 3}) {
    test::ThreadCount use(threads);
    Particles p = test::make_particles(5000, 0.5);
    for (std::size_t a = 0; a < p.size(); ++a) p.x[a] = p.y[a] = 1.0;
    p.y[4500] = 1e9;
    p.x[3000] = std::numeric_limits<double>::quiet_NaN();
    try {
      wrap_into_primary_cell(p, box, 0.0, 17);
      FAIL() << "no error, " << threads << " threads";
    } catch (const NumericalInstability& e) {
      EXPECT_EQ(e.step(), 17);
      EXPECT_NE(std::string(e.what()).find("particle id 3001 is at (nan, 1)"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace dstmd
