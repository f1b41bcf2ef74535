// Analysis hooks together: per-particle torque and shear stress (SPEC.md section 6) against
// the engine's own sums and the global stress, hook composition, and the promise that
// hooks never change the trajectory (ARCHITECTURE.md, "Analysis hooks").
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstring>
#include <vector>

#include <dstmd/engine/hook_composition.hpp>
#include <dstmd/analysis/observables.hpp>
#include <dstmd/analysis/particle_stress.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/analysis/strip_stress.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

struct ContactRecorder {
  static constexpr bool enabled = true;
  std::vector<ContactSample> contacts;
  std::size_t separations = 0;
  void contact(const ContactSample& s) { contacts.push_back(s); }
  void separation(const SeparationSample&) { ++separations; }
};

EngineSettings shear_settings(KernelIsa kernel = KernelIsa::automatic) {
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  s.kernel = kernel;
  return s;
}

const test::Scene& dense_scene() {
  static const test::Scene scene = test::relaxed_scene(24, 20, 1.15, 1e-3, 1e-3, 21);
  return scene;
}

LeesEdwardsBox shear_box() {
  return LeesEdwardsBox(dense_scene().lx, dense_scene().ly, 1e-3, 0.05);
}

// --- composition ------------------------------------------------------------------------

static_assert(!CompositeHook<>::enabled);
static_assert(!CompositeHook<NoHook>::enabled);
static_assert(!CompositeHook<NoHook, NoHook>::enabled);
static_assert(CompositeHook<NoHook, ContactRecorder>::enabled);
static_assert(CompositeHook<GlobalObservablesHook, StripStressHook, ParticleStressHook>::enabled);
static_assert(CompositeHook<CompositeHook<NoHook>, ContactRecorder>::enabled);

TEST(CompositeHook, ForwardsEverySampleToEachEnabledMemberInOrder) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  sim.run(200);
  ContactRecorder first, second, inner;
  NoHook none;
  CompositeHook nested(none, inner);
  CompositeHook hooks(first, none, nested, second);
  sim.step(hooks);
  ASSERT_GT(first.contacts.size(), 400u);
  ASSERT_EQ(second.contacts.size(), first.contacts.size());
  ASSERT_EQ(inner.contacts.size(), first.contacts.size());
  EXPECT_EQ(second.separations, first.separations);
  for (std::size_t c = 0; c < first.contacts.size(); ++c) {
    EXPECT_EQ(std::memcmp(&first.contacts[c], &second.contacts[c], sizeof(ContactSample)), 0);
    EXPECT_EQ(first.contacts[c].pair, inner.contacts[c].pair);
  }
  EXPECT_EQ(&hooks.get<0>(), &first);
  EXPECT_EQ(&hooks.get<3>(), &second);
  // A composite of disabled hooks is disabled: the step runs the unhooked path.
  CompositeHook nothing(none, none);
  sim.step(nothing);
}

// --- per-particle torque and shear stress ------------------------------------------------

struct HookedStep {
  GlobalObservables global;
  ParticleStress particles;
  ContactRecorder recorder;
};

HookedStep sheared_sample(Simulation& sim) {
  const std::size_t n = sim.particles().size();
  GlobalObservablesHook global(n);
  ParticleStressHook per_particle(n);
  HookedStep out;
  CompositeHook hooks(global, per_particle, out.recorder);
  sim.step(hooks);
  out.global = global.finish(sim);
  out.particles = per_particle.finish(sim);
  return out;
}

/// Forwards to a GlobalObservablesHook through the serial interface only (it does not
/// observe in the kernel): the Simulation records every contact's sample and replays the
/// chunks in order on one thread.
struct SerialOnly {
  static constexpr bool enabled = true;
  GlobalObservablesHook* hook;
  void contact(const ContactSample& s) { hook->contact(s); }
  void separation(const SeparationSample& s) { hook->separation(s); }
  void begin_evaluation(const LeesEdwardsBox& box) { hook->begin_evaluation(box); }
};
static_assert(observes_in_kernel<GlobalObservablesHook>::value &&
              !observes_in_kernel<SerialOnly>::value);

std::vector<double> observable_values(const GlobalObservables& g) {
  return {g.stress_normal.xx,     g.stress_normal.xy,      g.stress_normal.yx,
          g.stress_normal.yy,     g.stress_tangential.xx,  g.stress_tangential.xy,
          g.stress_tangential.yx, g.stress_tangential.yy,  g.stress_kinetic.xx,
          g.stress_kinetic.xy,    g.stress_kinetic.yy,     g.pressure,
          g.coordination,         g.coordination_no_rattlers, g.kinetic_energy,
          g.rotational_energy,    g.elastic_energy_normal, g.elastic_energy_tangential,
          g.granular_temperature, g.injected_power,        g.dissipation_normal,
          g.dissipation_tangential, g.dissipation_sliding, g.torque_mean};
}

class KernelObservations : public ::testing::TestWithParam<KernelIsa> {};

TEST_P(KernelObservations, AgreeWithSerialSamplesAndAreThreadCountIndependent) {
  // ~9000 pairs: 18 chunks of 512, observed on two threads into per-chunk sums and
  // per-thread records, against every contact's sample replayed serially.
  const KernelIsa kernel = GetParam();
  if (!isa_available(kernel)) GTEST_SKIP() << isa_name(kernel) << " not available";
  static const test::Scene big = test::relaxed_scene(64, 64, 1.15, 1e-3, 1e-3, 5, 1500);
  const LeesEdwardsBox box(big.lx, big.ly, 2e-3, 0.05);
  Simulation sim(big.particles, box, shear_settings(kernel));
  sim.run(200);
  ASSERT_GT(sim.verlet_list().size(), 8u * 512u);
  const std::size_t n = sim.particles().size();
  const int saved = omp_get_max_threads();
  std::vector<GlobalObservables> in_kernel;
  GlobalObservablesHook reused(n);  // reset between samples, as the driver does
  for (int threads : {1, 2, 2}) {
    omp_set_num_threads(threads);
    Simulation copy = sim;
    reused.reset();
    copy.step(reused);
    in_kernel.push_back(reused.finish(copy));
  }
  omp_set_num_threads(2);
  Simulation copy = sim;
  GlobalObservablesHook inner(n);
  SerialOnly serial{&inner};
  copy.step(serial);
  const GlobalObservables reference = inner.finish(copy);
  omp_set_num_threads(saved);

  const std::vector<double> one = observable_values(in_kernel[0]);
  const std::vector<double> two = observable_values(in_kernel[1]);
  const std::vector<double> again = observable_values(in_kernel[2]);
  const std::vector<double> ref = observable_values(reference);
  EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)), 0)
      << "chunk sums must be added in chunk order, whatever the thread count";
  EXPECT_EQ(std::memcmp(two.data(), again.data(), two.size() * sizeof(double)), 0)
      << "a reused hook must forget the previous sample";
  EXPECT_EQ(in_kernel[0].contacts, reference.contacts);
  EXPECT_EQ(in_kernel[0].rattlers, reference.rattlers);
  EXPECT_GT(reference.contacts, 4000);
  EXPECT_NE(reference.dissipation_sliding, 0.0);
  // The same terms summed in another association (lane-wise in the vector kernels, with
  // fused multiply-adds): equal to round-off.
  for (std::size_t k = 0; k < ref.size(); ++k)
    EXPECT_NEAR(one[k], ref[k], 1e-12 * std::fabs(ref[k]) + 1e-300) << "value " << k;
}

INSTANTIATE_TEST_SUITE_P(Isa, KernelObservations,
                         ::testing::Values(KernelIsa::reference, KernelIsa::sse2, KernelIsa::avx2,
                                           KernelIsa::avx512),
                         [](const auto& info) { return std::string(isa_name(info.param)); });

TEST(ParticleStress, TorquesEqualTheEngineTorquesToRoundOff) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  sim.run(300);
  const HookedStep h = sheared_sample(sim);
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  std::vector<double> magnitude(n, 0.0);  // sum of |contact torques| per particle
  std::vector<std::int32_t> contacts(n, 0);
  std::int64_t image_contacts = 0;
  for (const ContactSample& c : h.recorder.contacts) {
    magnitude[c.i] += std::fabs(c.torque_i);
    magnitude[c.j] += std::fabs(c.torque_j);
    ++contacts[c.i];
    ++contacts[c.j];
    image_contacts += shift_ky(c.shift) != 0;
  }
  ASSERT_GT(image_contacts, 5);  // contacts across the Lees–Edwards boundary are included
  ASSERT_EQ(h.particles.torque.size(), n);
  double sum_magnitude = 0;
  std::int64_t total = 0;
  int spinning = 0;
  for (std::size_t a = 0; a < n; ++a) {
    // Same terms as the engine's reduction, summed in pair order instead of partner-id
    // order: equal to a few ulps of the largest term.
    EXPECT_NEAR(h.particles.torque[a], p.torque[a], 1e-15 * magnitude[a] * (contacts[a] + 1)) << a;
    EXPECT_EQ(h.particles.contacts[a], contacts[a]);
    EXPECT_EQ(h.particles.id[a], p.id[a]);
    sum_magnitude += magnitude[a];
    total += h.particles.contacts[a];
    spinning += p.torque[a] != 0.0;
  }
  EXPECT_GT(spinning, static_cast<int>(n / 2));
  EXPECT_EQ(total, 2 * h.global.contacts);
  // T = (1/N) sum tau_i, the same as the global observable (from Particles::torque).
  EXPECT_NEAR(h.particles.mean_torque, h.global.torque_mean, 1e-14 * sum_magnitude / n);
}

TEST(ParticleStress, AreaWeightedSumIsTheGlobalContactShearStress) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  sim.run(300);
  const HookedStep h = sheared_sample(sim);
  const Particles& p = sim.particles();
  const std::size_t n = p.size();
  // Each contact's r_x f_y appears on both particles, with the 1/2 of s_i:
  //   sum_i a_i s_i = -(1/2) sum_i sum_{c on i} r_x f_y = -sum_c r_x f_y
  //                 = A (sigma_xy,n + sigma_xy,t)          (SPEC.md sections 4, 6).
  std::vector<double> moment(n, 0.0);
  double scale = 0;
  for (const ContactSample& c : h.recorder.contacts) {
    const double rxfy = c.dx * (c.fny + c.fty);
    moment[c.i] += rxfy;
    moment[c.j] += rxfy;
    scale += std::fabs(rxfy);
  }
  double weighted = 0, particle_area = 0;
  for (std::size_t a = 0; a < n; ++a) {
    const double area = M_PI * p.radius[a] * p.radius[a];
    // The definition, term by term in the hook's order: bitwise.
    EXPECT_EQ(h.particles.shear_stress[a], -moment[a] / (2.0 * area)) << a;
    weighted += area * h.particles.shear_stress[a];
    particle_area += area;
  }
  const double box_area = sim.box().area();
  const double sigma_xy = h.global.stress_normal.xy + h.global.stress_tangential.xy;
  ASSERT_GT(std::fabs(sigma_xy) * box_area, 1e-6 * scale);  // non-trivial shear stress
  EXPECT_NEAR(weighted, box_area * sigma_xy, 1e-13 * scale);
  // Hence the area-weighted mean of s_i is sigma_xy / phi, not sigma_xy.
  const double phi = particle_area / box_area;
  EXPECT_NEAR(weighted / particle_area, sigma_xy / phi, 1e-13 * scale / particle_area);
}

TEST(ParticleStress, SecondMomentsAndCorrelations) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  sim.run(300);
  const HookedStep h = sheared_sample(sim);
  const ParticleStress& ps = h.particles;
  const std::size_t n = ps.torque.size();
  double tau2 = 0, s2 = 0;
  for (std::size_t a = 0; a < n; ++a) {
    tau2 += ps.torque[a] * ps.torque[a];
    s2 += ps.shear_stress[a] * ps.shear_stress[a];
  }
  EXPECT_NEAR(ps.torque_second_moment, tau2 / n, 1e-14 * tau2 / n);
  EXPECT_NEAR(ps.shear_stress_second_moment, s2 / n, 1e-14 * s2 / n);
  EXPECT_GT(ps.torque_second_moment, 0.0);
  EXPECT_EQ(ps.stress_torque_correlation, correlation_coefficient(ps.shear_stress, ps.torque));
  EXPECT_GE(ps.stress_torque_correlation, -1.0);
  EXPECT_LE(ps.stress_torque_correlation, 1.0);
  EXPECT_GE(ps.squared_stress_torque_correlation, -1.0);
  EXPECT_LE(ps.squared_stress_torque_correlation, 1.0);
  EXPECT_EQ(ps.step, sim.step_count());
  EXPECT_DOUBLE_EQ(ps.boundary_displacement, ps.strain * sim.box().ly());
  std::printf("<tau^2> %.4e  <s^2> %.4e  corr(s, tau) %.4f  corr(s^2, tau^2) %.4f\n",
              ps.torque_second_moment, ps.shear_stress_second_moment, ps.stress_torque_correlation,
              ps.squared_stress_torque_correlation);
}

TEST(CorrelationCoefficient, KnownSeries) {
  const std::vector<double> a = {1, 2, 3, 4, 5};
  const std::vector<double> up = {3, 5, 7, 9, 11}, down = {-1, -2, -3, -4, -5};
  const std::vector<double> flat = {2, 2, 2, 2, 2}, orthogonal = {1, -1, 0, -1, 1};
  EXPECT_NEAR(correlation_coefficient(a, up), 1.0, 1e-15);
  EXPECT_NEAR(correlation_coefficient(a, down), -1.0, 1e-15);
  EXPECT_NEAR(correlation_coefficient(a, orthogonal), 0.0, 1e-15);
  EXPECT_TRUE(std::isnan(correlation_coefficient(a, flat)));
  EXPECT_TRUE(std::isnan(correlation_coefficient({1.0}, {2.0})));
  EXPECT_THROW(correlation_coefficient(a, {1.0, 2.0}), std::invalid_argument);
}

TEST(GlobalObservablesHook, FinishRejectsAnotherParticleCount) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  GlobalObservablesHook wrong(sim.particles().size() + 1);
  sim.step(wrong);
  EXPECT_THROW(wrong.finish(sim), std::invalid_argument);
}

TEST(GlobalObservablesHook, SecondEvaluationWithoutResetIsRejected) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  GlobalObservablesHook hook(sim.particles().size());
  sim.step(hook);
  const GlobalObservables first = hook.finish(sim);
  EXPECT_GT(first.contacts, 0);
  const std::int64_t step = sim.step_count();
  const double x0 = sim.particles().x[0];
  EXPECT_THROW(sim.step(hook), std::logic_error);
  EXPECT_EQ(sim.step_count(), step);  // rejected before the step changed anything
  EXPECT_EQ(sim.particles().x[0], x0);
  EXPECT_TRUE(sim.forces_valid());
  hook.reset();
  sim.step(hook);
  EXPECT_GT(hook.finish(sim).contacts, 0);
}

TEST(ParticleStress, FinishRejectsAnotherParticleCount) {
  Simulation sim(dense_scene().particles, shear_box(), shear_settings());
  ParticleStressHook wrong(sim.particles().size() + 1);
  EXPECT_THROW(wrong.finish(sim), std::invalid_argument);
}

// --- hooks on and off: the same trajectory, bit for bit ----------------------------------

template <class T>
bool same_bits(const T& a, const T& b, std::size_t n) {
  return std::memcmp(a.data(), b.data(), n * sizeof(a[0])) == 0;
}

class HooksDoNotChangeTheTrajectory : public ::testing::TestWithParam<KernelIsa> {};

TEST_P(HooksDoNotChangeTheTrajectory, HookedStepsEveryTenStepsVersusNoHook) {
  const KernelIsa kernel = GetParam();
  if (!isa_available(kernel)) GTEST_SKIP() << isa_name(kernel) << " not available";
  Simulation hooked(dense_scene().particles, shear_box(), shear_settings(kernel));
  Simulation plain(dense_scene().particles, shear_box(), shear_settings(kernel));
  const std::size_t n = hooked.particles().size();
  double sigma_sum = 0;  // use the results, so nothing can be optimised away
  for (int s = 1; s <= 300; ++s) {
    if (s % 20 == 10) {
      // The global observables alone: observed in the kernel (Recording::observations).
      GlobalObservablesHook global(n);
      hooked.step(global);
      sigma_sum += global.finish(hooked).stress_tangential.xy;
    } else if (s % 20 == 0) {
      // A composite: every contact's sample, replayed (Recording::samples).
      GlobalObservablesHook global(n);
      StripStressHook strips(hooked.box(), 1.4), wide_strips(hooked.box(), 5.6);
      ParticleStressHook per_particle(n);
      CompositeHook hooks(global, strips, wide_strips, per_particle);
      hooked.step(hooks);
      sigma_sum += global.finish(hooked).stress_normal.xy;
      sigma_sum += strips.finish(hooked).stress_normal[0].xy;
      sigma_sum += wide_strips.finish(hooked).stress_tangential[0].xy;
      sigma_sum += per_particle.finish(hooked).mean_torque;
    } else {
      hooked.step();
    }
    plain.step();
  }
  ASSERT_NE(sigma_sum, 0.0);
  ASSERT_EQ(hooked.step_count(), plain.step_count());
  const Particles& a = hooked.particles();
  const Particles& b = plain.particles();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_TRUE(same_bits(a.id, b.id, n));
  EXPECT_TRUE(same_bits(a.x, b.x, n));
  EXPECT_TRUE(same_bits(a.y, b.y, n));
  EXPECT_TRUE(same_bits(a.vx, b.vx, n));
  EXPECT_TRUE(same_bits(a.vy, b.vy, n));
  EXPECT_TRUE(same_bits(a.omega, b.omega, n));
  EXPECT_TRUE(same_bits(a.fx, b.fx, n));
  EXPECT_TRUE(same_bits(a.fy, b.fy, n));
  EXPECT_TRUE(same_bits(a.torque, b.torque, n));
  const VerletList& la = hooked.verlet_list();
  const VerletList& lb = plain.verlet_list();
  ASSERT_EQ(la.size(), lb.size());
  EXPECT_TRUE(same_bits(la.history_x, lb.history_x, la.size()));
  EXPECT_TRUE(same_bits(la.history_y, lb.history_y, la.size()));
}

TEST_P(HooksDoNotChangeTheTrajectory, RunEndingInAHookedStepIsRunThenHookedStep) {
  // run(k, hook) streams the hooked step with the k - 1 before it; the state and the
  // observables must be those of run(k - 1) followed by step(hook), for both recordings.
  const KernelIsa kernel = GetParam();
  if (!isa_available(kernel)) GTEST_SKIP() << isa_name(kernel) << " not available";
  Simulation fused(dense_scene().particles, shear_box(), shear_settings(kernel));
  Simulation split(dense_scene().particles, shear_box(), shear_settings(kernel));
  const std::size_t n = fused.particles().size();
  for (int round = 0; round < 6; ++round) {
    const std::int64_t k = 7 + 11 * round;  // through several list rebuilds
    GlobalObservablesHook a(n), b(n);
    ParticleStressHook pa(n), pb(n);
    if (round % 2 == 0) {
      fused.run(k, a);
      split.run(k - 1);
      split.step(b);
    } else {
      CompositeHook ca(a, pa), cb(b, pb);
      fused.run(k, ca);
      split.run(k - 1);
      split.step(cb);
      EXPECT_EQ(pa.finish(fused).mean_torque, pb.finish(split).mean_torque);
    }
    const std::vector<double> va = observable_values(a.finish(fused));
    const std::vector<double> vb_ = observable_values(b.finish(split));
    EXPECT_EQ(std::memcmp(va.data(), vb_.data(), va.size() * sizeof(double)), 0) << round;
    ASSERT_EQ(fused.step_count(), split.step_count());
    const Particles& p = fused.particles();
    const Particles& q = split.particles();
    EXPECT_TRUE(same_bits(p.x, q.x, n));
    EXPECT_TRUE(same_bits(p.vx, q.vx, n));
    EXPECT_TRUE(same_bits(p.omega, q.omega, n));
    EXPECT_TRUE(same_bits(p.fx, q.fx, n));
    EXPECT_TRUE(same_bits(p.torque, q.torque, n));
  }
  EXPECT_GT(fused.neighbour_search().builds(), 2);
}

INSTANTIATE_TEST_SUITE_P(Kernels, HooksDoNotChangeTheTrajectory,
                         ::testing::Values(KernelIsa::automatic, KernelIsa::reference),
                         [](const ::testing::TestParamInfo<KernelIsa>& info) {
                           return std::string(isa_name(info.param));
                         });

}  // namespace
}  // namespace dstmd
