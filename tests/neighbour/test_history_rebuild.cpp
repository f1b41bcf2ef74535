// The tangential history survives list rebuilds and particle re-sorting (SPEC.md section 1;
// history keyed by particle ids).
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

struct Outcome {
  std::map<std::int64_t, std::array<double, 8>> by_id;  // x y vx vy w fx fy tq
  std::int64_t crossings = 0;
  std::int64_t builds = 0;
  std::size_t sliding_or_stuck = 0;
};

/// How the steps are driven: one Simulation::run call (each step streamed in one pass),
/// one step() call per step, run() in uneven pieces, or one run() call from inside a
/// parallel region of the caller (a library user's driver: the team is smaller than
/// planned, and the streamed schedule runs on one thread).
enum class Driving { run, single_steps, pieces, nested };

Outcome run(double rate, int steps, bool every_step, int sort_every, double v, int threads = 1,
            int lattice = 20, Driving driving = Driving::run) {
  static const auto small = test::relaxed_scene(20, 20, 1.15, 0.0, 0.0, 3);
  // 64 x 64 disks: ~9500 pairs, i.e. many 512-pair kernel chunks and several particle
  // chunks, so two threads really split the work.
  static const auto large = test::relaxed_scene(64, 64, 1.15, 0.0, 0.0, 3, 1500);
  auto scene = lattice == 20 ? small : large;
  for (std::size_t a = 0; a < scene.particles.size(); ++a) {
    // Deterministic small velocities.
    scene.particles.vx[a] = v * std::sin(1.3 * a);
    scene.particles.vy[a] = v * std::cos(0.7 * a);
    scene.particles.omega[a] = v * std::sin(2.1 * a);
  }
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  s.neighbours.rebuild_every_step = every_step;
  s.neighbours.sort_every = sort_every;
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, rate, 0.05), s);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  if (driving == Driving::run) {
    sim.run(steps);
  } else if (driving == Driving::single_steps) {
    for (int k = 0; k < steps; ++k) sim.step();
  } else if (driving == Driving::pieces) {
    for (int done = 0, piece = 1; done < steps; done += piece, piece = piece % 37 + 5)
      sim.run(std::min(piece, steps - done));
  } else {
    omp_set_max_active_levels(1);
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      sim.run(steps);
    }
  }
  omp_set_num_threads(saved);
  Outcome r;
  const auto& p = sim.particles();
  for (std::size_t a = 0; a < p.size(); ++a)
    r.by_id[p.id[a]] = {p.x[a], p.y[a], p.vx[a], p.vy[a], p.omega[a], p.fx[a], p.fy[a],
                        p.torque[a]};
  r.crossings = sim.boundary_crossings();
  r.builds = sim.neighbour_search().builds();
  for (std::size_t c = 0; c < sim.verlet_list().size(); ++c)
    r.sliding_or_stuck += sim.verlet_list().history_x[c] != 0.0;
  return r;
}

bool bitwise_equal(const Outcome& a, const Outcome& b) {
  if (a.by_id.size() != b.by_id.size()) return false;
  for (const auto& [id, va] : a.by_id)
    if (std::memcmp(va.data(), b.by_id.at(id).data(), sizeof(double) * va.size()) != 0)
      return false;
  return true;
}

double max_relative_difference(const Outcome& a, const Outcome& b, int column, double scale) {
  double worst = 0;
  for (const auto& [id, va] : a.by_id)
    worst = std::max(worst, std::fabs(va[column] - b.by_id.at(id)[column]) / scale);
  return worst;
}

TEST(HistoryMigration, RebuildEveryStepOrRarelyAndReSortingGiveTheSameTrajectoryBitwise) {
  // No particle crosses a boundary here (low velocities, slow shear), so wrapping never
  // changes a coordinate and the force summation order is fixed by partner ids: the
  // trajectories must agree bit for bit.
  const Outcome rare = run(1e-4, 1000, false, 0, 1e-4);
  const Outcome every = run(1e-4, 1000, true, 0, 1e-4);
  const Outcome sorted = run(1e-4, 1000, false, 1, 1e-4);
  const Outcome every_sorted = run(1e-4, 1000, true, 3, 1e-4);
  ASSERT_EQ(rare.crossings, 0);
  ASSERT_GT(rare.sliding_or_stuck, 100u);  // many contacts carry history
  EXPECT_EQ(every.builds, 1001);
  EXPECT_LT(rare.builds, 50);
  EXPECT_TRUE(bitwise_equal(rare, every));
  EXPECT_TRUE(bitwise_equal(rare, sorted));
  EXPECT_TRUE(bitwise_equal(rare, every_sorted));
}

TEST(HistoryMigration, WithBoundaryCrossingsTrajectoriesAgreeTo1e9Relative) {
  // Faster shear and livelier particles: particles cross the boundaries and are wrapped at
  // different steps in the two runs, which changes coordinates by rounding only.
  const Outcome rare = run(2e-3, 1000, false, 2, 2e-3);
  const Outcome every = run(2e-3, 1000, true, 0, 2e-3);
  ASSERT_GT(rare.crossings, 0);
  ASSERT_GT(rare.sliding_or_stuck, 100u);
  // Positions compared through the image-invariant velocity of the bulk is messy; compare
  // forces and spins (image-independent) and velocities of particles in the same image.
  double fscale = 0, wscale = 0;
  for (const auto& [id, v] : rare.by_id) {
    fscale = std::max(fscale, std::hypot(v[5], v[6]));
    wscale = std::max(wscale, std::fabs(v[4]));
  }
  EXPECT_LT(max_relative_difference(rare, every, 5, fscale), 1e-9);
  EXPECT_LT(max_relative_difference(rare, every, 6, fscale), 1e-9);
  EXPECT_LT(max_relative_difference(rare, every, 4, wscale), 1e-9);
  EXPECT_LT(max_relative_difference(rare, every, 7, fscale), 1e-9);
}

TEST(FusedRun, RunEqualsSingleStepsAndPiecesBitwise) {
  // With boundary crossings, rebuilds and re-sorting, on two threads: fusing each step's
  // reduction and closing kick into the next step's pass must not change a bit.
  const Outcome fused = run(2e-3, 300, false, 2, 2e-3, 2, 64, Driving::run);
  const Outcome single = run(2e-3, 300, false, 2, 2e-3, 2, 64, Driving::single_steps);
  const Outcome pieces = run(2e-3, 300, false, 2, 2e-3, 2, 64, Driving::pieces);
  ASSERT_GT(fused.crossings, 0);
  ASSERT_GT(fused.builds, 2);
  EXPECT_EQ(fused.builds, single.builds);
  EXPECT_TRUE(bitwise_equal(fused, single));
  EXPECT_TRUE(bitwise_equal(fused, pieces));
}

TEST(FusedRun, ARestoredListInAnotherPairOrderContinuesBitwise) {
  // A checkpoint of an older version stores its pairs in another order (grouped by the
  // id-smaller end): run() regroups them, which moves values but changes none.
  auto scene = test::relaxed_scene(64, 64, 1.15, 1e-3, 1e-3, 3, 500);
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  s.neighbours.sort_every = 2;
  const LeesEdwardsBox box(scene.lx, scene.ly, 2e-3, 0.05);
  Simulation straight(scene.particles, box, s), restored(scene.particles, box, s);
  straight.run(100);  // the list is rebuilt at steps 95 and 109: restored, it is used 9 times
  Simulation::Snapshot snap = straight.snapshot();
  test::reverse_pair_order(snap.list);
  restored.restore(std::move(snap));
  const std::int64_t builds = restored.neighbour_search().builds();
  restored.run(5);
  ASSERT_EQ(restored.neighbour_search().builds(), builds);
  straight.run(5);
  straight.run(150);
  restored.run(150);
  const Particles &a = straight.particles(), &b = restored.particles();
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.x[k], b.x[k]);
    ASSERT_EQ(a.vx[k], b.vx[k]);
    ASSERT_EQ(a.omega[k], b.omega[k]);
    ASSERT_EQ(a.fy[k], b.fy[k]);
  }
}

TEST(HistoryMigration, ParticlesReorderedByTheCallerKeepTheirContactHistories) {
  // A library caller reorders the particles through mutable_particles(): the histories are
  // keyed by id before the change, so the run continues bitwise as with the order kept
  // (both take the same setup evaluation after the access). No boundary crossings here, so
  // the summation order alone fixes the bits.
  auto scene = test::relaxed_scene(20, 20, 1.15, 1e-4, 1e-4, 3);
  EngineSettings s;
  s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
  const LeesEdwardsBox box(scene.lx, scene.ly, 1e-4, 0.05);
  Simulation kept(scene.particles, box, s), reordered(scene.particles, box, s);
  kept.run(300);
  reordered.run(300);
  std::size_t with_history = 0;
  for (std::size_t c = 0; c < kept.verlet_list().size(); ++c)
    with_history += kept.verlet_list().history_x[c] != 0.0;
  ASSERT_GT(with_history, 100u);
  kept.mutable_particles();
  Particles& p = reordered.mutable_particles();
  std::vector<std::uint32_t> reverse(p.size());
  for (std::size_t a = 0; a < p.size(); ++a) reverse[a] = static_cast<std::uint32_t>(p.size() - 1 - a);
  p.permute(reverse);
  reordered.mutable_particles();  // a second access before the rebuild keys nothing again
  kept.run(300);
  reordered.run(300);
  ASSERT_EQ(kept.boundary_crossings(), 0);
  std::map<std::int64_t, std::size_t> where;
  const Particles &a = kept.particles(), &b = reordered.particles();
  for (std::size_t k = 0; k < b.size(); ++k) where[b.id[k]] = k;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::size_t m = where.at(a.id[k]);
    ASSERT_EQ(a.x[k], b.x[m]) << "id " << a.id[k];
    ASSERT_EQ(a.omega[k], b.omega[m]) << "id " << a.id[k];
    ASSERT_EQ(a.fx[k], b.fx[m]) << "id " << a.id[k];
    ASSERT_EQ(a.torque[k], b.torque[m]) << "id " << a.id[k];
  }
}

TEST(Threads, OneTwoAndThreeThreadsGiveBitwiseIdenticalTrajectories) {
  const Outcome one = run(2e-3, 300, false, 2, 2e-3, 1, 64);
  const Outcome two = run(2e-3, 300, false, 2, 2e-3, 2, 64);
  const Outcome three = run(2e-3, 300, false, 2, 2e-3, 3, 64);
  ASSERT_GT(one.by_id.size(), 4000u);
  EXPECT_TRUE(bitwise_equal(one, two));
  EXPECT_TRUE(bitwise_equal(one, three));
}

TEST(Threads, RunInsideTheCallersParallelRegionGivesTheSameTrajectory) {
  const Outcome planned = run(2e-3, 200, false, 2, 2e-3, 2, 64, Driving::run);
  const Outcome nested = run(2e-3, 200, false, 2, 2e-3, 2, 64, Driving::nested);
  ASSERT_GT(planned.builds, 2);
  EXPECT_TRUE(bitwise_equal(planned, nested));
}

}  // namespace
}  // namespace dstmd
