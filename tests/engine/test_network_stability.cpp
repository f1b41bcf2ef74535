// The time-step limit of a contact network (include/dstmd/engine/network_stability.hpp)
// against known answers: one contact is the one-contact limit of time_step_stability.hpp;
// a free chain, a ring and a triangular lattice have their exact top eigenvalues; on a
// dense packing the network limit is below the one-contact limit, and a run between the
// two boils while one at 0.8 x the network limit does not.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <dstmd/engine/network_stability.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/time_step_stability.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

constexpr double kRadius = 0.5;
const double kMass = M_PI * kRadius * kRadius;

/// The paper's law (LAMMPS gran/hooke/history 1 0.5 1 1 1 1, mass-weighted).
ContactLaw paper_law() { return ContactLaw{1.0, 0.5, 1.0, 1.0, 1.0, true, true}; }
/// Frictionless: mu = 0 leaves no tangential force, so only the normal springs count.
ContactLaw frictionless_law() { return ContactLaw{1.0, 0.5, 1.0, 1.0, 0.0, true, true}; }

EngineSettings settings_of(const ContactLaw& law) {
  EngineSettings s;
  s.law = law;
  return s;
}

/// Tight options for the known answers.
NetworkStabilityOptions tight() {
  NetworkStabilityOptions o;
  o.max_iterations = 5000;
  o.tolerance = 1e-10;
  return o;
}

NetworkStability of_scene(Particles p, double lx, double ly, const ContactLaw& law,
                          const NetworkStabilityOptions& options = {}) {
  Simulation sim(std::move(p), LeesEdwardsBox(lx, ly, 0.0, 0.05), settings_of(law));
  sim.setup();
  return network_stability(sim, options);
}

// ----- (a) One contact between two free disks -----

NetworkStability two_disks(const ContactLaw& law) {
  Particles p = test::make_particles(2, kRadius);
  p.x[0] = 10.0;
  p.x[1] = 10.0 + 2.0 * kRadius - 0.02;
  p.y[0] = p.y[1] = 10.0;
  return of_scene(p, 20.0, 20.0, law, tight());
}

TEST(NetworkStability, OneContactIsTheOneContactLimit) {
  const ContactLaw law = paper_law();
  const NetworkStability n = two_disks(law);
  const ContactStability one = contact_stability(law, InertiaShape::disc, 0.0, kMass, kMass);
  EXPECT_EQ(n.contacts, 1u);
  EXPECT_TRUE(n.converged);
  // The tangential mode is the stiffer: w^2 = kt (1 + 1/c) / m_eff, g = gamma_t (1 + 1/c).
  EXPECT_NEAR(n.stiffest.omega_squared, one.tangential.omega_squared, 1e-9);
  EXPECT_NEAR(n.stiffest.damping_rate, one.tangential.damping_rate, 1e-9);
  EXPECT_NEAR(n.limiting.dt_limit(), one.dt_limit(), 1e-9);  // 0.5046
  EXPECT_NEAR(one.dt_limit(), 0.5046, 1e-4);
  // The reported limit carries the safety factor on w^2 and g.
  EXPECT_NEAR(n.dt_limit(), NetworkStability::safe(one.tangential).dt_limit(), 1e-9);
  EXPECT_LT(n.dt_limit(), one.dt_limit());
  EXPECT_LE(n.stiffest.omega_squared, n.omega_squared_bound);
}

TEST(NetworkStability, OneContactNormalModeIsKnOverMeff) {
  ContactLaw law = paper_law();
  law.kt = 0.1;  // the normal mode is the stiffer; the tangential one still limits dt
  const NetworkStability n = two_disks(law);
  const ContactStability one = contact_stability(law, InertiaShape::disc, 0.0, kMass, kMass);
  EXPECT_NEAR(n.stiffest.omega_squared, law.kn / (kMass / 2.0), 1e-9);
  EXPECT_NEAR(n.stiffest.omega_squared, one.normal.omega_squared, 1e-9);
  EXPECT_NEAR(n.stiffest.damping_rate, law.gamma_n, 1e-9);  // mass-weighted: gamma_n
  // A less stiff but more damped mode (tangential, g / w^2 twice the normal one's) sets the
  // limit: the fixed point in dt finds it.
  EXPECT_STREQ(one.limiting_mode(), "tangential");
  EXPECT_NEAR(n.limiting.dt_limit(), one.dt_limit(), 1e-7);
  EXPECT_LT(n.limiting.dt_limit(), n.stiffest.dt_limit());
}

TEST(NetworkStability, NoContactsNoLimit) {
  Particles p = test::make_particles(2, kRadius);
  p.x[0] = 5.0;
  p.x[1] = 12.0;
  p.y[0] = p.y[1] = 10.0;
  const NetworkStability n = of_scene(p, 20.0, 20.0, paper_law());
  EXPECT_EQ(n.contacts, 0u);
  EXPECT_TRUE(std::isinf(n.dt_limit()));
}

// ----- (b) A free chain and a periodic ring, frictionless -----

TEST(NetworkStability, FreeChainHasTheExactTopEigenvalue) {
  // N equal disks, springs kn between neighbours, free ends: w_k^2 = (2 kn / m) (1 -
  // cos(k pi / N)), k = 0 .. N-1; the top one is k = N - 1.
  for (const int n : {2, 3, 5, 8}) {
    Particles p = test::make_particles(static_cast<std::size_t>(n), kRadius);
    const double spacing = 2.0 * kRadius - 0.01;
    for (int k = 0; k < n; ++k) {
      p.x[k] = 5.0 + k * spacing;
      p.y[k] = 10.0;
    }
    const NetworkStability s = of_scene(p, 30.0, 20.0, frictionless_law(), tight());
    const double exact = (2.0 / kMass) * (1.0 - std::cos((n - 1) * M_PI / n));
    EXPECT_EQ(s.contacts, static_cast<std::size_t>(n - 1));
    EXPECT_NEAR(s.stiffest.omega_squared / exact, 1.0, 1e-8) << n;
    // Equal masses, mass-weighted: C = (gamma_n m / 2kn) K, so g = (m / 2) w^2.
    EXPECT_NEAR(s.stiffest.damping_rate / (0.5 * kMass * exact), 1.0, 1e-8) << n;
    // Proportional damping: the stiffest mode is the limiting one.
    EXPECT_NEAR(s.limiting.dt_limit() / s.stiffest.dt_limit(), 1.0, 1e-8) << n;
    EXPECT_LE(s.stiffest.omega_squared, s.omega_squared_bound * (1 + 1e-12));
    // The default options: within the safety factor.
    const NetworkStability d = of_scene(p, 30.0, 20.0, frictionless_law());
    EXPECT_GT(d.stiffest.omega_squared * NetworkStability::kEstimateSafety, exact) << n;
    EXPECT_LE(d.stiffest.omega_squared, exact * (1 + 1e-12)) << n;
  }
}

TEST(NetworkStability, PeriodicRingHasTheExactTopEigenvalue) {
  // N (even) disks on a ring across the periodic x boundary: w_k^2 = (4 kn / m) sin^2(k
  // pi / N), top 4 kn / m (the alternating mode: twice the one-contact w^2).
  const int n = 6;
  Particles p = test::make_particles(n, kRadius);
  const double spacing = 2.0 * kRadius - 0.01;
  for (int k = 0; k < n; ++k) {
    p.x[k] = (k + 0.5) * spacing;
    p.y[k] = 5.0;
  }
  const NetworkStability s = of_scene(p, n * spacing, 10.0, frictionless_law(), tight());
  EXPECT_EQ(s.contacts, static_cast<std::size_t>(n));
  EXPECT_NEAR(s.stiffest.omega_squared / (4.0 / kMass), 1.0, 1e-8);
  const ContactStability one =
      contact_stability(frictionless_law(), InertiaShape::disc, 0.0, kMass, kMass);
  EXPECT_NEAR(s.stiffest.omega_squared / one.normal.omega_squared, 2.0, 1e-8);
  EXPECT_NEAR(s.stiffest.damping_rate / one.normal.damping_rate, 2.0, 1e-8);
}

// ----- (c) A triangular lattice, frictionless -----

TEST(NetworkStability, TriangularLatticeHasTheExactTopEigenvalue) {
  // Equal disks on a periodic triangular lattice (spacing a, nx x ny, ny even), central
  // springs: D(k) = (kn / m) sum over the 6 neighbours of (1 - cos k.d) n n^T; its largest
  // eigenvalue over the wave vectors of the periodic box is the top of M^-1 K (6 kn / m,
  // at the M point).
  const int nx = 8, ny = 8;
  const double a = 2.0 * kRadius - 0.01;
  Particles p = test::make_particles(nx * ny, kRadius);
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) {
      const int k = r * nx + c;
      p.x[k] = (c + 0.25 + 0.5 * (r % 2)) * a;
      p.y[k] = (r + 0.5) * a * std::sqrt(3.0) / 2.0;
    }
  const double lx = nx * a, ly = ny * a * std::sqrt(3.0) / 2.0;
  double exact = 0.0;
  for (int px = 0; px < nx; ++px)
    for (int qy = 0; qy < ny; ++qy) {
      const double kx = 2.0 * M_PI * px / lx, ky = 2.0 * M_PI * qy / ly;
      double dxx = 0, dxy = 0, dyy = 0;
      for (int d = 0; d < 6; ++d) {
        const double nxd = std::cos(d * M_PI / 3.0), nyd = std::sin(d * M_PI / 3.0);
        const double w = 1.0 - std::cos(a * (kx * nxd + ky * nyd));
        dxx += w * nxd * nxd;
        dxy += w * nxd * nyd;
        dyy += w * nyd * nyd;
      }
      const double top = 0.5 * (dxx + dyy) + std::sqrt(0.25 * (dxx - dyy) * (dxx - dyy) + dxy * dxy);
      exact = std::max(exact, top / kMass);
    }
  EXPECT_NEAR(exact * kMass, 6.0, 1e-12);
  const NetworkStability s = of_scene(p, lx, ly, frictionless_law(), tight());
  EXPECT_EQ(s.contacts, static_cast<std::size_t>(3 * nx * ny));
  EXPECT_NEAR(s.stiffest.omega_squared / exact, 1.0, 1e-6);
  EXPECT_LE(s.stiffest.omega_squared, s.omega_squared_bound * (1 + 1e-12));
  const NetworkStability d = of_scene(p, lx, ly, frictionless_law());
  EXPECT_GT(d.stiffest.omega_squared * NetworkStability::kEstimateSafety, exact);
  std::printf("triangular lattice: exact w^2 = %.6g, tight %.6g, default %.6g (%d iterations), "
              "Gershgorin %.6g\n",
              exact, s.stiffest.omega_squared, d.stiffest.omega_squared, d.iterations,
              d.omega_squared_bound);
}

// ----- (d) A dense packing: the single-pair limit is unsafe -----

struct Packed {
  test::Scene scene = test::relaxed_scene(16, 16, 1.15, 1e-3, 1e-3, 7);
  ContactLaw law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};  // relaxed_scene's
};

/// Kinetic energy (translational + rotational, disc) after `steps` steps at dt from the
/// packing, relative to the initial one; infinite if the run blows up.
double kinetic_growth(const Packed& pk, double dt, int steps) {
  const auto kinetic = [](const Particles& p) {
    double e = 0.0;
    for (std::size_t a = 0; a < p.size(); ++a)
      e += 0.5 * p.mass[a] * (p.vx[a] * p.vx[a] + p.vy[a] * p.vy[a]) +
           0.25 * p.mass[a] * p.radius[a] * p.radius[a] * p.omega[a] * p.omega[a];
    return e;
  };
  const double e0 = kinetic(pk.scene.particles);
  Simulation sim(pk.scene.particles, LeesEdwardsBox(pk.scene.lx, pk.scene.ly, 0.0, dt),
                 settings_of(pk.law));
  try {
    sim.run(steps);
  } catch (const NumericalInstability&) {
    return std::numeric_limits<double>::infinity();
  }
  if (first_non_finite(sim.particles()) < sim.particles().size())
    return std::numeric_limits<double>::infinity();
  return kinetic(sim.particles()) / e0;
}

TEST(NetworkStability, DensePackingNetworkLimitMakesTheOneContactLimitUnsafe) {
  const Packed pk;
  const NetworkStability net = of_scene(pk.scene.particles, pk.scene.lx, pk.scene.ly, pk.law);
  const ContactStability one =
      lightest_contact_stability(pk.scene.particles, pk.law, InertiaShape::disc, 0.0);
  EXPECT_GT(net.contacts, 256u);
  EXPECT_LT(net.dt_limit(), 0.9 * one.dt_limit());
  EXPECT_LE(net.stiffest.omega_squared, net.omega_squared_bound);
  // Deterministic: the same numbers again.
  const NetworkStability again = of_scene(pk.scene.particles, pk.scene.lx, pk.scene.ly, pk.law);
  EXPECT_EQ(again.stiffest.omega_squared, net.stiffest.omega_squared);
  EXPECT_EQ(again.dt_limit(), net.dt_limit());

  const double between = 0.5 * (net.dt_limit() + one.dt_limit());
  const int steps = 3000;
  const double unstable = kinetic_growth(pk, between, steps);
  const double stable = kinetic_growth(pk, 0.8 * net.dt_limit(), steps);
  std::printf("dense packing: %zu contacts, network w^2 = %.4g (g %.4g), limiting mode w^2 = "
              "%.4g (g %.4g), network limit %.4g (%d iterations), one-contact limit %.4g; "
              "kinetic energy x %.3g at dt = %.4g, x %.3g at dt = %.4g\n",
              net.contacts, net.stiffest.omega_squared, net.stiffest.damping_rate,
              net.limiting.omega_squared, net.limiting.damping_rate, net.dt_limit(),
              net.iterations, one.dt_limit(), unstable, between, stable, 0.8 * net.dt_limit());
  EXPECT_GT(unstable, 100.0);
  EXPECT_LT(stable, 1.0);
}

}  // namespace
}  // namespace dstmd
