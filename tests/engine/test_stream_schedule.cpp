// The owner grouping of the Verlet list and the schedule of a streamed step
// (stream_schedule.hpp): every pair computed once, and no particle integrated before every
// kernel call that reads it or writes one of its records has run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <vector>

#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/engine/stream_schedule.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

struct Built {
  Particles particles;
  VerletList list;
};

/// The list of a relaxed dense scene whose particles are stored in random order, then
/// re-sorted by cell (the state a run streams over: ids random against indices) or not.
Built built_list(bool resort) {
  static const auto scene = test::relaxed_scene(64, 64, 1.15, 0.0, 0.0, 5, 300);
  Built b{scene.particles, {}};
  const std::size_t n = b.particles.size();
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  test::SplitMix g{11};
  for (std::size_t a = n - 1; a > 0; --a) std::swap(order[a], order[g.next() % (a + 1)]);
  b.particles.permute(order);
  NeighbourSettings s;
  s.sort_every = resort ? 1 : 0;
  NeighbourSearch search(s);
  const LeesEdwardsBox box(scene.lx, scene.ly, 1e-3, 0.05);
  search.rebuild(b.particles, box, 37, b.list);  // offset != 0: pairs across the LE boundary
  return b;
}

TEST(OwnerGroups, RebuildGroupsPairsByTheirSmallerIndexInPartnerIdOrder) {
  for (bool resort : {false, true}) {
    const Built b = built_list(resort);
    const std::size_t n = b.particles.size();
    ASSERT_GT(b.list.size(), 5000u);
    EXPECT_TRUE(b.list.grouped_by_owner(n, b.particles.id.data()));
    std::size_t id_flipped = 0;  // pairs whose owner is the endpoint of larger id
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t c = b.list.owner_start[a]; c < b.list.owner_start[a + 1]; ++c) {
        EXPECT_EQ(static_cast<std::size_t>(std::min(b.list.i[c], b.list.j[c])), a);
        EXPECT_LT(b.particles.id[b.list.i[c]], b.particles.id[b.list.j[c]]);  // oriented by id
        id_flipped += static_cast<std::size_t>(b.list.j[c]) == a;
      }
    // Indices do not follow ids (the ids here run along lattice rows, so a re-sort by cell
    // nearly restores their order): owners are often the j side.
    EXPECT_GT(id_flipped, b.list.size() / (resort ? 10 : 4));
  }
}

TEST(OwnerGroups, RegroupingAShuffledListRestoresItWithEveryValue) {
  const Built b = built_list(true);
  const std::size_t n = b.particles.size(), np = b.list.size();
  VerletList shuffled = b.list;
  for (std::size_t c = 0; c < np; ++c) {  // distinct values to follow
    shuffled.history_x[c] = 1.0 + c;
    shuffled.force_y[c] = -2.0 * c;
  }
  const VerletList original = shuffled;
  test::reverse_pair_order(shuffled);
  ASSERT_FALSE(shuffled.grouped_by_owner(n, b.particles.id.data()));

  shuffled.group_by_owner(n, b.particles.id.data());
  EXPECT_TRUE(shuffled.grouped_by_owner(n, b.particles.id.data()));
  EXPECT_EQ(shuffled.owner_start, original.owner_start);
  EXPECT_EQ(shuffled.incident, original.incident);
  for (std::size_t c = 0; c < np; ++c) {
    ASSERT_EQ(shuffled.i[c], original.i[c]);
    ASSERT_EQ(shuffled.j[c], original.j[c]);
    ASSERT_EQ(shuffled.shift[c], original.shift[c]);
    ASSERT_EQ(shuffled.history_x[c], original.history_x[c]);
    ASSERT_EQ(shuffled.force_y[c], original.force_y[c]);
    ASSERT_EQ(shuffled.effective_mass[c], original.effective_mass[c]);
  }
}

/// Replays the schedule's order of events and checks its dependencies: a pair's kernel
/// call reads both particles and writes a record each reads, so neither may have been
/// integrated before it; a particle's integration needs every one of its records.
void check_schedule(const StreamSchedule& s, const VerletList& list, std::size_t n) {
  const std::size_t np = list.size();
  // Every pair in exactly one kernel call, in order.
  ASSERT_EQ(s.pair_begin.front(), 0u);
  ASSERT_EQ(s.pair_begin.back(), np);
  for (std::size_t k = 0; k + 1 < s.pair_begin.size(); ++k) {
    ASSERT_LE(s.pair_begin[k], s.pair_begin[k + 1]);
    ASSERT_TRUE(s.pair_begin[k] % 8 == 0 || s.pair_begin[k] == np);  // vector batches
  }
  // Every particle integrated exactly once.
  std::vector<int> times(n, 0);
  for (const auto* runs : {&s.runs, &s.deferred})
    for (const ParticleRun& r : *runs)
      for (std::size_t a = r.begin; a < r.end; ++a) ++times[a];
  for (std::size_t a = 0; a < n; ++a) ASSERT_EQ(times[a], 1) << "particle " << a;

  // Time stamps: thread t's events are ordered; "before the barrier" < "after".
  // pair_time[c] = (thread, position); integrated[a] = (thread, position) or after barrier.
  const std::size_t after_barrier = ~std::size_t{0};
  std::vector<int> pair_thread(np, -1), particle_thread(n, -1);
  std::vector<std::size_t> pair_pos(np), particle_pos(n, after_barrier);
  for (int t = 0; t < s.threads; ++t) {
    std::size_t pos = 0;
    for (std::size_t k = s.chunk_begin[t]; k < s.chunk_begin[t + 1]; ++k) {
      for (std::size_t c = s.pair_begin[k]; c < s.pair_begin[k + 1]; ++c) {
        pair_thread[c] = t;
        pair_pos[c] = pos;
      }
      ++pos;
      for (std::size_t r = s.run_begin[k]; r < s.run_begin[k + 1]; ++r)
        for (std::size_t a = s.runs[r].begin; a < s.runs[r].end; ++a) {
          particle_thread[a] = t;
          particle_pos[a] = pos;
        }
      ++pos;
    }
    for (std::size_t r = s.deferred_begin[t]; r < s.deferred_begin[t + 1]; ++r)
      for (std::size_t a = s.deferred[r].begin; a < s.deferred[r].end; ++a) particle_thread[a] = t;
  }
  for (std::size_t c = 0; c < np; ++c) {
    for (std::int32_t end : {list.i[c], list.j[c]}) {
      const auto a = static_cast<std::size_t>(end);
      if (particle_pos[a] == after_barrier) continue;  // deferred: after every kernel call
      // Integrated early: only by the thread that computes the pair, after that call.
      ASSERT_EQ(particle_thread[a], pair_thread[c]) << "pair " << c << ", particle " << a;
      ASSERT_LT(pair_pos[c], particle_pos[a]) << "pair " << c << ", particle " << a;
    }
  }
}

TEST(StreamSchedule, EveryDependencyHoldsForOneToFiveThreads) {
  const Built b = built_list(true);
  const std::size_t n = b.particles.size();
  for (int threads = 1; threads <= 5; ++threads) {
    for (std::size_t chunk : {512u, 1000u, 2048u}) {
      SCOPED_TRACE(testing::Message() << threads << " threads, chunk " << chunk);
      const StreamSchedule s = make_stream_schedule(b.list, n, threads, chunk, 8);
      check_schedule(s, b.list, n);
      if (threads == 1) {
        EXPECT_EQ(s.deferred_particles(), 0u);
      }
      // Spatially sorted: only the rows at thread boundaries (and the rows that meet them
      // across the periodic boundary in y) wait for the barrier.
      if (threads == 2 && chunk == 512) {
        EXPECT_GT(s.deferred_particles(), 0u);
        EXPECT_LT(s.deferred_particles(), n / 8);
        // Gaps closed: the deferred particles form a few long runs, not one per particle;
        // the even share-out between the threads cuts one of them.
        EXPECT_LE(s.deferred.size(), 5u);
        std::size_t short_runs = 0;
        for (const ParticleRun& r : s.deferred) short_runs += r.end - r.begin < 16 ? 1 : 0;
        EXPECT_LE(short_runs, 1u);
      }
      // Shared out evenly (to a vector width), whichever threads own them.
      const std::size_t share = s.deferred_particles() / static_cast<std::size_t>(threads);
      for (int t = 0; t < threads; ++t) {
        std::size_t mine = 0;
        for (std::size_t r = s.deferred_begin[t]; r < s.deferred_begin[t + 1]; ++r)
          mine += s.deferred[r].end - s.deferred[r].begin;
        EXPECT_LE(mine, share + 8) << "thread " << t;
        EXPECT_GE(mine + 8 * static_cast<std::size_t>(threads), share) << "thread " << t;
      }
    }
  }
}

TEST(StreamSchedule, EveryDependencyHoldsForUnevenSplits) {
  // The balancer (stream_balance.hpp) may give any thread any contiguous share, even none.
  const Built b = built_list(true);
  const std::size_t n = b.particles.size(), chunk = 512, chunks = (n + chunk - 1) / chunk;
  ASSERT_GE(chunks, 6u);
  const std::vector<std::vector<std::size_t>> splits = {
      {0, 1, chunks},      {0, chunks - 1, chunks}, {0, chunks / 3, chunks},
      {0, 0, chunks},      {0, 1, 2, chunks},       {0, chunks - 2, chunks - 1, chunks},
      {0, 2, 2, 5, chunks}};
  for (const auto& split : splits) {
    const int threads = static_cast<int>(split.size()) - 1;
    SCOPED_TRACE(testing::Message() << threads << " threads, second boundary " << split[1]);
    const StreamSchedule s = make_stream_schedule(b.list, n, threads, chunk, 8, split);
    EXPECT_EQ(s.chunk_begin, split);
    check_schedule(s, b.list, n);
  }
  // Not a partition of the chunks: too few entries for 2 threads, decreasing, not
  // starting at 0, not ending at the chunk count.
  EXPECT_THROW(make_stream_schedule(b.list, n, 2, chunk, 8, {0, chunks}), std::invalid_argument);
  for (const std::vector<std::size_t>& bad : std::vector<std::vector<std::size_t>>{
           {0, 3, 2, chunks}, {1, 2, 3, chunks}, {0, 2, 3, chunks + 1}})
    EXPECT_THROW(make_stream_schedule(b.list, n, 3, chunk, 8, bad), std::invalid_argument);
}

TEST(StreamSchedule, AnUnsortedListIsStillScheduledCorrectly) {
  // Without a re-sort the particles' order is random: most particles have partners in
  // other threads' ranges, and the schedule must defer rather than race.
  const Built b = built_list(false);
  const std::size_t n = b.particles.size();
  for (int threads : {2, 3}) {
    const StreamSchedule s = make_stream_schedule(b.list, n, threads, 512, 8);
    check_schedule(s, b.list, n);
    EXPECT_GT(s.deferred_particles(), n / 4);
  }
}

// The reduction's processing order (PairRecordView::order): within every whole block of
// kReductionBlock particles, a permutation of the block by incident count, equal counts in
// index order; the particles after the last whole block in index order.
TEST(StreamSchedule, ReductionOrderSortsEachWholeBlockByIncidentCount) {
  const Built b = built_list(true);
  const std::size_t n = b.particles.size();
  const std::uint32_t* start = b.list.incident_start.data();
  for (std::size_t m : {n, n - 37, std::size_t{63}, std::size_t{0}}) {  // tails of any length
    const std::vector<std::uint32_t> order = reduction_order(start, m);
    ASSERT_EQ(order.size(), m);
    const std::size_t whole = m / kReductionBlock * kReductionBlock;
    std::size_t moved = 0;
    for (std::size_t first = 0; first < whole; first += kReductionBlock) {
      std::vector<std::uint32_t> expected(kReductionBlock);
      std::iota(expected.begin(), expected.end(), static_cast<std::uint32_t>(first));
      std::stable_sort(expected.begin(), expected.end(), [&](std::uint32_t u, std::uint32_t v) {
        return std::min(start[u + 1] - start[u], 15u) < std::min(start[v + 1] - start[v], 15u);
      });
      for (std::size_t k = 0; k < kReductionBlock; ++k) {
        ASSERT_EQ(order[first + k], expected[k]) << "block at " << first << ", slot " << k;
        moved += order[first + k] != first + k;
      }
    }
    for (std::size_t a = whole; a < m; ++a) EXPECT_EQ(order[a], a);
    if (whole > 0) {  // the order is not the index order
      EXPECT_GT(moved, whole / 2);
    }
  }
}

TEST(StreamSchedule, RejectsAListWithoutOwnerIndex) {
  Built b = built_list(true);
  b.list.owner_start.clear();
  EXPECT_THROW(make_stream_schedule(b.list, b.particles.size(), 2, 512, 8), std::invalid_argument);
}

}  // namespace
}  // namespace dstmd
