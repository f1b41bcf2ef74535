// Numerical stability at the extremes of the time step (include/dstmd/engine/time_step_stability.hpp): the
// velocity-Verlet limit w^2 dt^2 + 2 g dt < 4 of a damped contact, checked against the
// engine itself just below and just above it, for the normal and the tangential mode and
// both damping conventions; the one-contact limit refused up front; and a blow-up that is
// reported instead of hanging the run.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"
#include <dstmd/engine/time_step_stability.hpp>

namespace dstmd {
namespace {

// ----- The normal mode: a compressed periodic chain -----
//
// Four equal disks on a ring along x, each overlapping both neighbours by delta0, far
// from each other in y. Its alternating mode u_j = a (-1)^j feels two contacts per disk:
// w^2 = 4 kn / m = 2 kn / m_eff and g = 2 x the one-contact rate, i.e. twice the
// coefficients of contact_stability().normal. The contacts never open (a << delta0) and
// nothing moves in y or rotates (exactly zero tangential velocity), so the chain is that
// oscillator and nothing else.
struct Chain {
  static constexpr int kN = 4;
  static constexpr double kRadius = 0.5, kOverlap = 0.01;
  double spacing() const { return 2.0 * kRadius - kOverlap; }
  Particles particles(double amplitude) const {
    Particles p = test::make_particles(kN, kRadius);
    for (int j = 0; j < kN; ++j) {
      p.x[j] = (j + 0.5) * spacing() + ((j % 2) ? -amplitude : amplitude);
      p.y[j] = 5.0;
    }
    return p;
  }
  LeesEdwardsBox box(double dt) const { return LeesEdwardsBox(kN * spacing(), 10.0, 0.0, dt); }
  /// max_j |x_j - x_j(rest)|.
  double amplitude(const Particles& p) const {
    double a = 0.0;
    for (std::size_t k = 0; k < p.size(); ++k) {
      const int j = static_cast<int>(p.id[k] - 1);
      double u = std::remainder(p.x[k] - (j + 0.5) * spacing(), kN * spacing());
      a = std::fmax(a, std::fabs(u));
    }
    return a;
  }
};

// (The time step is the box's: chain.box(dt).)
EngineSettings chain_settings(bool mass_weighted) {
  EngineSettings s;
  // dampflag 0: the tangential mode's own limit (w dt < 2, far above) does not interfere.
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 1.0, false, mass_weighted};
  return s;
}

OscillatorMode chain_alternating_mode(bool mass_weighted) {
  const double m = M_PI * Chain::kRadius * Chain::kRadius;
  const OscillatorMode one =
      contact_stability(chain_settings(mass_weighted).law, InertiaShape::disc, 0.0, m, m)
          .normal;
  return {2.0 * one.omega_squared, 2.0 * one.damping_rate};
}

/// Amplitude of the chain's alternating mode after `steps` steps at dt = factor x its limit,
/// relative to the initial amplitude.
double chain_growth(bool mass_weighted, double factor, int steps) {
  const Chain chain;
  const double a0 = 1e-9;
  const double dt = factor * chain_alternating_mode(mass_weighted).dt_limit();
  Simulation sim(chain.particles(a0), chain.box(dt), chain_settings(mass_weighted));
  sim.setup();
  sim.run(steps);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(sim.particles().vy[k], 0.0);
    EXPECT_EQ(sim.particles().omega[k], 0.0);
  }
  return chain.amplitude(sim.particles()) / a0;
}

TEST(NormalModeStability, CompressedChainIsStableJustBelowTheVerletLimitAndGrowsJustAbove) {
  for (bool weighted : {true, false}) {
    // Below: |lambda| < 1, the oscillation decays; above: one eigenvalue below -1 (about
    // -1.14 per step at 1.03 x the limit), the oscillation grows by orders of magnitude.
    EXPECT_LT(chain_growth(weighted, 0.97, 200), 1e-3) << "mass-weighted " << weighted;
    EXPECT_GT(chain_growth(weighted, 1.03, 200), 1e3) << "mass-weighted " << weighted;
  }
}

TEST(NormalModeStability, ChainLimitIsBelowTheOneContactLimit) {
  // A network is stiffer than one contact: the one-contact check is necessary only.
  const double m = M_PI * 0.25;
  const ContactStability one =
      contact_stability(chain_settings(true).law, InertiaShape::disc, 0.0, m, m);
  EXPECT_LT(chain_alternating_mode(true).dt_limit(), 0.7 * one.normal.dt_limit());
}

// ----- The tangential mode, rotations included -----
//
// One sticking contact: two disks overlapping by 0.1 with a normal spring so soft that they
// stay in contact for the whole test, friction high enough that the contact sticks, and
// equal spins that load the tangential spring. The elongation xi oscillates with
// w^2 = kt (1/m_a + 1/m_b + R_a^2/I_a + R_b^2/I_b) and the matching damping rate
// (contact_stability().tangential) while the pair settles into a rigid rotation with
// xi = 0. Only the stable side can be run: the engine refuses dt above this limit.
struct TangentialCase {
  double ra, rb;
  InertiaShape shape;
  bool mass_weighted;
  bool dampflag;
};

ContactLaw tangential_law(const TangentialCase& c) {
  return ContactLaw{1e-8, 0.5, 0.0, 1.0, 1e12, c.dampflag, c.mass_weighted};
}

/// |xi| after `steps` steps at dt = factor x the one-contact limit, relative to its largest
/// value on the way.
double one_contact_tangential_decay(const TangentialCase& c, double factor, int steps) {
  Particles p = test::make_particles(2, c.ra);
  p.radius[1] = c.rb;
  p.mass[1] = M_PI * c.rb * c.rb;
  p.x[0] = 5.0, p.y[0] = 5.0;
  p.x[1] = 5.0 + c.ra + c.rb - 0.1, p.y[1] = 5.0;
  p.omega[0] = 1e-9, p.omega[1] = 1e-9;
  EngineSettings s;
  s.law = tangential_law(c);
  s.inertia = c.shape;
  const double dt = factor * contact_stability(s.law, c.shape, 0.0, p.mass[0], p.mass[1]).dt_limit();
  Simulation sim(p, LeesEdwardsBox(20.0, 20.0, 0.0, dt), s);
  sim.setup();
  double largest = 0.0, now = 0.0;
  for (int k = 0; k < steps; ++k) {
    sim.run(1);
    const VerletList& l = sim.verlet_list();
    EXPECT_EQ(l.size(), 1u);
    now = std::hypot(l.history_x[0], l.history_y[0]);
    largest = std::fmax(largest, now);
  }
  EXPECT_GT(largest, 0.0);
  return now / largest;
}

TEST(TangentialModeStability, OneStickingContactIsStableJustBelowItsLimit) {
  const TangentialCase cases[] = {
      {0.5, 0.5, InertiaShape::disc, true, true},     // the paper's small-small contact
      {0.5, 0.7, InertiaShape::sphere, false, true},  // raw damping, unequal masses
      {0.7, 0.5, InertiaShape::disc, true, false},    // dampflag 0: w dt < 2, undamped
  };
  for (const TangentialCase& c : cases) {
    // The normal spring is too soft to matter: the tangential mode sets the limit.
    EXPECT_STREQ(
        contact_stability(tangential_law(c), c.shape, 0.0, M_PI * c.ra * c.ra, M_PI * c.rb * c.rb)
            .limiting_mode(),
        "tangential");
    // Undamped, the stable side neither grows nor decays: bounded is the test.
    EXPECT_LT(one_contact_tangential_decay(c, 0.97, 400), c.dampflag ? 1e-6 : 1.0 + 1e-9)
        << "radii " << c.ra << "," << c.rb;
  }
}

// Above the limit: the chain again, now spinning. Uniform spins Omega load all four
// contacts alike (xi' = 2 R Omega), each disk takes the torque of two contacts, so
// xi'' = -(4 R^2 / I)(kt xi + [m_eff] gamma_t xi'): w^2 and g are 2 / (1 + c) times those of
// one contact (I = c m R^2), i.e. 4/3 for discs. That is above the one-contact limit's
// reach and below it, so the engine accepts both sides.
double chain_spin_growth(InertiaShape shape, bool mass_weighted, double factor, int steps) {
  const Chain chain;
  const double m = M_PI * Chain::kRadius * Chain::kRadius, c = inertia_factor(shape);
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 1.0, true, mass_weighted};
  s.inertia = shape;
  const OscillatorMode one = contact_stability(s.law, shape, 0.0, m, m).tangential;
  const OscillatorMode spin{2.0 / (1.0 + c) * one.omega_squared,
                            2.0 / (1.0 + c) * one.damping_rate};
  const double dt = factor * spin.dt_limit();
  Particles p = chain.particles(0.0);
  const double w0 = 1e-9;
  for (int j = 0; j < Chain::kN; ++j) p.omega[j] = w0;
  Simulation sim(p, chain.box(dt), s);
  sim.setup();
  sim.run(steps);
  double w = 0.0;
  for (int j = 0; j < Chain::kN; ++j) w = std::fmax(w, std::fabs(sim.particles().omega[j]));
  return w / w0;
}

TEST(TangentialModeStability, SpinningChainIsStableJustBelowTheVerletLimitAndGrowsJustAbove) {
  for (InertiaShape shape : {InertiaShape::disc, InertiaShape::sphere}) {
    for (bool weighted : {true, false}) {
      EXPECT_LT(chain_spin_growth(shape, weighted, 0.97, 300), 1e-3)
          << "sphere " << (shape == InertiaShape::sphere) << " mass-weighted " << weighted;
      EXPECT_GT(chain_spin_growth(shape, weighted, 1.03, 300), 1e3)
          << "sphere " << (shape == InertiaShape::sphere) << " mass-weighted " << weighted;
    }
  }
}

// ----- The limit at the paper's parameters, and the guards -----

TEST(OneContactLimit, PaperParametersAreLimitedByTheTangentialMode) {
  const double m = M_PI * 0.25;  // small disks, density 1 per unit area
  const ContactStability s = contact_stability(ContactLaw{}, InertiaShape::disc, 0.0, m, m);
  // w_t^2 = 3 kt / m_eff = 6 kt / m, g_t = 3 gamma_t: (sqrt(9 + 4 w_t^2) - 3) / w_t^2.
  const double wt2 = 6.0 * 0.5 / m;
  EXPECT_NEAR(s.tangential.dt_limit(), (std::sqrt(9.0 + 4.0 * wt2) - 3.0) / wt2, 1e-15);
  EXPECT_STREQ(s.limiting_mode(), "tangential");
  // The paper's dt = 0.05 is a tenth of it and t_c / 41 (SPEC.md: t_c = 2.07).
  EXPECT_NEAR(s.dt_limit(), 0.5046, 1e-4);
  EXPECT_NEAR(s.normal.contact_time(), 2.07, 0.005);
  // Without a spring the limit is the dashpot's alone, without either there is none.
  EXPECT_DOUBLE_EQ((OscillatorMode{0.0, 4.0}.dt_limit()), 0.5);
  EXPECT_TRUE(std::isinf(OscillatorMode{}.dt_limit()));
  EXPECT_DOUBLE_EQ((OscillatorMode{1.0, 0.0}.dt_limit()), 2.0);
}

TEST(OneContactLimit, EngineRefusesATimeStepAtOrAboveIt) {
  const Chain chain;
  EngineSettings s = chain_settings(true);
  const double m = M_PI * 0.25;
  double dt = contact_stability(s.law, s.inertia, 0.0, m, m).dt_limit();
  try {
    Simulation sim(chain.particles(0.0), chain.box(dt), s);
    FAIL() << "dt at the limit was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
  }
  dt = std::nextafter(dt, 0.0);
  EXPECT_NO_THROW(Simulation(chain.particles(0.0), chain.box(dt), s));
}

TEST(BlowUp, AParticleFlungAcrossTheBoxStopsTheStep) {
  // An integration that has blown up moves particles by box lengths per step; the skin
  // check that runs every step turns that into an error naming the step instead of forces
  // from a meaningless list (and, before this check, a wrap that looped forever on an
  // overflowing coordinate).
  test::Scene scene = test::lattice_scene(8, 8, 1.15, 0.02, 0.01, 0.01, 3);
  EngineSettings s;
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05), s);
  sim.setup();
  sim.run(10);
  sim.mutable_particles().vx[5] = 1e300;
  try {
    sim.run(5);
    FAIL() << "no error";
  } catch (const NumericalInstability& e) {
    EXPECT_EQ(e.step(), 11);
    EXPECT_NE(std::string(e.what()).find("numerical instability at step 11"), std::string::npos)
        << e.what();
  }
}

TEST(BlowUp, ANaNFromCoincidentCentresStopsTheNextStep) {
  // Two disks with the same centre: the contact normal is 0/0 and every number that
  // touches it becomes NaN. The skin check's maxima would drop a NaN (max and min
  // comparisons are false); they keep it, and the next step reports it.
  for (KernelIsa isa : {KernelIsa::reference, KernelIsa::automatic}) {
    test::Scene scene = test::lattice_scene(8, 8, 1.15, 0.02, 0.01, 0.01, 5);
    scene.particles.x[1] = scene.particles.x[0];
    scene.particles.y[1] = scene.particles.y[0];
    EngineSettings s;
    s.kernel = isa;
    Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05), s);
    sim.setup();
    try {
      sim.run(50);
      FAIL() << "the NaN went unnoticed";
    } catch (const NumericalInstability& e) {
      EXPECT_EQ(e.step(), 1) << e.what();
    }
  }
}

TEST(BlowUp, DisplacementMaximaKeepANaN) {
  DisplacementMaxima m;
  m.add(0.5);
  m.add(std::nan(""));
  m.add(2.0);
  EXPECT_TRUE(std::isnan(m.first));
  DisplacementMaxima other;
  other.add(3.0);
  other.merge(m);
  EXPECT_TRUE(std::isnan(other.first));
}

TEST(BlowUp, WrappingAFarOrNonFiniteParticleThrowsInsteadOfLooping) {
  const LeesEdwardsBox box(10.0, 10.0, 1e-3, 0.05);
  for (double y : {1e300, std::nan(""), 5e4}) {
    Particles p = test::make_particles(2, 0.5);
    p.x[0] = 1.0, p.y[0] = 1.0;
    p.x[1] = 3.0, p.y[1] = y;
    EXPECT_THROW(wrap_into_primary_cell(p, box, 0.5, 7), NumericalInstability) << y;
  }
  // A few boxes away is a data file's business, not an error.
  Particles p = test::make_particles(1, 0.5);
  p.x[0] = -35.0, p.y[0] = 42.0;
  EXPECT_NO_THROW(wrap_into_primary_cell(p, box, 0.5, 7));
  EXPECT_GE(p.y[0], 0.0);
  EXPECT_LT(p.y[0], 10.0);
}

TEST(BlowUp, NonFiniteStateIsFound) {
  Particles p = test::make_particles(3, 0.5);
  EXPECT_EQ(first_non_finite(p), 3u);
  p.omega[1] = std::nan("");
  EXPECT_EQ(first_non_finite(p), 1u);
  p.vx[0] = -INFINITY;
  EXPECT_EQ(first_non_finite(p), 0u);
}

}  // namespace
}  // namespace dstmd
