// Neighbour search: cell grid with sheared images against brute force, and the skin
// criterion under shear (SPEC.md section 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include <dstmd/neighbour/cell_grid.hpp>
#include <dstmd/neighbour/neighbour_search.hpp>
#include "neighbour/parallel_counting_sort.hpp"
#include <dstmd/core/shift_table.hpp>
#include "neighbour/small_sort.hpp"
#include "support/test_support.hpp"

namespace dstmd {
namespace {

using PairKey = std::tuple<std::int32_t, std::int32_t, int>;

// Orientation-free key: (smaller index, larger index, shift of the larger's image).
PairKey normalise(std::int32_t i, std::int32_t j, std::uint8_t k) {
  if (i < j) return {i, j, k};
  return {j, i, shift_index(-shift_kx(k), -shift_ky(k))};
}

std::multiset<PairKey> as_set(const std::vector<CandidatePair>& pairs) {
  std::multiset<PairKey> s;
  for (const auto& p : pairs) s.insert(normalise(p.i, p.j, p.shift));
  return s;
}

TEST(CellGrid, EqualsBruteForceForOffsetsThatAreNotMultiplesOfTheCellWidth) {
  const double skin = 0.3, cut = 2 * 0.7 + skin;
  for (std::uint64_t seed : {1u, 2u}) {
    const auto scene = test::random_scene(700, 31.0, 23.5, seed);
    const LeesEdwardsBox box(scene.lx, scene.ly, 0.0, 0.05);
    CellGrid grid;
    grid.bin(scene.particles.x.data(), scene.particles.y.data(), 700, box, cut);
    const double wx = scene.lx / grid.columns();
    for (double offset : {0.0, wx, 3 * wx, 0.37 * wx, 2.5 * wx, 7.77, scene.lx - 1e-9,
                          scene.lx - 0.5 * wx, 1e-12}) {
      std::vector<CandidatePair> fast, slow;
      grid.candidate_pairs(scene.particles.x.data(), scene.particles.y.data(),
                           scene.particles.radius.data(), offset, skin, fast);
      brute_force_pairs(scene.particles.x.data(), scene.particles.y.data(),
                        scene.particles.radius.data(), 700, box, offset, skin, slow);
      const auto a = as_set(fast), b = as_set(slow);
      EXPECT_EQ(a.size(), fast.size());
      EXPECT_EQ(a, b) << "offset " << offset << " seed " << seed;
      // No duplicates: a multiset equal to a set of unique keys.
      EXPECT_EQ(std::set<PairKey>(a.begin(), a.end()).size(), a.size());
      // Image pairs across the boundary exist in this test.
      int image_pairs = 0;
      for (const auto& p : fast) image_pairs += shift_ky(p.shift) != 0;
      EXPECT_GT(image_pairs, 10);
    }
  }
}

TEST(CellGrid, WithIdsEveryPairComesInCanonicalOrientation) {
  // The rebuild takes the grid's pairs as they come: with ids, i must be the smaller id and
  // the shift that of j's image seen from i, i.e. the same pairs as without ids, each
  // either as found or swapped with the inverse shift.
  const double skin = 0.3, cut = 2 * 0.7 + skin;
  const auto scene = test::random_scene(700, 31.0, 23.5, 3);
  const LeesEdwardsBox box(scene.lx, scene.ly, 0.0, 0.05);
  std::vector<std::int64_t> id(700);
  test::SplitMix rng{8};
  for (std::size_t a = 0; a < id.size(); ++a) id[a] = static_cast<std::int64_t>(a + 1);
  for (std::size_t a = id.size() - 1; a > 0; --a)  // ids in random order over the cells
    std::swap(id[a], id[rng.next() % (a + 1)]);
  CellGrid grid;
  grid.bin(scene.particles.x.data(), scene.particles.y.data(), 700, box, cut);
  for (double offset : {0.0, 0.37, 7.77}) {
    std::vector<CandidatePair> plain, oriented;
    const Particles& p = scene.particles;
    grid.candidate_pairs(p.x.data(), p.y.data(), p.radius.data(), offset, skin, plain);
    grid.candidate_pairs(p.x.data(), p.y.data(), p.radius.data(), offset, skin, oriented,
                         id.data());
    ASSERT_EQ(plain.size(), oriented.size());
    int swapped = 0;
    for (std::size_t q = 0; q < plain.size(); ++q) {
      const CandidatePair& a = plain[q];
      const CandidatePair& b = oriented[q];
      EXPECT_LT(id[b.i], id[b.j]);
      if (id[a.i] < id[a.j]) {
        EXPECT_TRUE(a.i == b.i && a.j == b.j && a.shift == b.shift) << "pair " << q;
      } else {
        ++swapped;
        EXPECT_TRUE(a.i == b.j && a.j == b.i &&
                    b.shift == shift_index(-shift_kx(a.shift), -shift_ky(a.shift)))
            << "pair " << q;
      }
    }
    EXPECT_GT(swapped, static_cast<int>(plain.size() / 4));
  }
}

TEST(ParallelCountingSort, IsTheSerialStableSortForAnyThreadCount) {
  // Keys with many repeats and empty buckets; items must land in key order and, within a
  // key, in input order, whatever the thread count (the rebuild's pair grouping and
  // incident lists rely on it for thread-count independent lists).
  const std::size_t count = 10007, keys = 3001;
  test::SplitMix rng{21};
  std::vector<std::uint32_t> key(count);
  for (auto& k : key) k = static_cast<std::uint32_t>(rng.next() % (keys / 2)) * 2;
  std::vector<std::uint32_t> expected(count);
  for (std::size_t q = 0; q < count; ++q) expected[q] = static_cast<std::uint32_t>(q);
  std::stable_sort(expected.begin(), expected.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  for (int threads : {1, 2, 3, 5}) {
    test::ThreadCount use(threads);
    std::vector<std::uint32_t> out(count, 0xFFFFFFFFu), start, scratch;
    parallel_counting_sort(
        count, keys, [&](std::size_t q) { return key[q]; },
        [&](std::size_t q, std::uint32_t slot) { out[slot] = static_cast<std::uint32_t>(q); },
        start, scratch);
    EXPECT_EQ(out, expected) << threads << " threads";
    ASSERT_EQ(start.size(), keys + 1);
    EXPECT_EQ(start.front(), 0u);
    EXPECT_EQ(start.back(), count);
    for (std::size_t k = 0; k < keys; ++k)
      for (std::uint32_t s = start[k]; s < start[k + 1]; ++s)
        ASSERT_EQ(key[out[s]], k) << "slot " << s << ", " << threads << " threads";
  }
}

TEST(CellGrid, SmallestGridAndEmptyCells) {
  // 4 x 3 cells exactly, few particles, many cells empty.
  const double skin = 0.2, cut = 1.6;
  const auto scene = test::random_scene(9, 4 * cut, 3 * cut, 9);
  const LeesEdwardsBox box(scene.lx, scene.ly, 0.0, 0.05);
  ASSERT_TRUE(CellGrid::fits(box, cut));
  CellGrid grid;
  grid.bin(scene.particles.x.data(), scene.particles.y.data(), 9, box, cut);
  for (double offset : {0.0, 0.7, 2.9, 5.5}) {
    std::vector<CandidatePair> fast, slow;
    grid.candidate_pairs(scene.particles.x.data(), scene.particles.y.data(),
                         scene.particles.radius.data(), offset, skin, fast);
    brute_force_pairs(scene.particles.x.data(), scene.particles.y.data(),
                      scene.particles.radius.data(), 9, box, offset, skin, slow);
    EXPECT_EQ(as_set(fast), as_set(slow));
  }
}

TEST(CellGrid, SparseBoxGetsWiderCellsAndTheSamePairs) {
  // 24 pairs of touching disks scattered over a box 1e9 cutoffs wide (some across the
  // boundaries): cells a cutoff wide would number 1e18 and overflow the int cell index
  // (found by tests/fuzz/fuzz_checkpoint). Wider cells must find exactly the same pairs.
  const double skin = 0.2, cut = 1.6, l = 1.6e9;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, l);
  Particles p;
  p.resize(48);
  for (std::size_t a = 0; a < 48; a += 2) {
    const double x = a < 8 ? l - 0.4 : u(rng), y = a >= 8 && a < 16 ? l - 0.3 : u(rng);
    p.x[a] = x;
    p.y[a] = y;
    p.x[a + 1] = std::fmod(x + 0.9, l);
    p.y[a + 1] = std::fmod(y + 0.3, l);
  }
  for (std::size_t a = 0; a < 48; ++a) {
    p.id[a] = static_cast<std::int64_t>(a + 1);
    p.radius[a] = 0.5;
  }
  const LeesEdwardsBox box(l, l, 0.0, 0.05);
  CellGrid grid;
  grid.bin(p.x.data(), p.y.data(), 48, box, cut);
  EXPECT_LE(static_cast<double>(grid.columns()) * grid.rows(), 4.0 * 48 + 64);
  EXPECT_GE(grid.columns(), 4);
  EXPECT_GE(grid.rows(), 3);
  for (double offset : {0.0, 0.37 * l, l - 0.1}) {
    std::vector<CandidatePair> fast, slow;
    grid.candidate_pairs(p.x.data(), p.y.data(), p.radius.data(), offset, skin, fast);
    brute_force_pairs(p.x.data(), p.y.data(), p.radius.data(), 48, box, offset, skin, slow);
    EXPECT_EQ(as_set(fast), as_set(slow)) << "offset " << offset;
    EXPECT_GE(slow.size(), offset == 0.0 ? 24u : 20u);  // the y-crossing pairs move apart
  }
}

// All touching pairs at the current positions must be in the list.
void expect_list_covers_contacts(const Particles& p, const LeesEdwardsBox& box,
                                 const NeighbourSearch& search, const VerletList& list,
                                 std::int64_t geometry_step) {
  std::vector<CandidatePair> contacts;
  brute_force_pairs(p.x.data(), p.y.data(), p.radius.data(), p.size(), box,
                    search.list_offset(box, geometry_step), 0.0, contacts);
  std::set<PairKey> listed;
  for (std::size_t c = 0; c < list.size(); ++c)
    listed.insert(normalise(list.i[c], list.j[c], list.shift[c]));
  for (const auto& c : contacts)
    ASSERT_TRUE(listed.count(normalise(c.i, c.j, c.shift)))
        << "missed contact " << c.i << "-" << c.j << " at step " << geometry_step;
}

TEST(RebuildCriterion, AffineShearAloneConsumesTheSkinWorstCaseAcrossTheBoundary) {
  // Pairs that approach fastest under affine shear: branch vector at 135 degrees, length
  // just above the list cutoff, one pair across the Lees–Edwards boundary and one inside.
  // Particles move exactly with the affine flow (zero non-affine displacement), so only
  // the strain term of the criterion can trigger the rebuild.
  const double lx = 20.0, ly = 20.0, rate = 0.02, dt = 0.05, skin = 0.2;
  const LeesEdwardsBox box(lx, ly, rate, dt, 0.0);
  Particles p = test::make_particles(4, 0.5);
  const double d = (1.0 + skin + 1e-6) / std::sqrt(2.0);
  // Inside: i at (10, 10), j at (10 + d, 10 - d): r_ij = (-d, d), approaches as x shears.
  p.x[0] = 10.0, p.y[0] = 10.0;
  p.x[1] = 10.0 + d, p.y[1] = 10.0 - d;
  // Across: i near the top, j's image above-left of it.
  p.x[2] = 5.0, p.y[2] = ly - 0.1;
  p.x[3] = 5.0 - d, p.y[3] = -0.1 + d;
  NeighbourSettings ns;
  ns.skin = skin;
  NeighbourSearch search(ns);
  VerletList list;
  search.rebuild(p, box, 0, list);
  int rebuilds = 0;
  bool touched = false;
  for (std::int64_t n = 1; n < 4000 && !touched; ++n) {
    // Affine motion: x += rate * y * dt for every particle (in lab frame).
    for (std::size_t a = 0; a < 4; ++a) p.x[a] += rate * p.y[a] * dt;
    if (search.needs_rebuild(p, box, n)) {
      search.rebuild(p, box, n, list);
      ++rebuilds;
    }
    expect_list_covers_contacts(p, box, search, list, n);
    std::vector<CandidatePair> contacts;
    brute_force_pairs(p.x.data(), p.y.data(), p.radius.data(), 4, box,
                      search.list_offset(box, n), 0.0, contacts);
    touched = contacts.size() == 2;
  }
  EXPECT_TRUE(touched);
  EXPECT_GE(rebuilds, 1);
}

TEST(RebuildCriterion, RandomNonAffineMotionUnderShearNeverMissesAContact) {
  const auto scene = test::lattice_scene(24, 20, 1.15, 0.05, 0.0, 0.0, 7);
  const LeesEdwardsBox box(scene.lx, scene.ly, 5e-3, 0.05, 3.3);
  Particles p = scene.particles;
  NeighbourSettings ns;
  ns.skin = 0.25;
  NeighbourSearch search(ns);
  VerletList list;
  search.rebuild(p, box, 0, list);
  std::uint64_t state = 12345;
  auto rnd = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53 - 0.5;
  };
  int rebuilds = 0;
  for (std::int64_t n = 1; n <= 1500; ++n) {
    for (std::size_t a = 0; a < p.size(); ++a) {
      p.x[a] += box.shear_rate() * p.y[a] * 0.05 + 0.004 * rnd();
      p.y[a] += 0.004 * rnd();
    }
    if (search.needs_rebuild(p, box, n)) {
      search.rebuild(p, box, n, list);
      ++rebuilds;
    }
    expect_list_covers_contacts(p, box, search, list, n);
  }
  EXPECT_GE(rebuilds, 3);  // the list was rebuilt several times, not every step
  EXPECT_LT(rebuilds, 100);
}

// The rebuild's per-group sort: agrees with a stable sort on random ranges with repeated
// keys (stability matters only for equal keys, which the list never holds, but the test
// pins it down), including the empty and one-element ranges and the long ranges that go
// to the library sort.
TEST(SmallSort, AgreesWithStableSortIncludingTies) {
  std::mt19937 rng(5);
  for (std::size_t n = 0; n < 80; ++n) {
    std::vector<std::pair<int, int>> v(n);
    for (std::size_t k = 0; k < n; ++k) v[k] = {static_cast<int>(rng() % 7), static_cast<int>(k)};
    auto expected = v;
    auto by_key = [](const auto& a, const auto& b) { return a.first < b.first; };
    std::stable_sort(expected.begin(), expected.end(), by_key);
    small_sort(v.begin(), v.end(), by_key);
    EXPECT_EQ(v, expected) << "n = " << n;
  }
}

// A list that grows by a few pairs keeps its storage: the capacity headroom means a
// fluctuating pair count does not reallocate at every new maximum.
TEST(VerletListStorage, SmallGrowthDoesNotReallocate) {
  VerletList list;
  list.resize(100000);
  const double* history = list.history_x.data();
  const std::int32_t* i = list.i.data();
  list.resize(100000 + 1000);
  EXPECT_EQ(list.history_x.data(), history);
  EXPECT_EQ(list.i.data(), i);
  EXPECT_EQ(list.size(), 101000u);
  EXPECT_EQ(list.history_x[100999], 0.0);
}

}  // namespace
}  // namespace dstmd
