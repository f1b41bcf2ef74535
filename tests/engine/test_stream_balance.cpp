// The streamed step's load balancer (include/dstmd/engine/stream_balance.hpp) on synthetic busy times: it
// moves chunks towards the thread that finishes first, settles where moving one more chunk
// would not shorten the slower side, keeps every thread busy, and never moves on balanced
// measurements. (That any split gives the same trajectory is the stream schedule's
// dependency check, tests/engine/test_stream_schedule.cpp.)
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <dstmd/engine/stream_balance.hpp>

namespace dstmd {
namespace {

/// One measurement period in which thread t needs cost[t] seconds per chunk (plus
/// `fixed[t]` per step, like deferred runs); returns end_step()'s verdict at the period end.
bool run_period(StreamBalancer& b, const std::vector<double>& cost,
                const std::vector<double>& fixed) {
  bool changed = false;
  for (int k = 0; k < StreamBalancer::kPeriod; ++k) {
    for (int t = 0; t < b.threads(); ++t) {
      const auto chunks = static_cast<double>(b.split()[t + 1] - b.split()[t]);
      b.record(t, cost[static_cast<std::size_t>(t)] * chunks + fixed[static_cast<std::size_t>(t)]);
    }
    const bool c = b.end_step();
    if (k + 1 < StreamBalancer::kPeriod) {
      EXPECT_FALSE(c) << "decided before the period ended";
    }
    changed = c;
  }
  return changed;
}

double slowest(const StreamBalancer& b, const std::vector<double>& cost,
               const std::vector<double>& fixed) {
  double worst = 0.0;
  for (int t = 0; t < b.threads(); ++t)
    worst = std::max(worst, cost[static_cast<std::size_t>(t)] *
                                    static_cast<double>(b.split()[t + 1] - b.split()[t]) +
                                fixed[static_cast<std::size_t>(t)]);
  return worst;
}

TEST(StreamBalancer, StartsEvenAndStaysOnBalancedThreads) {
  StreamBalancer b;
  b.reset(2, 32);
  EXPECT_EQ(b.split(), (std::vector<std::size_t>{0, 16, 32}));
  for (int p = 0; p < 20; ++p) EXPECT_FALSE(run_period(b, {1.0, 1.0}, {0.0, 0.0}));
  EXPECT_EQ(b.split(), (std::vector<std::size_t>{0, 16, 32}));
}

TEST(StreamBalancer, MovesWorkToTheFasterThreadAndSettlesAtTheBestSplit) {
  // Thread 1 on a core a third slower, with a fixed cost per step besides (this project's host
  // in a slow phase, bench/RESULTS.md section 10).
  const std::vector<double> cost = {1.0, 4.0 / 3.0}, fixed = {0.0, 0.7};
  StreamBalancer b;
  b.reset(2, 32);
  const double even = slowest(b, cost, fixed);
  for (int p = 0; p < 40; ++p) run_period(b, cost, fixed);
  // The best split of 32 chunks: minimise max(c, (32 - c) 4/3 + 0.7) over c.
  double best = 1e300;
  for (std::size_t c = 1; c < 32; ++c) {
    best = std::min(best, std::max(cost[0] * static_cast<double>(c),
                                   cost[1] * static_cast<double>(32 - c) + fixed[1]));
  }
  const double settled = slowest(b, cost, fixed);
  EXPECT_LT(settled, even * 0.9);
  EXPECT_LE(settled, best * (1.0 + 2.0 * StreamBalancer::kHysteresis) + cost[1]);
  // Settled: no further moves on the same speeds.
  const std::vector<std::size_t> split = b.split();
  for (int p = 0; p < 10; ++p) EXPECT_FALSE(run_period(b, cost, fixed));
  EXPECT_EQ(b.split(), split);
  // The speeds swap (the other vCPU is now the slow one): the split follows.
  for (int p = 0; p < 40; ++p) run_period(b, {4.0 / 3.0, 1.0}, fixed);
  EXPECT_LT(b.split()[1], 16u);
}

TEST(StreamBalancer, KeepsAChunkOnEveryThreadAndBalancesEveryBoundary) {
  // One thread ten times slower than the other two.
  const std::vector<double> cost = {1.0, 10.0, 1.0}, fixed = {0.0, 0.0, 0.0};
  StreamBalancer b;
  b.reset(3, 12);
  for (int p = 0; p < 60; ++p) run_period(b, cost, fixed);
  for (int t = 0; t < 3; ++t) EXPECT_GE(b.split()[t + 1] - b.split()[t], 1u) << t;
  EXPECT_EQ(b.split()[2] - b.split()[1], 1u);  // the slow thread keeps one chunk
  EXPECT_EQ(b.split().front(), 0u);
  EXPECT_EQ(b.split().back(), 12u);
}

TEST(StreamBalancer, ConvergesInAFewPeriodsWithManyChunks) {
  // N = 1M has 512 chunks of 2048 particles: one chunk per decision would take dozens of
  // periods to follow a 30 % slower thread; half-way moves take a few.
  const std::vector<double> cost = {1.0, 1.3}, fixed = {0.0, 0.0};
  StreamBalancer b;
  b.reset(2, 512);
  const double even = slowest(b, cost, fixed);
  for (int p = 0; p < 8; ++p) run_period(b, cost, fixed);
  // Optimum: c = 512 * 1.3 / 2.3 = 289.4 chunks on the fast thread, time 289.4; the
  // balancer stops where a move would gain less than the hysteresis.
  const double optimum = 512.0 * 1.3 / 2.3;
  EXPECT_LT(slowest(b, cost, fixed), (1.0 + 2.0 * StreamBalancer::kHysteresis) * optimum);
  EXPECT_LT(slowest(b, cost, fixed), 0.92 * even);
  // And stays: balanced within the hysteresis, no more moves.
  const std::vector<std::size_t> split = b.split();
  for (int p = 0; p < 10; ++p) run_period(b, cost, fixed);
  EXPECT_LE(std::max(b.split()[1], split[1]) - std::min(b.split()[1], split[1]), 1u);
}

TEST(StreamBalancer, ResetForgetsTheSplit) {
  StreamBalancer b;
  b.reset(2, 32);
  for (int p = 0; p < 10; ++p) run_period(b, {1.0, 2.0}, {0.0, 0.0});
  EXPECT_NE(b.split()[1], 16u);
  b.reset(2, 8);
  EXPECT_EQ(b.split(), (std::vector<std::size_t>{0, 4, 8}));
  EXPECT_EQ(b.chunks(), 8u);
}

}  // namespace
}  // namespace dstmd
