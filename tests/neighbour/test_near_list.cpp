// The near list (include/dstmd/neighbour/near_list.hpp): the kernels run on the pairs of the Verlet list that
// can touch before the particles move an inner skin, and the trajectory is bitwise the one
// without it. These suites also run with 2 threads (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <tuple>
#include <vector>

#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

using test::sheared_dense_scene;
using test::same_bits;

/// Particles (in memory order: both runs sort the same way) and the Verlet list's pairs,
/// histories and records, bit for bit (non-const: verlet_list() brings the near list's
/// histories and records over).
void expect_bitwise_equal(Simulation& a, Simulation& b) {
  test::expect_same_dynamics(a.particles(), b.particles());
  test::expect_same_list(a.verlet_list(), b.verlet_list());
}

TEST(NearList, PrunedRunsAreBitwiseTheUnprunedRun) {
  Simulation whole = sheared_dense_scene(0.0);
  whole.run(400);
  EXPECT_EQ(whole.near_list().prunes(), 0);
  for (double near_skin : {0.05, 0.01}) {
    Simulation pruned = sheared_dense_scene(near_skin);
    pruned.run(400);
    EXPECT_GT(whole.neighbour_search().builds(), 2);
    EXPECT_GT(pruned.near_list().prunes(), pruned.neighbour_search().builds()) << near_skin;
    EXPECT_TRUE(pruned.near_list().active());
    EXPECT_LT(pruned.near_list().list().size(), pruned.verlet_list().size());
    expect_bitwise_equal(whole, pruned);
  }
}

TEST(NearList, ShortLivedListsPausePruningForGrowingNumbersOfBuilds) {
  NearList near;
  EXPECT_FALSE(near.paused());
  near.note_expiry(30, 24);  // long enough: no pause
  EXPECT_FALSE(near.paused());
  near.note_expiry(10, 24);  // short: the next build runs on the whole list
  EXPECT_TRUE(near.paused());
  near.note_build(0);
  EXPECT_FALSE(near.paused());
  near.note_expiry(10, 24);  // short again: two builds
  near.note_build(0);
  EXPECT_TRUE(near.paused());
  near.note_build(0);
  EXPECT_FALSE(near.paused());
  near.note_expiry(24, 24);  // long enough: back to one build
  near.note_expiry(10, 24);
  near.note_build(0);
  EXPECT_FALSE(near.paused());
  for (int k = 0; k < 12; ++k) near.note_expiry(1, 24);  // doubles up to the cap
  int builds = 0;
  while (near.paused()) {
    near.note_build(0);
    ++builds;
  }
  EXPECT_EQ(builds, NearList::kMaxPause);
}

TEST(NearList, PrunesOnlyIfTheVerletListsBuildIntervalPredictsALongEnoughLife) {
  NearList near;
  EXPECT_TRUE(near.worth_pruning(0.05, 0.2, 24));  // no interval known yet: try
  near.note_build(1000);
  near.note_build(1080);  // 80 steps x 0.05 / 0.2 = 20 < 24
  EXPECT_FALSE(near.worth_pruning(0.05, 0.2, 24));
  EXPECT_TRUE(near.worth_pruning(0.05, 0.2, 0));  // 0: always
  near.note_build(1180);                          // 100 steps: 25
  EXPECT_TRUE(near.worth_pruning(0.05, 0.2, 24));
  EXPECT_FALSE(near.worth_pruning(0.04, 0.2, 24));
}

TEST(NearList, TheDefaultPolicyPrunesAQuietPacking) {
  const NeighbourSettings defaults;
  Simulation whole = sheared_dense_scene(0.0, 0, 2e-4, 2e-4);
  whole.run(600);
  Simulation pruned = sheared_dense_scene(defaults.near_skin, defaults.near_min_lifetime, 2e-4, 2e-4);
  pruned.run(600);
  EXPECT_TRUE(pruned.near_list().active());
  EXPECT_GE(pruned.near_list().prunes(), 1);
  EXPECT_LT(pruned.near_list().list().size(), pruned.verlet_list().size());
  expect_bitwise_equal(whole, pruned);
}

TEST(NearList, APausedRunIsBitwiseTheUnprunedRun) {
  Simulation whole = sheared_dense_scene(0.0);
  whole.run(400);
  Simulation paused = sheared_dense_scene(0.05, 1000);  // every near list is short-lived
  paused.run(400);
  EXPECT_GE(paused.near_list().prunes(), 1);  // the first, before any interval was known
  EXPECT_LT(paused.near_list().prunes(), paused.neighbour_search().builds());
  expect_bitwise_equal(whole, paused);
}

TEST(NearList, StepByStepAndInPiecesAsInOneRun) {
  Simulation whole = sheared_dense_scene(0.0);
  whole.run(150);
  Simulation steps = sheared_dense_scene(0.02);
  for (int k = 0; k < 150; ++k) steps.step();
  expect_bitwise_equal(whole, steps);
  Simulation pieces = sheared_dense_scene(0.02);
  for (int done = 0, piece = 1; done < 150; done += piece, piece = piece % 13 + 4)
    pieces.run(std::min(piece, 150 - done));
  expect_bitwise_equal(whole, pieces);
}

/// A hook that sums what it sees, in the order it sees it.
struct SummingHook {
  static constexpr bool enabled = true;
  double sum = 0.0;
  std::int64_t contacts = 0, separations = 0;
  void contact(const ContactSample& s) {
    sum += s.fnx * s.dx + s.fty * s.dy + s.xi_x;
    ++contacts;
  }
  void separation(const SeparationSample& s) {
    sum += s.xi_x;
    ++separations;
  }
};

TEST(NearList, SampledStepsSeeEveryContactAsWithoutPruning) {
  Simulation whole = sheared_dense_scene(0.0), pruned = sheared_dense_scene(0.05);
  for (int sample = 0; sample < 6; ++sample) {
    SummingHook a, b;
    whole.run(37, a);
    pruned.run(37, b);
    ASSERT_GT(a.contacts, 1000);
    EXPECT_EQ(a.contacts, b.contacts);
    EXPECT_EQ(a.separations, b.separations);
    EXPECT_EQ(std::memcmp(&a.sum, &b.sum, sizeof(double)), 0);
  }
  EXPECT_GT(pruned.near_list().prunes(), 6);
  expect_bitwise_equal(whole, pruned);
}

TEST(NearList, SamplingKeepsTheNearList) {
  const NeighbourSettings defaults;
  Simulation whole = sheared_dense_scene(0.0, 0, 2e-4, 2e-4);
  Simulation pruned = sheared_dense_scene(defaults.near_skin, defaults.near_min_lifetime, 2e-4, 2e-4);
  for (int sample = 0; sample < 12; ++sample) {
    SummingHook a, b;
    whole.run(50, a);
    pruned.run(50, b);
    EXPECT_EQ(a.contacts, b.contacts);
    EXPECT_EQ(std::memcmp(&a.sum, &b.sum, sizeof(double)), 0);
  }
  // The sampled steps dropped nothing: as many prunes as in the same run unsampled.
  Simulation plain = sheared_dense_scene(defaults.near_skin, defaults.near_min_lifetime, 2e-4, 2e-4);
  plain.run(600);
  EXPECT_GE(plain.near_list().prunes(), 1);
  EXPECT_EQ(pruned.near_list().prunes(), plain.near_list().prunes());
  EXPECT_TRUE(pruned.near_list().active());
  whole.run(20);  // and it runs again on the histories of the sampled steps
  pruned.run(20);
  expect_bitwise_equal(whole, pruned);
}

TEST(NearList, SnapshotAndRestoreWhilePrunedContinueBitwise) {
  Simulation whole = sheared_dense_scene(0.0);
  whole.run(300);
  Simulation first = sheared_dense_scene(0.05);
  first.run(170);
  ASSERT_TRUE(first.near_list().active());
  Simulation::Snapshot s = first.snapshot();
  Simulation resumed = sheared_dense_scene(0.05);
  resumed.restore(std::move(s));
  EXPECT_FALSE(resumed.near_list().active());
  resumed.run(130);
  expect_bitwise_equal(whole, resumed);
}

/// Two disks closing head-on from a gap wider than the inner skin: they are pruned, the
/// near list's check must fire before they touch, and the collision is the unpruned one.
TEST(NearList, DisksApproachingFromBeyondTheInnerSkinStillCollide) {
  auto collide = [](double near_skin) {
    Particles p = test::make_particles(2, 0.5);
    p.x[0] = 5.0;
    p.x[1] = 6.15;  // gap 0.15: in the Verlet list (skin 0.2), not in the near list
    p.y[0] = p.y[1] = 5.0;
    p.vx[0] = 0.01;
    p.vx[1] = -0.01;
    EngineSettings s;
    s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
    s.neighbours.skin = 0.2;
    s.neighbours.near_skin = near_skin;
    s.neighbours.near_min_lifetime = 0;  // the check is under test, not the policy
    Simulation sim(p, LeesEdwardsBox(20.0, 20.0, 0.0, 0.05), s);
    sim.run(1);
    if (near_skin > 0.0) {  // pruned
      EXPECT_EQ(sim.near_list().list().size(), 0u);
    }
    sim.run(99);
    if (near_skin > 0.0) {
      // The check fired when they had closed 0.05 (step 50), and both had moved more than
      // a quarter of the inner skin since the first prune: fast, so their pair is kept.
      EXPECT_EQ(sim.near_list().prunes(), 2);
      EXPECT_EQ(sim.near_list().exempt_particles(), 2);
      EXPECT_EQ(sim.near_list().list().size(), 1u);
    }
    sim.run(500);
    return sim;
  };
  Simulation whole = collide(0.0), pruned = collide(0.05);
  // They met (gap closes in 150 steps, contact lasts ~ pi / sqrt(2 kn / m_eff)) and bounced.
  EXPECT_LT(pruned.particles().vx[0], 0.0);
  EXPECT_GT(pruned.particles().vx[1], 0.0);
  expect_bitwise_equal(whole, pruned);
}

/// Two other disks race through empty space and fire the check first, while the pair
/// closes slowly: the renewed prune exempts the racers and drops the pair again, whose own
/// motion must then fire the check before it touches.
TEST(NearList, APairDroppedAgainIsCaughtByTheNextCheck) {
  auto collide = [](double near_skin) {
    Particles p = test::make_particles(4, 0.5);
    p.x[0] = 5.0;
    p.x[1] = 6.15;
    p.y[0] = p.y[1] = 5.0;
    p.vx[0] = 0.002;
    p.vx[1] = -0.002;
    p.x[2] = 30.0;
    p.y[2] = 15.0;
    p.vx[2] = 0.02;
    p.x[3] = 10.0;
    p.y[3] = 30.0;
    p.vx[3] = -0.02;
    EngineSettings s;
    s.law = ContactLaw{1.0, 0.5, 1.0, 1.0, 0.5, true, true};
    s.neighbours.skin = 1.0;  // the racers rebuild the Verlet list every 500 steps only
    s.neighbours.near_skin = near_skin;
    s.neighbours.near_min_lifetime = 0;  // the check is under test, not the policy
    Simulation sim(p, LeesEdwardsBox(40.0, 40.0, 0.0, 0.05), s);
    sim.run(100);
    if (near_skin > 0.0) {
      EXPECT_EQ(sim.near_list().prunes(), 2);  // the racers fired the check at step 25
      EXPECT_EQ(sim.near_list().exempt_particles(), 2);
      EXPECT_EQ(sim.near_list().list().size(), 0u);  // the pair, at gap 0.145, dropped
    }
    sim.run(200);
    // The pair's ends moved 0.025 each since step 25: their own check fired (step 275).
    if (near_skin > 0.0) {
      EXPECT_EQ(sim.near_list().prunes(), 3);
    }
    sim.run(900);
    return sim;
  };
  Simulation whole = collide(0.0), pruned = collide(0.05);
  EXPECT_LT(pruned.particles().vx[0], 0.0);  // they met and bounced
  EXPECT_GT(pruned.particles().vx[1], 0.0);
  EXPECT_GE(pruned.near_list().prunes(), 3);
  expect_bitwise_equal(whole, pruned);
}

TEST(NearList, PruneKeepsWhatCanTouchInTheVerletListsOrder) {
  Simulation sim = sheared_dense_scene(0.0);
  sim.run(60);
  VerletList full = sim.verlet_list();
  const Particles& p = sim.particles();
  const LeesEdwardsBox& box = sim.box();
  const double offset = sim.neighbour_search().list_offset(box, sim.step_count() - 1);
  const ShiftTable shifts = ShiftTable::make(box.lx(), box.ly(), offset, box.boundary_velocity());
  const double near_skin = 0.03;
  // A far pair given a history must be kept (LAMMPS would carry it until it is zeroed).
  auto gap = [&](std::size_t c) {
    const double dx = p.x[full.i[c]] - (p.x[full.j[c]] + shifts.x[full.shift[c]]);
    const double dy = p.y[full.i[c]] - (p.y[full.j[c]] + shifts.y[full.shift[c]]);
    return std::sqrt(dx * dx + dy * dy) - full.radius_i[c] - full.radius_j[c];
  };
  std::size_t far = full.size();
  for (std::size_t c = 0; c < full.size() && far == full.size(); ++c)
    if (gap(c) > 0.1) far = c;
  ASSERT_LT(far, full.size());
  full.history_x[far] = 1e-4;
  const VerletList before = full;

  NearList near;
  near.prune(full, p, shifts, near_skin, offset, box.ly(), false);
  const VerletList& L = near.list();
  ASSERT_TRUE(near.active());
  EXPECT_TRUE(L.grouped_by_owner(p.size(), p.id.data()));

  // The kept pairs, in the Verlet list's order.
  std::vector<std::size_t> kept, dropped;
  for (std::size_t c = 0; c < full.size(); ++c) {
    const bool keep = gap(c) < near_skin || full.history_x[c] != 0.0 || full.history_y[c] != 0.0;
    (keep ? kept : dropped).push_back(c);
  }
  EXPECT_GT(kept.size(), full.size() / 2);
  EXPECT_LT(kept.size(), full.size());
  ASSERT_EQ(L.size(), kept.size());
  bool far_kept = false;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const std::size_t c = kept[k];
    far_kept |= c == far;
    ASSERT_EQ(L.i[k], full.i[c]);
    ASSERT_EQ(L.j[k], full.j[c]);
    ASSERT_EQ(L.shift[k], full.shift[c]);
    ASSERT_EQ(L.history_x[k], full.history_x[c]);
    ASSERT_EQ(L.effective_mass[k], full.effective_mass[c]);
    ASSERT_EQ(L.radius_j[k], full.radius_j[c]);
  }
  EXPECT_TRUE(far_kept);
  // Each particle's incident entries: the kept ones of the Verlet list, same order and sides.
  for (std::size_t a = 0; a < p.size(); ++a) {
    std::vector<std::pair<std::size_t, std::uint32_t>> want, got;
    for (std::uint32_t e = full.incident_start[a]; e < full.incident_start[a + 1]; ++e) {
      const std::size_t c = full.incident[e] >> 1;
      const auto it = std::lower_bound(kept.begin(), kept.end(), c);
      if (it != kept.end() && *it == c) want.emplace_back(c, full.incident[e] & 1u);
    }
    for (std::uint32_t e = L.incident_start[a]; e < L.incident_start[a + 1]; ++e)
      got.emplace_back(kept[L.incident[e] >> 1], L.incident[e] & 1u);
    ASSERT_EQ(want, got) << "particle " << a;
  }

  // write_back_histories: the near list's histories land on their pairs, the others stay.
  near.list().history_y[0] = 0.125;
  near.list().force_x[0] = 0.5;
  near.write_back_histories(full);
  EXPECT_EQ(full.history_y[kept[0]], 0.125);
  for (std::size_t c = 0; c < full.size(); ++c)
    if (c != kept[0]) {
      ASSERT_EQ(full.history_y[c], before.history_y[c]);
    }
  EXPECT_EQ(full.force_x[kept[0]], before.force_x[kept[0]]);  // records untouched
  // write_back_records: the kept pairs' records, zero for the dropped ones.
  full.force_x[dropped[0]] = 7.0;
  near.write_back_records(full);
  EXPECT_EQ(full.force_x[kept[0]], 0.5);
  for (std::size_t k = 1; k < kept.size(); ++k) ASSERT_EQ(full.force_y[kept[k]], L.force_y[k]);
  for (std::size_t c : dropped) {
    ASSERT_EQ(full.force_x[c], 0.0);
    ASSERT_EQ(full.torque_unit[c], 0.0);
  }
}

TEST(NearList, ExpiresWhenTwoParticlesMayHaveClosedTheInnerSkin) {
  NearList near;
  DisplacementMaxima m;
  m.first = 0.02 * 0.02;
  m.second = 0.02 * 0.02;
  EXPECT_FALSE(near.expired(m, 0.0, 0.7, 0.05));
  m.second = 0.03 * 0.03;
  EXPECT_TRUE(near.expired(m, 0.0, 0.7, 0.05));  // 0.02 + 0.03 >= 0.05
  m.second = 0.02 * 0.02;
  EXPECT_TRUE(near.expired(m, 0.01 / 1.45, 0.7, 0.05));  // + strain x (2 R_max + skin)
  m.first = std::nan("");
  EXPECT_TRUE(near.expired(m, 0.0, 0.7, 0.05));
}

}  // namespace
}  // namespace dstmd
