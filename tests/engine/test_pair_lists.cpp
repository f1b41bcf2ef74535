// PairLists (engine/pair_lists.hpp), through the Simulation that owns it: wherever a caller
// may look, the full Verlet list is that of a run without the near list, bit for bit; the
// const accessors change nothing and refuse to show a list that is behind; the paths that
// replace or change the particles or the list keep the trajectory. Also: the kernels are
// selected in one place, and hooks take dt and the boundary velocity from the evaluation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <tuple>
#include <utility>

#include <dstmd/analysis/observables.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

using test::sheared_dense_scene;  // near_skin 0: the whole-list reference

using test::expect_same_dynamics;
using test::expect_same_list;
using test::same_bits;

/// Counts contacts (a hook that does not observe in the kernel).
struct CountingHook {
  static constexpr bool enabled = true;
  std::int64_t contacts = 0;
  void contact(const ContactSample&) { ++contacts; }
  void separation(const SeparationSample&) {}
};

TEST(PairLists, FullListIsTheUnprunedListAfterEveryStep) {
  Simulation whole = sheared_dense_scene(0.0), pruned = sheared_dense_scene(0.05);
  int behind = 0;
  for (int k = 0; k < 160; ++k) {
    whole.step();
    pruned.step();
    behind += !pruned.pair_lists().verlet_list_current();
    // The checkpoint's copy (const, changes nothing) and the synced list.
    const Simulation::Snapshot snap = std::as_const(pruned).snapshot();
    expect_same_list(snap.list, whole.verlet_list());
    expect_same_list(pruned.verlet_list(), whole.verlet_list());
    ASSERT_TRUE(pruned.pair_lists().verlet_list_current());
    if (HasFailure()) FAIL() << "after step " << k + 1;
  }
  EXPECT_GT(behind, 100) << "the kernels ran on the near list";
  EXPECT_GT(pruned.near_list().prunes(), 1);
  expect_same_dynamics(whole.particles(), pruned.particles());
}

TEST(PairLists, ConstAccessorsChangeNothingAndRefuseAListThatIsBehind) {
  Simulation whole = sheared_dense_scene(0.0), pruned = sheared_dense_scene(0.05);
  whole.run(120);
  pruned.run(120);
  ASSERT_TRUE(pruned.near_list().active());
  ASSERT_FALSE(pruned.pair_lists().verlet_list_current());
  const Simulation& view = pruned;
  EXPECT_THROW(view.verlet_list(), std::logic_error);
  EXPECT_THROW(view.pair_lists().verlet_list(), std::logic_error);
  const Simulation::Snapshot snap = view.snapshot();
  EXPECT_FALSE(pruned.pair_lists().verlet_list_current()) << "snapshot() const synced";
  expect_same_list(snap.list, whole.verlet_list());
  // The pairs are valid without a sync.
  EXPECT_EQ(view.pair_lists().verlet_pairs().size(), whole.verlet_list().size());
  // The non-const accessor brings the histories and records over; then the const one
  // shows the same list.
  const VerletList& synced = pruned.verlet_list();
  EXPECT_TRUE(pruned.pair_lists().verlet_list_current());
  EXPECT_EQ(&view.verlet_list(), &synced);
  expect_same_list(view.verlet_list(), whole.verlet_list());
  EXPECT_TRUE(pruned.near_list().active()) << "a sync keeps the near list";
  // And the run goes on as if nothing was looked at.
  whole.run(60);
  pruned.run(60);
  expect_same_list(pruned.verlet_list(), whole.verlet_list());
  expect_same_dynamics(whole.particles(), pruned.particles());
}

TEST(PairLists, AfterASampledStepTheConstListIsCurrent) {
  Simulation whole = sheared_dense_scene(0.0), pruned = sheared_dense_scene(0.05);
  for (int sample = 0; sample < 4; ++sample) {
    CountingHook a, b;
    whole.run(40, a);
    pruned.run(40, b);
    EXPECT_EQ(a.contacts, b.contacts);
    EXPECT_TRUE(pruned.pair_lists().verlet_list_current());
    const Simulation& view = pruned;
    expect_same_list(view.verlet_list(), whole.verlet_list());
  }
  EXPECT_TRUE(pruned.near_list().active()) << "sampling keeps the near list";
  // The setup-like evaluation also runs on the whole list.
  CountingHook c;
  pruned.evaluate_forces_without_history_update(c);
  EXPECT_TRUE(pruned.pair_lists().verlet_list_current());
}

TEST(PairLists, MutableParticlesAndMutableListKeepTheTrajectory) {
  Simulation whole = sheared_dense_scene(0.0), pruned = sheared_dense_scene(0.05);
  whole.run(90);
  pruned.run(90);
  ASSERT_TRUE(pruned.near_list().active());
  // A caller's change of the particles: the near list goes, the histories stay.
  for (Simulation* sim : {&whole, &pruned}) sim->mutable_particles().vx[7] += 1e-3;
  EXPECT_FALSE(pruned.near_list().active());
  EXPECT_FALSE(pruned.forces_valid());
  whole.run(70);
  pruned.run(70);
  expect_same_list(pruned.verlet_list(), whole.verlet_list());
  expect_same_dynamics(whole.particles(), pruned.particles());
  // Mutable list access: current histories and records, then regrouped and re-pruned.
  ASSERT_TRUE(pruned.near_list().active());
  VerletList& list = pruned.mutable_verlet_list();
  EXPECT_FALSE(pruned.near_list().active());
  expect_same_list(list, whole.mutable_verlet_list());
  whole.run(70);
  pruned.run(70);
  expect_same_list(pruned.verlet_list(), whole.verlet_list());
  expect_same_dynamics(whole.particles(), pruned.particles());
  EXPECT_TRUE(pruned.near_list().active());
}

TEST(PairLists, RestoreFromAPrunedStateContinuesTheUnprunedRun) {
  Simulation whole = sheared_dense_scene(0.0), first = sheared_dense_scene(0.05);
  whole.run(200);
  first.run(110);
  ASSERT_TRUE(first.near_list().active());
  ASSERT_FALSE(first.pair_lists().verlet_list_current());
  Simulation resumed = sheared_dense_scene(0.05);
  resumed.run(5);  // a near list of its own, replaced by the restore
  resumed.restore(first.snapshot());
  EXPECT_FALSE(resumed.near_list().active());
  EXPECT_TRUE(resumed.pair_lists().verlet_list_current());
  resumed.run(90);
  expect_same_list(resumed.verlet_list(), whole.verlet_list());
  expect_same_dynamics(whole.particles(), resumed.particles());
}

// --- one dispatch place ---------------------------------------------------------------------

TEST(KernelSet, OneSelectionGivesEveryKernel) {
  for (KernelIsa isa : {KernelIsa::reference, KernelIsa::sse2, KernelIsa::avx2,
                        KernelIsa::avx512, KernelIsa::automatic}) {
    if (!isa_available(isa)) continue;
    SCOPED_TRACE(isa_name(isa));
    const KernelSet k = select_kernels(isa);
    EXPECT_EQ(k.isa, resolve_isa(isa));
    for (bool update : {false, true})
      for (Recording r : {Recording::none, Recording::samples, Recording::observations}) {
        EXPECT_NE(k.contact(update, r), nullptr);
        EXPECT_EQ(k.contact(update, r), select_contact_kernel(isa, update, r));
      }
    EXPECT_EQ(k.particle_pass, select_particle_pass(isa));
    EXPECT_NE(k.update, k.setup);
  }
}

// --- dt and the boundary velocity come from the evaluation ----------------------------------

/// Feeds a GlobalObservablesHook through the serial interface (samples replayed), so that
/// the hook's own boundary velocity is what multiplies the image shifts.
struct SerialOnly {
  static constexpr bool enabled = true;
  GlobalObservablesHook* hook;
  void contact(const ContactSample& s) { hook->contact(s); }
  void separation(const SeparationSample& s) { hook->separation(s); }
  void begin_evaluation(const LeesEdwardsBox& box) { hook->begin_evaluation(box); }
};

TEST(GlobalObservablesHook, TakesTheRateOfTheEvaluationNotOfItsConstruction) {
  Simulation sim = sheared_dense_scene(0.05);
  sim.run(100);
  const std::size_t n = sim.particles().size();
  GlobalObservablesHook made_before(n), in_kernel(n);  // made at the old rate
  sim.set_shear_rate(4.0 * sim.box().shear_rate());
  Simulation copy = sim;
  SerialOnly serial{&made_before};
  sim.step(serial);
  copy.step(in_kernel);  // the kernel's shift table always has the current rate
  const GlobalObservables g = made_before.finish(sim), h = in_kernel.finish(copy);
  ASSERT_GT(std::fabs(h.injected_power), 0.0);
  EXPECT_NEAR(g.injected_power, h.injected_power, 1e-12 * std::fabs(h.injected_power));
  EXPECT_NEAR(g.dissipation_sliding, h.dissipation_sliding,
              1e-9 * std::fabs(h.dissipation_sliding) + 1e-18);
}

TEST(GlobalObservablesHook, FinishWithoutAnEvaluationIsRefused) {
  Simulation sim = sheared_dense_scene(0.0);
  sim.run(5);
  GlobalObservablesHook hook(sim.particles().size());
  EXPECT_THROW(hook.finish(sim), std::logic_error);
  sim.step(hook);
  EXPECT_NO_THROW(hook.finish(sim));
  hook.reset();  // forgets the evaluation with its sums
  EXPECT_THROW(hook.finish(sim), std::logic_error);
}

TEST(Simulation, TheBoxOwnsTheTimeStep) {
  Simulation sim = sheared_dense_scene(0.0);
  const double dt = sim.box().dt();
  sim.run(10);
  sim.set_shear_rate(2.0 * sim.box().shear_rate());
  EXPECT_EQ(sim.box().dt(), dt);
  const Particles& p = sim.particles();
  EXPECT_EQ(p.half_dt_over_mass[0], 0.5 * dt / p.mass[0]);
}

}  // namespace
}  // namespace dstmd
