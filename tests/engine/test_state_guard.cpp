// The state guard (include/dstmd/engine/state_guard.hpp): a sound sheared state passes, a
// disk driven into another and a particle far too fast are named, and a dense packing
// stepped above its network's stability limit is stopped by the guard while every number
// is still finite (before anything non-finite could be written).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/state_guard.hpp>
#include <dstmd/engine/network_stability.hpp>
#include <dstmd/engine/time_step_stability.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

TEST(StateGuard, ASoundShearedStatePasses) {
  Simulation sim = test::sheared_dense_scene(0.05);
  sim.run(300);
  EXPECT_FALSE(state_out_of_bounds(sim)) << *state_out_of_bounds(sim);
}

TEST(StateGuard, NamesADiskDrivenIntoAnotherAndAParticleFarTooFast) {
  Simulation sim = test::sheared_dense_scene(0.05);
  sim.run(10);
  const VerletList& list = sim.pair_lists().verlet_pairs();
  ASSERT_GT(list.size(), 0u);
  const std::size_t i = static_cast<std::size_t>(list.i[0]), j = static_cast<std::size_t>(list.j[0]);
  const std::int64_t id_i = sim.particles().id[i], id_j = sim.particles().id[j];
  {
    Simulation moved = sim;
    Particles& p = moved.mutable_particles();
    // j's centre inside i, as its listed image sees it (shifts are at most one cell).
    const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
    p.x[j] = p.x[i] + 0.05 * dx / std::hypot(dx, dy) + (dx - std::remainder(dx, moved.box().lx()));
    p.y[j] = p.y[i] + 0.05 * dy / std::hypot(dx, dy) + (dy - std::remainder(dy, moved.box().ly()));
    const auto why = state_out_of_bounds(moved);
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("overlap"), std::string::npos) << *why;
    EXPECT_NE(why->find(std::to_string(std::min(id_i, id_j))), std::string::npos) << *why;
  }
  {
    Simulation fast = sim;
    fast.mutable_particles().vy[i] = 3.0;  // 0.15 per step of dt 0.05: 0.75 of the skin
    const auto why = state_out_of_bounds(fast);
    ASSERT_TRUE(why);
    EXPECT_NE(why->find("particle id " + std::to_string(id_i)), std::string::npos) << *why;
    EXPECT_NE(why->find("kinetic energy"), std::string::npos) << *why;
  }
}

TEST(StateGuard, StopsABoilingPackingWhileEveryNumberIsFinite) {
  // A relaxed dense packing above its network's limit but below one contact's (the case the
  // profile check refuses; the library lets a caller try it).
  test::Scene scene = test::relaxed_scene(16, 16, 1.15, 1e-3, 1e-3, 7);
  EngineSettings settings;
  settings.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  const ContactStability one =
      lightest_contact_stability(scene.particles, settings.law, InertiaShape::disc, 0.0);
  const double dt = 0.97 * one.dt_limit();
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 0.0, dt), settings);
  sim.setup();
  ASSERT_GT(dt, network_stability(sim).dt_limit());
  std::int64_t stopped = -1;
  for (int k = 0; k < 20000 && stopped < 0; ++k) {
    try {
      sim.run(10);
    } catch (const NumericalInstability& e) {
      FAIL() << "the step's own check came first: " << e.what();
    }
    ASSERT_EQ(first_non_finite(sim.particles()), sim.particles().size()) << "step " << sim.step_count();
    if (state_out_of_bounds(sim)) stopped = sim.step_count();
  }
  ASSERT_GT(stopped, 0) << "the packing did not boil";
  std::printf("dt = %.4g (one contact's limit %.4g): guard fired at step %lld: %s\n", dt,
              one.dt_limit(), static_cast<long long>(stopped), state_out_of_bounds(sim)->c_str());
}

}  // namespace
}  // namespace dstmd
