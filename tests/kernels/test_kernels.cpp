// Vector contact kernels against the scalar reference kernel (GROMACS
// nbnxm/tests/kernel_test.cpp style): every instruction set this CPU runs, on identical
// copies of one dense Lees–Edwards scene, pair by pair in ulps of the force scale; then
// whole trajectories against the reference and at 1 and 2 OpenMP threads.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ostream>
#include <string>
#include <vector>

#include <dstmd/kernels/dispatch.hpp>
#include <dstmd/kernels/particle/kinematic_rows.hpp>
#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

// Tolerance of the pair-by-pair comparison: |simd - reference| <= kUlps * eps * RMS, with
// eps = DBL_EPSILON (one ulp of 1) and RMS the root mean square of that quantity over all
// pairs of the scene's list (non-touching pairs included, which only lowers the scale).
//
// Where the ulps come from: the vector kernel rounds differently in a few places
// (kernels/contact/contact_kernel_simd.hpp header): rinv = 1/sqrt(r^2), r = r^2 rinv and
// 1/r^2 = rinv^2 instead of sqrt and two divisions, FMAs, the Coulomb test on squared
// magnitudes, the cap ratio from one division and 1/kt precomputed. The dominant term is r:
// it may differ from the correctly rounded sqrt by up to ~1.5 ulp of r, and it enters the
// normal force kn (R_i + R_j - r) undivided, so a pair's force is off by about
// n_ulp(r) * eps * kn * r. In units of eps * RMS(F) that is n_ulp(r) * kn r / RMS(F), about
// 40 per ulp of r in this scene (r ~ 1.3, RMS force_x 0.035): the worst pair measured has r
// one ulp off and a force_x deviation of 30 ulps of the RMS. The torque and history inherit
// the same error through 1/r and the projection, plus the cancellation in the Coulomb reset
// (fn/fs)(s + c) - c.
//
// Measured largest deviations, in ulps of the RMS (this scene, seed 11, mu 0.1, 1184 pairs,
// 934 touching, 473 sliding; printed by EveryPairWithinUlpsOfTheForceScale; about the same
// with update_history false):
//   kernels of 68aaf0e (AVX-512: 14-bit rsqrt estimate + two Newton steps; the cap ratio
//   as fn * rsqrt(fs^2) on every ISA):
//     sse2   force 35.8  torque 31.5  history 17.0
//     avx2   force 32.3  torque 31.5  history 17.0
//     avx512 force 55.1  torque 51.1  history 21.9
//   kernels of 996b33f (1/sqrt as a correctly rounded sqrt and a division everywhere):
//     sse2, avx2, avx512  force 30.5  torque 31.5  history 16.1 (avx2 19.4)
// 64 would leave almost no margin for the Newton-refined AVX-512 path. 128 covers the ~60
// that 1.5 ulp of r reaches here with a factor two to spare, while a real change of the
// arithmetic (a dropped term, a wrong sign, a wrong lane) shows up at 1e10 ulps and more
// (tried: scaling one damping term by 1 + 1e-7 fails EveryPairWithinUlps, SinglePairLists
// and OddPairCounts on every ISA). The bound scales with kn r / RMS(F): a softer scene
// needs a larger K.
constexpr double kUlps = 128.0;

constexpr KernelIsa kVectorIsas[] = {KernelIsa::sse2, KernelIsa::avx2, KernelIsa::avx512};

std::vector<KernelIsa> available_vector_isas() {
  std::vector<KernelIsa> v;
  for (KernelIsa k : kVectorIsas)
    if (isa_available(k)) v.push_back(k);
  return v;
}

/// A kernel and how it is fed: rows = the kinematic rows are passed (the vector kernels
/// that load them then do not gather x, y, vx, vy), else only the arrays.
struct KernelVariant {
  KernelIsa isa;
  bool rows = false;
  KernelVariant(KernelIsa k, bool r = false) : isa(k), rows(r) {}  // NOLINT: implicit
};

std::vector<KernelVariant> available_vector_variants() {
  std::vector<KernelVariant> v;
  for (KernelIsa k : available_vector_isas())
    for (bool rows : {false, true}) v.emplace_back(k, rows);
  return v;
}

using test::SplitMix;

/// mu = 0.1 so that the random velocities make part of the contacts slide.
ContactLaw sliding_law() { return ContactLaw{1.0, 0.5, 1.0, 1.0, 0.1, true, true}; }

constexpr double kDt = 0.05;
constexpr double kRate = 1e-3;

/// Lees–Edwards box with an offset that is no multiple of the cell size, so that pairs
/// across the y boundary interact with shifted images.
LeesEdwardsBox sheared_box(const test::Scene& s) {
  return LeesEdwardsBox(s.lx, s.ly, kRate, kDt, 0.37 * s.lx, 0);
}

const test::Scene& dense_scene() {
  static const test::Scene s = test::relaxed_scene(24, 20, 1.15, 1e-3, 1e-3, 11);
  return s;
}

/// Everything a kernel call needs, frozen: particles, shift table, list with histories.
struct KernelScene {
  Particles particles;
  LeesEdwardsBox box;
  ShiftTable shifts;
  VerletList list;
  ContactLaw law;
  std::int64_t geometry_step = 0;  ///< the step whose offset the shift table holds
  std::vector<bool> touching;      ///< r^2 < (R_i + R_j)^2, in the kernels' arithmetic

  mutable aligned_vector<double> rows;  ///< packed from the particles by every view(true)

  ParticleView view(bool with_rows = false) const {
    if (with_rows) {
      rows.assign(kKinematicRow * padded_size(particles.size()), 0.0);
      pack_kinematic_rows(0, particles.size(), particles.x.data(), particles.y.data(),
                          particles.vx.data(), particles.vy.data(), rows.data());
    }
    return ParticleView{particles.x.data(),     particles.y.data(),      particles.vx.data(),
                        particles.vy.data(),    particles.omega.data(),  particles.radius.data(),
                        particles.mass.data(),  with_rows ? rows.data() : nullptr};
  }
  std::size_t touching_count() const {
    return static_cast<std::size_t>(std::count(touching.begin(), touching.end(), true));
  }
};

std::vector<bool> classify(const Particles& p, const VerletList& list, const ShiftTable& t) {
  std::vector<bool> out(list.size());
  for (std::size_t c = 0; c < list.size(); ++c) {
    const std::int32_t i = list.i[c], j = list.j[c];
    const std::uint8_t k = list.shift[c];
    const double dx = p.x[i] - (p.x[j] + t.x[k]);
    const double dy = p.y[i] - (p.y[j] + t.y[k]);
    const double rs = p.radius[i] + p.radius[j];
    out[c] = dx * dx + dy * dy < rs * rs;
  }
  return out;
}

/// The dense scene sheared for 40 steps (histories grow, contacts start to slide), then a
/// fresh list from NeighbourSearch::rebuild (histories carried over by id). Pairs without
/// history (non-touching ones and fresh contacts) get random histories of the size of the
/// others: every pair enters the kernel with a non-zero history, so zeroing on separation
/// is exercised on every non-touching pair.
const KernelScene& kernel_scene() {
  static const KernelScene scene = [] {
    const test::Scene& s = dense_scene();
    EngineSettings settings;
    settings.law = sliding_law();
    settings.kernel = KernelIsa::reference;
    Simulation sim(s.particles, sheared_box(s), settings);
    sim.run(40);
    KernelScene k;
    k.particles = sim.particles();
    k.box = sim.box();
    k.list = sim.verlet_list();
    k.law = settings.law;
    NeighbourSearch search(settings.neighbours);
    const std::int64_t geometry = sim.step_count();
    k.geometry_step = geometry;
    search.rebuild(k.particles, k.box, geometry, k.list);
    k.shifts = ShiftTable::make(k.box.lx(), k.box.ly(), search.list_offset(k.box, geometry),
                                k.box.boundary_velocity());
    double sum = 0.0;
    std::size_t stored = 0;
    for (std::size_t c = 0; c < k.list.size(); ++c)
      if (k.list.history_x[c] != 0.0 || k.list.history_y[c] != 0.0) {
        sum += k.list.history_x[c] * k.list.history_x[c] + k.list.history_y[c] * k.list.history_y[c];
        ++stored;
      }
    const double h = stored > 0 ? std::sqrt(sum / static_cast<double>(stored)) : 1e-3;
    SplitMix rng{2024};
    for (std::size_t c = 0; c < k.list.size(); ++c)
      if (k.list.history_x[c] == 0.0 && k.list.history_y[c] == 0.0) {
        k.list.history_x[c] = h * rng.symmetric();
        k.list.history_y[c] = h * rng.symmetric();
      }
    k.touching = classify(k.particles, k.list, k.shifts);
    return k;
  }();
  return scene;
}

struct KernelRun {
  VerletList list;
  ContactSampleBuffer samples;   // Recording::samples
  ContactSums sums;              // Recording::observations
  PowerRecords records;
};

KernelRun run_kernel(KernelVariant v, bool update, Recording recording, const KernelScene& s,
                     const VerletList& input, std::size_t begin, std::size_t end) {
  KernelRun out{input, {}, {}, {}};
  const PairView pairs = out.list.view();
  out.records.reserve_more(end - begin);
  out.samples.prepare(end - begin);
  KernelRecording destination{&out.samples, ObservationTarget{&out.sums, &out.records}};
  select_contact_kernel(v.isa, update, recording)(s.view(v.rows), pairs, begin, end, s.shifts,
                                                  s.law, kDt, &destination);
  return out;
}
KernelRun run_kernel(KernelVariant v, bool update, bool record, const KernelScene& s,
                     const VerletList& input, std::size_t begin, std::size_t end) {
  return run_kernel(v, update, record ? Recording::samples : Recording::none, s, input, begin,
                    end);
}
KernelRun run_kernel(KernelVariant isa, bool update, bool record, const KernelScene& s,
                     const VerletList& input) {
  return run_kernel(isa, update, record, s, input, 0, input.size());
}

/// A scene of its own made of the particles `keep` of the kernel scene, at the same
/// geometry: its list comes from NeighbourSearch::rebuild (so every per-pair array a list
/// derives from the particles is filled as in a run) and its histories are the kernel
/// scene's, carried over by particle ids.
KernelScene subscene(const std::vector<std::size_t>& keep) {
  const KernelScene& full = kernel_scene();
  static const TangentialHistoryMap histories = [&full] {
    TangentialHistoryMap m;
    m.clear_and_reserve(full.list.size());
    for (std::size_t c = 0; c < full.list.size(); ++c)
      m.insert(full.particles.id[full.list.i[c]], full.particles.id[full.list.j[c]],
               {full.list.history_x[c], full.list.history_y[c]});
    return m;
  }();
  KernelScene k;
  k.box = full.box;
  k.law = full.law;
  k.geometry_step = full.geometry_step;
  const Particles& f = full.particles;
  Particles& p = k.particles;
  p.resize(keep.size());
  for (std::size_t a = 0; a < keep.size(); ++a) {
    const std::size_t b = keep[a];
    p.id[a] = f.id[b];
    p.type[a] = f.type[b];
    p.radius[a] = f.radius[b];
    p.mass[a] = f.mass[b];
    p.x[a] = f.x[b];
    p.y[a] = f.y[b];
    p.vx[a] = f.vx[b];
    p.vy[a] = f.vy[b];
    p.omega[a] = f.omega[b];
  }
  NeighbourSearch search;
  search.rebuild(p, k.box, k.geometry_step, k.list);
  k.shifts = ShiftTable::make(k.box.lx(), k.box.ly(), search.list_offset(k.box, k.geometry_step),
                              k.box.boundary_velocity());
  for (std::size_t c = 0; c < k.list.size(); ++c) {
    const HistoryVector h = histories.find(p.id[k.list.i[c]], p.id[k.list.j[c]]);
    k.list.history_x[c] = h.x;
    k.list.history_y[c] = h.y;
  }
  k.touching = classify(k.particles, k.list, k.shifts);
  return k;
}

const char* const kQuantity[] = {"force_x", "force_y", "torque_unit", "history_x", "history_y"};
const double* quantity(const VerletList& l, int q) {
  switch (q) {
    case 0: return l.force_x.data();
    case 1: return l.force_y.data();
    case 2: return l.torque_unit.data();
    case 3: return l.history_x.data();
    default: return l.history_y.data();
  }
}

double rms(const double* a, std::size_t n) {
  double s = 0.0;
  for (std::size_t c = 0; c < n; ++c) s += a[c] * a[c];
  return n > 0 ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}

bool bitwise_equal(const double* a, const double* b, std::size_t n) {
  return n == 0 || std::memcmp(a, b, n * sizeof(double)) == 0;
}

/// RMS of each compared quantity over all pairs of the scene's list (reference kernel).
struct Scales {
  double rms[5];
};

/// Largest |a - b| / (eps * RMS) per quantity over pairs not in `skip`; fails the test where
/// it exceeds kUlps.
struct UlpDeviation {
  double ulps[5] = {0, 0, 0, 0, 0};
  double worst() const { return *std::max_element(ulps, ulps + 5); }
};

UlpDeviation compare_in_ulps(const VerletList& simd, const VerletList& ref, const Scales& scales,
                             const std::vector<bool>& skip, const std::string& what) {
  UlpDeviation d;
  const std::size_t n = ref.size();
  for (int q = 0; q < 5; ++q) {
    const double* a = quantity(simd, q);
    const double* b = quantity(ref, q);
    const double scale = scales.rms[q];
    const double unit = DBL_EPSILON * scale;
    for (std::size_t c = 0; c < n; ++c) {
      if (!skip.empty() && skip[c]) continue;
      const double diff = std::fabs(a[c] - b[c]);
      if (diff == 0.0) continue;
      const double ulps = unit > 0.0 ? diff / unit : INFINITY;
      d.ulps[q] = std::max(d.ulps[q], ulps);
      EXPECT_LE(ulps, kUlps) << what << ": " << kQuantity[q] << " of pair " << c << " is "
                             << a[c] << ", reference " << b[c] << " (RMS " << scale << ")";
    }
  }
  return d;
}

/// The force scale of the scene: RMS over its whole list of the reference kernel's output.
const Scales& scene_scales(bool update) {
  static const auto make = [](bool u) {
    const KernelScene& s = kernel_scene();
    const KernelRun ref = run_kernel(KernelIsa::reference, u, false, s, s.list);
    Scales out{};
    for (int q = 0; q < 5; ++q) out.rms[q] = rms(quantity(ref.list, q), s.list.size());
    return out;
  };
  static const Scales with_update = make(true), without_update = make(false);
  return update ? with_update : without_update;
}

/// Relative distance of a reference contact from the Coulomb cap: | |F_t trial| - mu |F_n| |
/// / (mu |F_n|), with the trial force rebuilt from the sample's pre-cap history.
double distance_from_cap(const ContactSample& s, const ContactLaw& law) {
  const double ft1 = -(s.kt * s.xi_trial_x + s.damping_mass * s.gamma_t * s.vtx);
  const double ft2 = -(s.kt * s.xi_trial_y + s.damping_mass * s.gamma_t * s.vty);
  const double fn = law.mu * std::hypot(s.fnx, s.fny);
  return std::fabs(std::hypot(ft1, ft2) - fn) / fn;
}

/// Pairs whose sliding flag differs between the two recorded runs; each must sit within a
/// relative 1e-12 of the cap (there the two roundings may decide differently).
std::vector<bool> sliding_disagreements(const ContactSampleBuffer& simd,
                                        const ContactSampleBuffer& ref, std::size_t pairs,
                                        const ContactLaw& law, std::size_t* sliding_count) {
  std::vector<bool> differ(pairs, false);
  EXPECT_EQ(simd.contacts().size(), ref.contacts().size());
  const std::size_t n = std::min(simd.contacts().size(), ref.contacts().size());
  *sliding_count = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const ContactSample &a = simd.contacts()[k], &b = ref.contacts()[k];
    EXPECT_EQ(a.pair, b.pair);
    *sliding_count += b.sliding;
    if (a.sliding != b.sliding) {
      differ[b.pair] = true;
      EXPECT_LE(distance_from_cap(b, law), 1e-12) << "sliding flags differ far from the cap, pair "
                                                   << b.pair;
    }
  }
  return differ;
}

class KernelVsReference : public ::testing::TestWithParam<KernelVariant> {};

TEST_P(KernelVsReference, SceneHasImagesTouchingAndSlidingContacts) {
  const KernelScene& s = kernel_scene();
  std::size_t images = 0;
  for (std::size_t c = 0; c < s.list.size(); ++c) images += shift_ky(s.list.shift[c]) != 0;
  EXPECT_GT(images, 10u) << "pairs across the sheared y boundary";
  EXPECT_NE(s.shifts.x[shift_index(0, 1)], 0.0);
  EXPECT_GT(s.touching_count(), s.list.size() / 4);
  EXPECT_LT(s.touching_count(), s.list.size());
  EXPECT_GT(s.list.size(), 1024u) << "more than one 1024-pair chunk for the thread tests";
  const KernelRun ref = run_kernel(KernelIsa::reference, true, true, s, s.list);
  std::size_t sliding = 0;
  for (const ContactSample& c : ref.samples.contacts()) sliding += c.sliding;
  std::printf("scene: %zu particles, %zu pairs, %zu touching, %zu sliding, %zu image pairs\n",
              s.particles.size(), s.list.size(), s.touching_count(), sliding, images);
  EXPECT_GT(sliding, 20u);
  EXPECT_LT(sliding, s.touching_count());
}

TEST_P(KernelVsReference, EveryPairWithinUlpsOfTheForceScale) {
  const KernelScene& s = kernel_scene();
  for (bool update : {true, false}) {
    const KernelRun ref = run_kernel(KernelIsa::reference, update, true, s, s.list);
    const KernelRun simd = run_kernel(GetParam(), update, true, s, s.list);
    std::size_t sliding = 0;
    const std::vector<bool> skip =
        sliding_disagreements(simd.samples, ref.samples, s.list.size(), s.law, &sliding);
    const std::string what = std::string(isa_name(GetParam().isa)) + (update ? " update" : " setup");
    const UlpDeviation d = compare_in_ulps(simd.list, ref.list, scene_scales(update), skip, what);
    std::printf("%-13s max deviation in ulps of the RMS: fx %.2f fy %.2f torque %.2f hx %.2f "
                "hy %.2f (%zu sliding, %zu flags differ)\n",
                what.c_str(), d.ulps[0], d.ulps[1], d.ulps[2], d.ulps[3], d.ulps[4], sliding,
                static_cast<std::size_t>(std::count(skip.begin(), skip.end(), true)));
    RecordProperty(std::string("max_ulps_") + (update ? "update" : "setup"),
                   std::to_string(d.worst()));
  }
}

TEST_P(KernelVsReference, SlidingFlagsAgreeExceptAtTheCap) {
  const KernelScene& s = kernel_scene();
  for (bool update : {true, false}) {
    const KernelRun ref = run_kernel(KernelIsa::reference, update, true, s, s.list);
    const KernelRun simd = run_kernel(GetParam(), update, true, s, s.list);
    std::size_t sliding = 0;
    sliding_disagreements(simd.samples, ref.samples, s.list.size(), s.law, &sliding);
    EXPECT_GT(sliding, 0u);
  }
}

TEST_P(KernelVsReference, NonTouchingPairsGiveExactZeros) {
  const KernelScene& s = kernel_scene();
  for (bool update : {true, false}) {
    const KernelRun simd = run_kernel(GetParam(), update, false, s, s.list);
    std::size_t checked = 0;
    for (std::size_t c = 0; c < s.list.size(); ++c) {
      if (s.touching[c]) {
        EXPECT_TRUE(simd.list.force_x[c] != 0.0 || simd.list.force_y[c] != 0.0) << c;
        continue;
      }
      ASSERT_NE(s.list.history_x[c], 0.0);  // the input carried a history
      for (int q = 0; q < 5; ++q)
        EXPECT_EQ(quantity(simd.list, q)[c], 0.0) << kQuantity[q] << " of pair " << c;
      ++checked;
    }
    EXPECT_GT(checked, 100u);
  }
}

TEST_P(KernelVsReference, OddPairCountsMaskTheRemainderLanes) {
  // Lists of 8k + r pairs, r = 1..7 (so a remainder for every width): the particles of the
  // lowest rows of the scene, as many as give that count with a touching pair in the
  // masked last batch. The padding must stay zero. (Padding entries are pair 0-0 with shift
  // index 0, the image at (-2 Lx - s, -Ly), which never touches: the kernel's lane mask is a
  // second line of defence, and a mutation that drops it is not visible here.)
  const KernelScene& s = kernel_scene();
  const std::size_t w = isa_width(GetParam().isa);
  std::vector<std::size_t> by_height(s.particles.size());
  for (std::size_t a = 0; a < by_height.size(); ++a) by_height[a] = a;
  std::sort(by_height.begin(), by_height.end(),
            [&](std::size_t a, std::size_t b) { return s.particles.y[a] < s.particles.y[b]; });
  std::vector<bool> found(8, false);
  for (std::size_t m = 24; m <= 160; ++m) {
    if (std::count(found.begin() + 1, found.end(), true) == 7) break;
    const KernelScene sub =
        subscene(std::vector<std::size_t>(by_height.begin(), by_height.begin() + m));
    const std::size_t n = sub.list.size(), r = n % 8;
    if (r == 0 || found[r]) continue;
    bool live_tail = false;
    for (std::size_t c = n - n % w; c < n; ++c) live_tail = live_tail || sub.touching[c];
    if (n % w != 0 && !live_tail) continue;
    if (sub.touching_count() == n) continue;  // want non-touching pairs too
    found[r] = true;
    for (bool update : {true, false}) {
      const KernelRun ref = run_kernel(KernelIsa::reference, update, false, sub, sub.list);
      const KernelRun simd = run_kernel(GetParam(), update, false, sub, sub.list);
      compare_in_ulps(simd.list, ref.list, scene_scales(update), {},
                      "odd list of " + std::to_string(n) + " pairs");
      for (std::size_t c = 0; c < n; ++c)
        if (!sub.touching[c]) {
          for (int q = 0; q < 5; ++q) EXPECT_EQ(quantity(simd.list, q)[c], 0.0);
        }
      for (std::size_t c = n; c < simd.list.force_x.size(); ++c)
        for (int q = 0; q < 5; ++q) EXPECT_EQ(quantity(simd.list, q)[c], 0.0) << "padding " << c;
    }
  }
  for (std::size_t r = 1; r < 8; ++r) EXPECT_TRUE(found[r]) << "no list of 8k + " << r << " pairs";
}

TEST_P(KernelVsReference, RangesStartingAtBatchBoundariesComposeBitwise) {
  // The driver splits the list into chunks whose begins are multiples of the width; here
  // uneven chunks (multiples of W) run in reverse order must give the whole-list result
  // bitwise, and a chunk must leave every pair outside it untouched.
  const KernelScene& s = kernel_scene();
  const std::size_t w = isa_width(GetParam().isa);
  const std::size_t n = s.list.size();
  for (bool update : {true, false}) {
    const KernelRun whole = run_kernel(GetParam(), update, false, s, s.list);
    std::vector<std::size_t> cuts{0};
    for (std::size_t k = 1; cuts.back() + 37 * w * k < n; ++k) cuts.push_back(cuts.back() + 37 * w * k);
    cuts.push_back(n);
    KernelRun pieces{s.list, {}, {}, {}};
    const PairView pairs = pieces.list.view();
    const ContactKernelFn fn = select_contact_kernel(GetParam().isa, update, Recording::none);
    for (std::size_t k = cuts.size() - 1; k > 0; --k)
      fn(s.view(GetParam().rows), pairs, cuts[k - 1], cuts[k], s.shifts, s.law, kDt, nullptr);
    for (int q = 0; q < 5; ++q)
      EXPECT_TRUE(bitwise_equal(quantity(pieces.list, q), quantity(whole.list, q), n))
          << kQuantity[q];

    // One inner chunk alone: pairs before and after it keep their input values.
    const std::size_t begin = cuts[1], end = cuts[2];
    ASSERT_EQ(begin % w, 0u);
    ASSERT_EQ(end % w, 0u);
    const KernelRun one = run_kernel(GetParam(), update, false, s, s.list, begin, end);
    for (int q = 0; q < 5; ++q) {
      const double* got = quantity(one.list, q);
      const double* in = quantity(s.list, q);
      const double* full = quantity(whole.list, q);
      EXPECT_TRUE(bitwise_equal(got, in, begin)) << kQuantity[q] << " before the range";
      EXPECT_TRUE(bitwise_equal(got + begin, full + begin, end - begin)) << kQuantity[q];
      EXPECT_TRUE(bitwise_equal(got + end, in + end, n - end)) << kQuantity[q] << " after";
    }
  }
}

TEST_P(KernelVsReference, RangeEndingInsideABatchWritesNothingPastItsEnd) {
  // A range may end anywhere: its last, partial batch stores only the lanes before `end`
  // (kernels/contact/contact_kernel_simd.hpp, store_lanes), so the pairs of the next range keep
  // their histories. (Before 68aaf0e the stores were full width and zeroed the histories
  // of the pairs [end, roundup(end, W)).) Inside the range the results are those of the
  // whole-list call, bitwise.
  const KernelScene& s = kernel_scene();
  const std::size_t w = isa_width(GetParam().isa);
  const std::size_t n = s.list.size();
  for (bool update : {true, false})
    for (bool record : {true, false}) {
      const KernelRun whole = run_kernel(GetParam(), update, false, s, s.list);
      for (std::size_t tail = 1; tail < w; ++tail) {
        const std::size_t begin = 4 * w, end = 6 * w + tail;
        const KernelRun one = run_kernel(GetParam(), update, record, s, s.list, begin, end);
        for (int q = 0; q < 5; ++q) {
          const double* got = quantity(one.list, q);
          EXPECT_TRUE(bitwise_equal(got, quantity(s.list, q), begin)) << kQuantity[q];
          EXPECT_TRUE(bitwise_equal(got + begin, quantity(whole.list, q) + begin, end - begin))
              << kQuantity[q] << " inside [" << begin << ", " << end << ")";
          EXPECT_TRUE(bitwise_equal(got + end, quantity(s.list, q) + end, n - end))
              << kQuantity[q] << " after a range ending inside a batch, end " << end;
        }
        for (const ContactSample& c : one.samples.contacts()) {
          EXPECT_GE(c.pair, begin);
          EXPECT_LT(c.pair, end);
        }
        for (const SeparationSample& c : one.samples.separations()) {
          EXPECT_GE(c.pair, begin);
          EXPECT_LT(c.pair, end);
        }
      }
    }
}

TEST_P(KernelVsReference, EmptyListAndEmptyRangesTouchNothing) {
  const KernelScene& s = kernel_scene();
  VerletList empty;
  empty.resize(0);
  for (bool update : {true, false})
    for (bool record : {true, false}) {
      KernelRun out = run_kernel(GetParam(), update, record, s, empty);
      EXPECT_EQ(out.list.size(), 0u);
      EXPECT_TRUE(out.samples.contacts().empty());
      EXPECT_TRUE(out.samples.separations().empty());
      // An empty range inside a full list.
      const std::size_t at = 8 * isa_width(GetParam().isa);
      out = run_kernel(GetParam(), update, record, s, s.list, at, at);
      for (int q = 0; q < 5; ++q)
        EXPECT_TRUE(bitwise_equal(quantity(out.list, q), quantity(s.list, q), s.list.size()));
      EXPECT_TRUE(out.samples.contacts().empty());
    }
}

TEST_P(KernelVsReference, SinglePairLists) {
  // A sticking contact, a sliding contact and a non-touching pair with history, each the
  // only pair of its list (one live lane, W - 1 masked).
  const KernelScene& s = kernel_scene();
  const KernelRun probe = run_kernel(KernelIsa::reference, true, true, s, s.list);
  std::size_t sticking = SIZE_MAX, sliding = SIZE_MAX, apart = SIZE_MAX;
  for (const ContactSample& c : probe.samples.contacts()) {
    if (c.sliding && sliding == SIZE_MAX && distance_from_cap(c, s.law) > 1e-6) sliding = c.pair;
    if (!c.sliding && sticking == SIZE_MAX && distance_from_cap(c, s.law) > 1e-6) sticking = c.pair;
  }
  for (std::size_t c = 0; c < s.list.size() && apart == SIZE_MAX; ++c)
    if (!s.touching[c]) apart = c;
  ASSERT_NE(sticking, SIZE_MAX);
  ASSERT_NE(sliding, SIZE_MAX);
  ASSERT_NE(apart, SIZE_MAX);
  for (std::size_t c : {sticking, sliding, apart}) {
    const KernelScene pair = subscene({static_cast<std::size_t>(s.list.i[c]),
                                       static_cast<std::size_t>(s.list.j[c])});
    ASSERT_EQ(pair.list.size(), 1u);
    ASSERT_EQ(pair.touching[0], s.touching[c]);
    const VerletList& in = pair.list;
    for (bool update : {true, false}) {
      const KernelRun ref = run_kernel(KernelIsa::reference, update, true, pair, in);
      const KernelRun simd = run_kernel(GetParam(), update, true, pair, in);
      compare_in_ulps(simd.list, ref.list, scene_scales(update), {},
                     "single pair " + std::to_string(c));
      ASSERT_EQ(simd.samples.contacts().size(), ref.samples.contacts().size());
      ASSERT_EQ(simd.samples.separations().size(), ref.samples.separations().size());
      if (!ref.samples.contacts().empty()) {
        EXPECT_EQ(simd.samples.contacts()[0].sliding, ref.samples.contacts()[0].sliding);
      }
      for (std::size_t pad = 1; pad < in.force_x.size(); ++pad)
        EXPECT_EQ(simd.list.force_x[pad], 0.0);
    }
  }
}

/// Record mode computes the same records bitwise as the plain kernel, and its samples agree
/// with the records.
void check_record_mode(KernelVariant variant) {
  const KernelIsa isa = variant.isa;
  const KernelScene& s = kernel_scene();
  for (bool update : {true, false}) {
    const KernelRun plain = run_kernel(variant, update, false, s, s.list);
    const KernelRun rec = run_kernel(variant, update, true, s, s.list);
    const std::size_t n = s.list.size();
    for (int q = 0; q < 5; ++q)
      EXPECT_TRUE(bitwise_equal(quantity(rec.list, q), quantity(plain.list, q), n))
          << isa_name(isa) << " " << kQuantity[q];
    ASSERT_EQ(rec.samples.contacts().size(), s.touching_count());
    std::size_t previous = 0;
    for (std::size_t k = 0; k < rec.samples.contacts().size(); ++k) {
      const ContactSample& c = rec.samples.contacts()[k];
      if (k > 0) {
        EXPECT_GT(c.pair, previous);
      }
      previous = c.pair;
      ASSERT_TRUE(s.touching[c.pair]);
      EXPECT_EQ(c.i, s.list.i[c.pair]);
      EXPECT_EQ(c.j, s.list.j[c.pair]);
      EXPECT_EQ(c.shift, s.list.shift[c.pair]);
      // force = normal + tangential: exact in the reference, one FMA rounding in the
      // vector kernels (fx = fma(dx, ccel, ft) against round(dx ccel) + ft).
      const double fx = rec.list.force_x[c.pair], fy = rec.list.force_y[c.pair];
      const double tol_x = 2.0 * DBL_EPSILON * (std::fabs(c.fnx) + std::fabs(c.ftx));
      const double tol_y = 2.0 * DBL_EPSILON * (std::fabs(c.fny) + std::fabs(c.fty));
      if (isa == KernelIsa::reference) {
        EXPECT_EQ(c.fnx + c.ftx, fx);
        EXPECT_EQ(c.fny + c.fty, fy);
      } else {
        EXPECT_LE(std::fabs(c.fnx + c.ftx - fx), tol_x) << c.pair;
        EXPECT_LE(std::fabs(c.fny + c.fty - fy), tol_y) << c.pair;
      }
      const double tu = rec.list.torque_unit[c.pair];
      EXPECT_EQ(c.torque_i, -s.particles.radius[c.i] * tu);
      EXPECT_EQ(c.torque_j, -s.particles.radius[c.j] * tu);
      EXPECT_EQ(c.xi_x, rec.list.history_x[c.pair]);
      EXPECT_EQ(c.xi_y, rec.list.history_y[c.pair]);
      EXPECT_EQ(c.xi_old_x, s.list.history_x[c.pair]);
      EXPECT_EQ(c.xi_old_y, s.list.history_y[c.pair]);
    }
    // Every non-touching pair carried a history: each is reported as a separation.
    ASSERT_EQ(rec.samples.separations().size(), n - s.touching_count());
    for (const SeparationSample& sep : rec.samples.separations()) {
      EXPECT_FALSE(s.touching[sep.pair]);
      EXPECT_EQ(sep.xi_x, s.list.history_x[sep.pair]);
      EXPECT_EQ(sep.xi_y, s.list.history_y[sep.pair]);
    }
  }
}

TEST_P(KernelVsReference, KinematicRowsAndGathersGiveBitwiseTheSameRecords) {
  // The loads differ, the arithmetic does not: the results must be identical bit for bit.
  const KernelScene& s = kernel_scene();
  const KernelIsa isa = GetParam().isa;
  for (bool update : {true, false}) {
    const KernelRun gathered = run_kernel(KernelVariant(isa, false), update, false, s, s.list);
    const KernelRun rows = run_kernel(KernelVariant(isa, true), update, false, s, s.list);
    for (int q = 0; q < 5; ++q)
      EXPECT_TRUE(bitwise_equal(quantity(rows.list, q), quantity(gathered.list, q), s.list.size()))
          << isa_name(isa) << " " << kQuantity[q];
  }
}

TEST_P(KernelVsReference, RecordModeGivesTheSameRecordsBitwiseAndMatchingSamples) {
  check_record_mode(GetParam());
}

TEST(ReferenceKernel, RecordModeGivesTheSameRecordsBitwiseAndMatchingSamples) {
  check_record_mode(KernelIsa::reference);
}

/// Observation mode (kernels/recording/contact_observables.hpp) computes the same records bitwise as
/// the plain kernel; its sums are those of the samples to round-off and its power records
/// are the touching pairs in order, with the samples' values.
void check_observation_mode(KernelVariant variant) {
  const KernelIsa isa = variant.isa;
  const KernelScene& s = kernel_scene();
  const std::size_t n = s.list.size();
  for (bool update : {true, false}) {
    const KernelRun plain = run_kernel(variant, update, Recording::none, s, s.list, 0, n);
    const KernelRun rec = run_kernel(variant, update, Recording::samples, s, s.list, 0, n);
    const KernelRun obs = run_kernel(variant, update, Recording::observations, s, s.list, 0, n);
    for (int q = 0; q < 5; ++q)
      EXPECT_TRUE(bitwise_equal(quantity(obs.list, q), quantity(plain.list, q), n))
          << isa_name(isa) << " " << kQuantity[q];
    // The samples' contributions, one at a time in pair order.
    ContactSums expected;
    PowerRecords expected_records;
    expected_records.reserve_more(n);
    for (const ContactSample& c : rec.samples.contacts())
      observe_contact(c, s.shifts.vx[c.shift], expected, expected_records);
    for (const SeparationSample& sep : rec.samples.separations()) observe_separation(sep, expected);
    EXPECT_EQ(obs.sums.contacts, static_cast<std::int64_t>(s.touching_count()));
    EXPECT_EQ(obs.sums.contacts, expected.contacts);
    ASSERT_GT(expected.discarded, 0.0);
    ASSERT_NE(expected.injected, 0.0);
    // Scale of each sum: the sum of its terms' magnitudes, bounded here by the largest
    // term times the number of terms.
    const double terms = static_cast<double>(n);
    auto near = [&](double got, double want, double scale, const char* what) {
      EXPECT_NEAR(got, want, 64.0 * DBL_EPSILON * terms * scale) << isa_name(isa) << " " << what;
      EXPECT_NE(want, 0.0) << what;
    };
    double f_scale = 0, r_scale = 0, en_scale = 0, et_scale = 0;
    for (const ContactSample& c : rec.samples.contacts()) {
      f_scale = std::max({f_scale, std::fabs(c.fnx), std::fabs(c.fny), std::fabs(c.ftx),
                          std::fabs(c.fty)});
      r_scale = std::max(r_scale, c.r);
      en_scale = std::max(en_scale, 0.5 * c.kn * c.overlap * c.overlap);
      et_scale = std::max({et_scale, 0.5 * c.kt * (c.xi_x * c.xi_x + c.xi_y * c.xi_y),
                           0.5 * c.kt * (c.xi_old_x * c.xi_old_x + c.xi_old_y * c.xi_old_y)});
    }
    const double stress = f_scale * r_scale;
    near(obs.sums.sn_xx, expected.sn_xx, stress, "sn_xx");
    near(obs.sums.sn_xy, expected.sn_xy, stress, "sn_xy");
    near(obs.sums.sn_yx, expected.sn_yx, stress, "sn_yx");
    near(obs.sums.sn_yy, expected.sn_yy, stress, "sn_yy");
    near(obs.sums.st_xx, expected.st_xx, stress, "st_xx");
    near(obs.sums.st_xy, expected.st_xy, stress, "st_xy");
    near(obs.sums.st_yx, expected.st_yx, stress, "st_yx");
    near(obs.sums.st_yy, expected.st_yy, stress, "st_yy");
    near(obs.sums.injected, expected.injected, f_scale * s.shifts.vx[kShiftCount - 1], "injected");
    near(obs.sums.elastic_normal, expected.elastic_normal, en_scale, "elastic_normal");
    near(obs.sums.elastic_tangential, expected.elastic_tangential, et_scale, "elastic_tangential");
    near(obs.sums.spring_change, expected.spring_change, et_scale, "spring_change");
    near(obs.sums.discarded, expected.discarded, et_scale, "discarded");

    ASSERT_EQ(obs.records.size, expected_records.size);
    for (std::size_t k = 0; k < obs.records.size; ++k) {
      ASSERT_EQ(obs.records.pair[k], expected_records.pair[k]) << k;
      const PowerRecords& a = obs.records;
      const PowerRecords& b = expected_records;
      // Values of one contact: a few roundings apart (1/sqrt, fused multiply-adds).
      const double tol = 8.0 * DBL_EPSILON;
      EXPECT_NEAR(a.nx[k], b.nx[k], tol) << k;
      EXPECT_NEAR(a.ny[k], b.ny[k], tol) << k;
      EXPECT_NEAR(a.ftx[k], b.ftx[k], tol * f_scale) << k;
      EXPECT_NEAR(a.fty[k], b.fty[k], tol * f_scale) << k;
      EXPECT_NEAR(a.normal_damping[k], b.normal_damping[k],
                  tol * (std::fabs(b.normal_damping[k]) + 1e-300)) << k;
      EXPECT_NEAR(a.damp_tx[k], b.damp_tx[k], tol * (std::fabs(b.damp_tx[k]) + 1e-300)) << k;
      EXPECT_NEAR(a.damp_ty[k], b.damp_ty[k], tol * (std::fabs(b.damp_ty[k]) + 1e-300)) << k;
    }

    // Observing a list in pieces appends the pieces' records in order and adds their sums.
    const std::size_t w = isa_width(isa), cut = (n / 3) / w * w;
    KernelRun pieces{s.list, {}, {}, {}};
    pieces.records.reserve_more(n);
    KernelRecording destination{nullptr, ObservationTarget{&pieces.sums, &pieces.records}};
    const ContactKernelFn fn = select_contact_kernel(isa, update, Recording::observations);
    fn(s.view(variant.rows), pieces.list.view(), 0, cut, s.shifts, s.law, kDt, &destination);
    fn(s.view(variant.rows), pieces.list.view(), cut, n, s.shifts, s.law, kDt, &destination);
    EXPECT_EQ(pieces.sums.contacts, obs.sums.contacts);
    ASSERT_EQ(pieces.records.size, obs.records.size);
    EXPECT_EQ(std::memcmp(pieces.records.pair.data(), obs.records.pair.data(),
                          obs.records.size * sizeof(std::int64_t)),
              0);
    EXPECT_TRUE(bitwise_equal(pieces.records.ftx.data(), obs.records.ftx.data(), obs.records.size));
    near(pieces.sums.sn_xy, obs.sums.sn_xy, stress, "pieces sn_xy");
  }
}

TEST_P(KernelVsReference, ObservationModeGivesTheSameRecordsAndTheSamplesSums) {
  check_observation_mode(GetParam());
}

TEST(ReferenceKernel, ObservationModeGivesTheSameRecordsAndTheSamplesSums) {
  check_observation_mode(KernelIsa::reference);
}

// ---------------------------------------------------------------------------------------
// Trajectories.

Simulation make_simulation(const test::Scene& s, KernelIsa isa) {
  EngineSettings settings;
  settings.law = sliding_law();
  settings.kernel = isa;
  return Simulation(s.particles, sheared_box(s), settings);
}

/// copies_x by copies_y periodic copies of a scene (velocities included), ids renumbered.
test::Scene tiled(const test::Scene& base, int copies_x, int copies_y) {
  test::Scene out;
  const std::size_t n0 = base.particles.size();
  out.particles.resize(n0 * static_cast<std::size_t>(copies_x * copies_y));
  out.lx = base.lx * copies_x;
  out.ly = base.ly * copies_y;
  const Particles& b = base.particles;
  Particles& p = out.particles;
  std::size_t k = 0;
  for (int cy = 0; cy < copies_y; ++cy)
    for (int cx = 0; cx < copies_x; ++cx)
      for (std::size_t a = 0; a < n0; ++a, ++k) {
        p.id[k] = static_cast<std::int64_t>(k + 1);
        p.type[k] = b.type[a];
        p.radius[k] = b.radius[a];
        p.mass[k] = b.mass[a];
        p.x[k] = b.x[a] + cx * base.lx;
        p.y[k] = b.y[a] + cy * base.ly;
        p.vx[k] = b.vx[a];
        p.vy[k] = b.vy[a];
        p.omega[k] = b.omega[a];
      }
  return out;
}

class TrajectoryVsReference : public ::testing::TestWithParam<KernelIsa> {};

TEST_P(TrajectoryVsReference, ForcesFollowTheReferenceFor500Steps) {
  // The two runs start from the same state; the kernels' ulp-level differences grow through
  // the chaotic dynamics. Deviation: max over particles of |F - F_ref| per component over
  // the RMS of |F_ref| (and of the torque), every 50 steps. Measured on this scene (printed
  // below): with the kernels of 68aaf0e 3e-13 after 50 steps growing to 3e-12..6e-12 at
  // step 500 for every ISA; with those of 996b33f the same growth plus one transient of
  // 1.3e-10 at step 400. So 1e-9 leaves a factor ~8 over the worst value seen; the growth
  // is the chaos of the dynamics, not a kernel error (that shows at step 1 already).
  constexpr double kRelative = 1e-9;
  const test::Scene& s = dense_scene();
  Simulation ref = make_simulation(s, KernelIsa::reference);
  Simulation vec = make_simulation(s, GetParam());
  double worst = 0.0;
  std::printf("%s vs reference, max |dF| / RMS |F|:", isa_name(GetParam()));
  for (int block = 0; block < 10; ++block) {
    ref.run(50);
    vec.run(50);
    const Particles &a = vec.particles(), &b = ref.particles();
    const std::size_t n = b.size();
    double f2 = 0.0, t2 = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      f2 += b.fx[k] * b.fx[k] + b.fy[k] * b.fy[k];
      t2 += b.torque[k] * b.torque[k];
    }
    const double fscale = std::sqrt(f2 / n), tscale = std::sqrt(t2 / n);
    double dev = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      ASSERT_EQ(a.id[k], b.id[k]);
      dev = std::max(dev, std::fabs(a.fx[k] - b.fx[k]) / fscale);
      dev = std::max(dev, std::fabs(a.fy[k] - b.fy[k]) / fscale);
      dev = std::max(dev, std::fabs(a.torque[k] - b.torque[k]) / tscale);
    }
    std::printf(" %d:%.1e", (block + 1) * 50, dev);
    worst = std::max(worst, dev);
    EXPECT_LE(dev, kRelative) << "after " << (block + 1) * 50 << " steps";
  }
  std::printf("\n");
  RecordProperty("max_relative_force_deviation", std::to_string(worst));
}

TEST_P(TrajectoryVsReference, OneAndTwoThreadsAreBitwiseIdentical) {
  // The dense scene tiled 2 x 2 (1920 disks, ~4700 pairs: five 1024-pair kernel chunks and
  // two 1024-particle reduction chunks) so that two threads really split the work.
  static const test::Scene big = tiled(dense_scene(), 2, 2);
  const int saved = omp_get_max_threads();
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    Simulation sim = make_simulation(big, GetParam());
    sim.run(500);
    omp_set_num_threads(saved);
    return sim;
  };
  const Simulation one = run(1);
  const Simulation two = run(2);
  ASSERT_GT(one.verlet_list().size(), 4096u);
  ASSERT_GT(one.particles().size(), 1024u);
  const Particles &a = one.particles(), &b = two.particles();
  const std::size_t n = a.size();
  for (const auto member : {&Particles::x, &Particles::y, &Particles::vx, &Particles::vy,
                            &Particles::omega, &Particles::fx, &Particles::fy, &Particles::torque})
    EXPECT_TRUE(bitwise_equal((a.*member).data(), (b.*member).data(), n));
  const VerletList &la = one.verlet_list(), &lb = two.verlet_list();
  ASSERT_EQ(la.size(), lb.size());
  EXPECT_TRUE(bitwise_equal(la.history_x.data(), lb.history_x.data(), la.size()));
  EXPECT_TRUE(bitwise_equal(la.history_y.data(), lb.history_y.data(), la.size()));
}

}  // namespace

// Readable parameter in test listings (ctest names): found by argument-dependent lookup.
[[maybe_unused]] static void PrintTo(KernelIsa isa, std::ostream* os) { *os << isa_name(isa); }

namespace {

std::string isa_test_name(const ::testing::TestParamInfo<KernelIsa>& info) {
  return isa_name(info.param);
}

std::string variant_test_name(const ::testing::TestParamInfo<KernelVariant>& info) {
  return std::string(isa_name(info.param.isa)) + (info.param.rows ? "_rows" : "_gather");
}

INSTANTIATE_TEST_SUITE_P(Isa, KernelVsReference, ::testing::ValuesIn(available_vector_variants()),
                         variant_test_name);
INSTANTIATE_TEST_SUITE_P(Isa, TrajectoryVsReference,
                         ::testing::ValuesIn(available_vector_isas()), isa_test_name);

}  // namespace
}  // namespace dstmd
