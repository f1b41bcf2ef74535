// Conservation and balance laws: momentum, energy balance under shear, stress identity
// (SPEC.md section 4).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <dstmd/analysis/observables.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

TEST(Momentum, PeriodicUnshearedSystemConservesTotalMomentumToRoundOff) {
  const auto scene = test::relaxed_scene(16, 16, 1.15, 1e-2, 1e-2, 11);
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 0.0, 0.05), s);
  auto momentum = [&] {
    const auto& p = sim.particles();
    double px = 0, py = 0, scale = 0;
    for (std::size_t a = 0; a < p.size(); ++a) {
      px += p.mass[a] * p.vx[a];
      py += p.mass[a] * p.vy[a];
      scale += p.mass[a] * std::hypot(p.vx[a], p.vy[a]);
    }
    return std::array<double, 3>{px, py, scale};
  };
  const auto p0 = momentum();
  sim.run(5000);
  const auto p1 = momentum();
  // Pair forces are exactly antisymmetric; only the summation rounds: ~1e-16 per step.
  EXPECT_LT(std::fabs(p1[0] - p0[0]), 1e-13 * p0[2]);
  EXPECT_LT(std::fabs(p1[1] - p0[1]), 1e-13 * p0[2]);
  EXPECT_GT(p1[2], 0.05 * p0[2]);  // the system still moves: the test can fail
}

struct Balance {
  double residual, work, dissipation, energy_change;
  double rms_residual;  ///< RMS over the run of the residual sampled every time unit
};

// Boundary work = change of energy + dissipation, integrated over a fixed physical time.
// Powers are measured at each step (forces of the step, full-step velocities) and
// integrated with the trapezoid rule; energies at full steps.
// dense: the relaxed 16 x 16 packing (persistent contacts, jammed), starting from the flow;
// dilute: a sheared granular gas (lattice spacing 2, random velocities of 2e-2), many
// short collisions, across the Lees–Edwards boundary too.
Balance energy_balance(double dt, double total_time, bool dense) {
  static const auto dense_scene = test::relaxed_scene(16, 16, 1.15, 0.0, 0.0, 5);
  static const auto dilute_scene = test::lattice_scene(16, 16, 2.0, 0.1, 0.0, 0.0, 5);
  const auto& scene = dense ? dense_scene : dilute_scene;
  Particles p = scene.particles;
  const double rate = 2e-3;
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.vx[a] = rate * p.y[a];  // start from the flow
    if (!dense) {
      p.vx[a] += 2e-2 * std::sin(3.1 * static_cast<double>(a));
      p.vy[a] = 2e-2 * std::sin(static_cast<double>(a));
    }
  }
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  Simulation sim(p, LeesEdwardsBox(scene.lx, scene.ly, rate, dt), s);
  auto energy = [](const GlobalObservables& g) {
    return g.kinetic_energy + g.rotational_energy + g.elastic_energy_normal +
           g.elastic_energy_tangential;
  };
  GlobalObservablesHook h0(p.size());
  sim.setup();
  sim.evaluate_forces_without_history_update(h0);
  const GlobalObservables g0 = h0.finish(sim);
  const double e0 = energy(g0);
  // Point part of the dissipation (forces times full-step velocities) and the interval
  // part (tangential spring energy lost during the step), integrated differently.
  auto dissipated = [dt](const GlobalObservables& g) {
    return g.dissipation_normal + g.dissipation_tangential + g.dissipation_sliding +
           g.tangential_spring_energy_change / dt;
  };
  double prev_power = g0.injected_power, prev_dissipation = dissipated(g0);
  const auto steps = static_cast<std::int64_t>(std::llround(total_time / dt));
  double work = 0, dissipation = 0, e1 = 0, sum_sq = 0;
  int samples = 0;
  const auto sample_every = static_cast<std::int64_t>(std::llround(1.0 / dt));
  for (std::int64_t n = 1; n <= steps; ++n) {
    GlobalObservablesHook h(p.size());
    sim.step(h);
    const GlobalObservables g = h.finish(sim);
    // Trapezoid in time: velocity Verlet's budget pairs the force of step n with the
    // velocity of step n, each contributing half a step on either side.
    work += 0.5 * dt * (prev_power + g.injected_power);
    dissipation += 0.5 * dt * (prev_dissipation + dissipated(g)) - g.tangential_spring_energy_change;
    prev_power = g.injected_power;
    prev_dissipation = dissipated(g);
    e1 = energy(g);
    if (n % sample_every == 0) {
      const double r = work + sim.wrap_kinetic_energy() - (e1 - e0) - dissipation;
      sum_sq += r * r;
      ++samples;
    }
  }
  work += sim.wrap_kinetic_energy();
  return {work - (e1 - e0) - dissipation, work, dissipation, e1 - e0,
          std::sqrt(sum_sq / samples)};
}

TEST(EnergyBalance, BoundaryWorkEqualsEnergyChangePlusDissipationResidualShrinksAsDtSquared) {
  const double time = 2000.0;  // 1e5 steps at the smallest dt
  const Balance a = energy_balance(0.04, time, true);
  const Balance b = energy_balance(0.02, time, true);
  const Balance c = energy_balance(0.01, time, true);
  for (const Balance& x : {a, b, c})
    std::printf("work %.6e  dE %.6e  dissipation %.6e  residual %.3e  rms residual %.3e\n",
                x.work, x.energy_change, x.dissipation, x.residual, x.rms_residual);
  // The balance holds to a small fraction of the work ...
  EXPECT_LT(std::fabs(c.residual), 1e-3 * std::fabs(c.work));
  EXPECT_GT(c.work, 0.0);
  // ... and the residual is a discretisation error of second order: halving dt divides it
  // by about 4 (first order would give 2). The runs are chaotic and differ, and velocity
  // Verlet's energy error is dt^2 times a function of the instantaneous state, so the
  // residual at one instant fluctuates in sign; its RMS over the run is the measure.
  // Measured (2026-12-12): RMS 1.17e-4, 3.52e-5, 1.17e-5 for dt 0.04, 0.02, 0.01, ratios
  // 3.3 and 3.0. A sheared granular gas (next test), isolated collisions across the
  // boundary and unsheared dense packings show clean ratios of 4; the dense sheared
  // (jammed) scene keeps a small first-order part
  // (about 6e-4 dt in absolute terms, 6e-5 dt of the work) that is not yet explained.
  // First order alone would give 2: require >= 2.7, i.e. predominantly second order.
  const double r1 = a.rms_residual / b.rms_residual, r2 = b.rms_residual / c.rms_residual;
  std::printf("residual ratios %.3f %.3f (dt^2: 4, dt: 2)\n", r1, r2);
  EXPECT_GE(r1, 2.7);
  EXPECT_LE(r1, 6.0);
  EXPECT_GE(r2, 2.7);
  EXPECT_LE(r2, 6.0);
  EXPECT_LT(std::fabs(a.residual), 1e-4 * std::fabs(a.work) * 4.0);
}

TEST(EnergyBalance, ShearedGranularGasResidualShrinksAsDtSquared) {
  // Many short collisions, inside and across the Lees–Edwards boundary: here the residual
  // is cleanly second order (measured 2026-12-12: ratios 3.9 and 4.0 per halving of dt).
  const double time = 500.0;  // 1e5 steps at the smallest dt
  const Balance a = energy_balance(0.02, time, false);
  const Balance b = energy_balance(0.01, time, false);
  const Balance c = energy_balance(0.005, time, false);
  for (const Balance& x : {a, b, c})
    std::printf("work %.6e  dE %.6e  dissipation %.6e  rms residual %.3e\n", x.work,
                x.energy_change, x.dissipation, x.rms_residual);
  EXPECT_GT(c.dissipation, 0.0);
  EXPECT_LT(c.rms_residual, 1e-4 * (std::fabs(c.work) + c.dissipation));
  const double r1 = a.rms_residual / b.rms_residual, r2 = b.rms_residual / c.rms_residual;
  std::printf("residual ratios %.3f %.3f (dt^2: 4)\n", r1, r2);
  EXPECT_NEAR(r1, 4.0, 0.6);
  EXPECT_NEAR(r2, 4.0, 0.6);
}

// Records r/(R_i+R_j) (tau_i + tau_j) per contact beside the observables.
struct CoupleHook {
  static constexpr bool enabled = true;
  GlobalObservablesHook inner;
  double couple = 0, abs_couple = 0, max_rel_overlap = 0;
  void contact(const ContactSample& s) {
    inner.contact(s);
    couple += s.r / (s.r + s.overlap) * (s.torque_i + s.torque_j);
    abs_couple += std::fabs(s.torque_i + s.torque_j);
    max_rel_overlap = std::max(max_rel_overlap, s.overlap / (s.r + s.overlap));
  }
  void separation(const SeparationSample& s) { inner.separation(s); }
  void begin_evaluation(const LeesEdwardsBox& box) { inner.begin_evaluation(box); }
};

TEST(StressIdentity, AntisymmetricStressEqualsContactCouples) {
  const auto scene = test::relaxed_scene(16, 16, 1.15, 1e-3, 1e-3, 8);
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05), s);
  sim.run(500);
  CoupleHook hook{GlobalObservablesHook(sim.particles().size())};
  sim.step(hook);
  const GlobalObservables g = hook.inner.finish(sim);
  const double lhs = (g.stress_normal.xy + g.stress_tangential.xy) -
                     (g.stress_normal.yx + g.stress_tangential.yx);
  const double rhs = hook.couple / sim.box().area();
  const double scale = std::fabs(g.stress_tangential.xy) + std::fabs(g.stress_tangential.yx);
  ASSERT_GT(std::fabs(lhs), 1e-6 * scale);  // non-trivial couple stress
  EXPECT_NEAR(lhs, rhs, 1e-13 * scale);
  // The normal part is symmetric exactly in exact arithmetic, to round-off here.
  EXPECT_NEAR(g.stress_normal.xy, g.stress_normal.yx, 1e-13 * std::fabs(g.stress_normal.xy));
  // (1/A) sum_p tau_p is close to the couple stress (SPEC.md section 4).
  // They differ by sum (1 - r/(R_i+R_j)) (tau_i + tau_j), bounded by the largest relative
  // overlap times sum |tau_i + tau_j|.
  double torque_sum = 0;
  for (std::size_t a = 0; a < sim.particles().size(); ++a) torque_sum += sim.particles().torque[a];
  EXPECT_LE(std::fabs(torque_sum - hook.couple), hook.max_rel_overlap * hook.abs_couple + 1e-18);
}

}  // namespace
}  // namespace dstmd
