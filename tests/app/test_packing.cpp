// Packing preparation: determinism, exact target density, composition, overlaps.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/app/packing.hpp>

namespace dstmd {
namespace {

/// A shorter protocol than prep.in's for the tests that do not look at the relaxation.
PackingProtocol quick_protocol() {
  PackingProtocol p;
  p.compression_steps = 3000;
  p.relax_damped_steps = 1000;
  return p;
}

PackingSpec spec(std::int64_t n, double phi, std::uint64_t seed = 1) {
  PackingSpec s;
  s.n = n;
  s.phi = phi;
  s.seed = seed;
  return s;
}

template <class V>
bool same_bits(const V& a, const V& b, std::size_t n) {
  return std::memcmp(a.data(), b.data(), n * sizeof(typename V::value_type)) == 0;
}

bool identical(const Packing& a, const Packing& b) {
  const Particles &p = a.particles, &q = b.particles;
  if (p.size() != q.size()) return false;
  const std::size_t n = p.size();
  return std::memcmp(&a.lx, &b.lx, sizeof a.lx) == 0 &&
         std::memcmp(&a.ly, &b.ly, sizeof a.ly) == 0 && same_bits(p.id, q.id, n) &&
         same_bits(p.type, q.type, n) && same_bits(p.radius, q.radius, n) &&
         same_bits(p.mass, q.mass, n) && same_bits(p.x, q.x, n) && same_bits(p.y, q.y, n) &&
         same_bits(p.vx, q.vx, n) && same_bits(p.vy, q.vy, n) && same_bits(p.omega, q.omega, n);
}

double disk_area(const Particles& p) {
  double a = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) a += M_PI * p.radius[k] * p.radius[k];
  return a;
}

struct OverlapStats {
  double max = 0.0, mean = 0.0;
  std::size_t contacts = 0;
};

/// Brute force over all pairs and all periodic images within reach (unsheared box).
OverlapStats overlaps(const Packing& pk) {
  const Particles& p = pk.particles;
  OverlapStats s;
  double sum = 0.0;
  for (std::size_t a = 0; a < p.size(); ++a) {
    for (std::size_t b = a + 1; b < p.size(); ++b) {
      for (int kx = -1; kx <= 1; ++kx) {
        for (int ky = -1; ky <= 1; ++ky) {
          const double dx = p.x[a] - p.x[b] + kx * pk.lx, dy = p.y[a] - p.y[b] + ky * pk.ly;
          const double ov = p.radius[a] + p.radius[b] - std::sqrt(dx * dx + dy * dy);
          if (ov > 0.0) {
            s.max = std::max(s.max, ov);
            sum += ov;
            ++s.contacts;
          }
        }
      }
    }
  }
  s.mean = s.contacts ? sum / static_cast<double>(s.contacts) : 0.0;
  return s;
}

TEST(Packing, SameSeedGivesBitwiseIdenticalPacking) {
  const ContactLaw law;
  const Packing a =
      prepare_packing(spec(300, 0.81, 42), law, 0.05, InertiaShape::disc, quick_protocol());
  const Packing b =
      prepare_packing(spec(300, 0.81, 42), law, 0.05, InertiaShape::disc, quick_protocol());
  EXPECT_TRUE(identical(a, b));
}

TEST(Packing, DifferentSeedGivesDifferentPacking) {
  const ContactLaw law;
  const Packing a =
      prepare_packing(spec(300, 0.81, 1), law, 0.05, InertiaShape::disc, quick_protocol());
  const Packing b =
      prepare_packing(spec(300, 0.81, 2), law, 0.05, InertiaShape::disc, quick_protocol());
  ASSERT_EQ(a.particles.size(), b.particles.size());
  EXPECT_FALSE(identical(a, b));
  std::size_t moved = 0;
  for (std::size_t k = 0; k < a.particles.size(); ++k)
    moved += a.particles.x[k] != b.particles.x[k];
  EXPECT_GT(moved, a.particles.size() / 2);
}

TEST(Packing, IndependentOfThreadCount) {
  // N = 600 gives more than one 1024-pair chunk in the parallel contact loop.
  const ContactLaw law;
  PackingProtocol protocol;
  protocol.compression_steps = 1000;
  protocol.relax_damped_steps = 200;
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const Packing a = prepare_packing(spec(600, 0.8, 5), law, 0.05, InertiaShape::disc, protocol);
  omp_set_num_threads(2);
  const Packing b = prepare_packing(spec(600, 0.8, 5), law, 0.05, InertiaShape::disc, protocol);
  omp_set_num_threads(before);
  EXPECT_TRUE(identical(a, b));
}

TEST(Packing, AchievedAreaFractionAndAspectEqualTarget) {
  const ContactLaw law;
  struct Case {
    std::int64_t n;
    double phi, aspect;
  };
  for (const Case c : {Case{200, 0.81, 1.0}, Case{150, 0.84, 2.0}, Case{120, 0.6, 0.5},
                       Case{100, 0.3, 1.0}, Case{64, 0.79, 1.3}}) {
    PackingSpec s = spec(c.n, c.phi);
    s.aspect = c.aspect;
    const Packing pk = prepare_packing(s, law, 0.05, InertiaShape::disc, quick_protocol());
    const double phi = disk_area(pk.particles) / (pk.lx * pk.ly);
    EXPECT_NEAR(phi, c.phi, 1e-12 * c.phi) << "n=" << c.n << " phi=" << c.phi;
    EXPECT_NEAR(pk.ly / pk.lx, c.aspect, 1e-12 * c.aspect);
  }
}

TEST(Packing, CompositionIdsMassesAndRestState) {
  PackingSpec s = spec(101, 0.8, 3);
  s.small_fraction = 0.3;  // round(30.3) = 30 small disks
  s.size_ratio = 1.4;
  s.small_radius = 0.5;
  const Packing pk = prepare_packing(s, ContactLaw{}, 0.05, InertiaShape::sphere, quick_protocol());
  const Particles& p = pk.particles;
  ASSERT_EQ(p.size(), 101u);
  std::size_t small = 0, large = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    EXPECT_EQ(p.id[k], static_cast<std::int64_t>(k + 1));
    if (p.type[k] == 1) {
      ++small;
      EXPECT_EQ(p.radius[k], 0.5);
    } else {
      EXPECT_EQ(p.type[k], 2);
      ++large;
      EXPECT_EQ(p.radius[k], 0.5 * 1.4);
    }
    EXPECT_EQ(p.mass[k], M_PI * p.radius[k] * p.radius[k]);
    EXPECT_EQ(p.vx[k], 0.0);
    EXPECT_EQ(p.vy[k], 0.0);
    EXPECT_EQ(p.omega[k], 0.0);
  }
  EXPECT_EQ(small, 30u);
  EXPECT_EQ(large, 71u);

  s.small_fraction = 0.5;
  s.n = 1024;
  const Packing half =
      prepare_packing(s, ContactLaw{}, 0.05, InertiaShape::disc, PackingProtocol{0.4, 0, 20, 0, 0});
  std::size_t half_small = 0;
  for (std::size_t k = 0; k < half.particles.size(); ++k) half_small += half.particles.type[k] == 1;
  EXPECT_EQ(half_small, 512u);
}

TEST(Packing, PositionsInsidePrimaryCell) {
  for (std::uint64_t seed : {1u, 7u, 99u}) {
    const Packing pk = prepare_packing(spec(400, 0.82, seed), ContactLaw{}, 0.05,
                                       InertiaShape::disc, quick_protocol());
    for (std::size_t k = 0; k < pk.particles.size(); ++k) {
      EXPECT_GE(pk.particles.x[k], 0.0);
      EXPECT_LT(pk.particles.x[k], pk.lx);
      EXPECT_GE(pk.particles.y[k], 0.0);
      EXPECT_LT(pk.particles.y[k], pk.ly);
      ASSERT_TRUE(std::isfinite(pk.particles.x[k]) && std::isfinite(pk.particles.y[k]));
    }
  }
}

// The paper's system size class, with prep.in's full protocol. LAMMPS's own packed.data
// (prep.in, N = 1024, phi = 0.81) has z = 3.51, mean overlap 0.025 and max overlap 0.086
// small diameters: a frictional packing quenched to 0.81 is well above jamming, so the
// overlaps are set by the density, not by the relaxation time.
TEST(Packing, PaperSizeAtPhi081IsRelaxedAndFast) {
  const auto t0 = std::chrono::steady_clock::now();
  const Packing pk = prepare_packing(spec(1024, 0.81, 777), ContactLaw{}, 0.05, InertiaShape::disc);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("prepare_packing_seconds_N1024", std::to_string(seconds));
  const OverlapStats s = overlaps(pk);
  const double small_diameter = 1.0;
  EXPECT_LT(s.max / small_diameter, 0.12);
  EXPECT_LT(s.mean / small_diameter, 0.035);
  const double z = 2.0 * static_cast<double>(s.contacts) / 1024.0;
  EXPECT_GT(z, 3.0);
  EXPECT_LT(z, 4.2);
  EXPECT_NEAR(disk_area(pk.particles) / (pk.lx * pk.ly), 0.81, 1e-12);
  EXPECT_LT(seconds, 60.0);
}

TEST(Packing, OptionalFreeRelaxationStage) {
  PackingProtocol protocol = quick_protocol();
  protocol.relax_free_steps = 500;
  const Packing a =
      prepare_packing(spec(200, 0.82, 8), ContactLaw{}, 0.05, InertiaShape::disc, protocol);
  const Packing b =
      prepare_packing(spec(200, 0.82, 8), ContactLaw{}, 0.05, InertiaShape::disc, protocol);
  EXPECT_TRUE(identical(a, b));
  EXPECT_NEAR(disk_area(a.particles) / (a.lx * a.ly), 0.82, 1e-12);
  EXPECT_LT(overlaps(a).max, 0.15);
  protocol.relax_free_steps = 0;
  const Packing c =
      prepare_packing(spec(200, 0.82, 8), ContactLaw{}, 0.05, InertiaShape::disc, protocol);
  EXPECT_FALSE(identical(a, c));
}

TEST(Packing, DiluteTargetStaysNearlyOverlapFree) {
  // Below the placement density there is no compression, only damped relaxation.
  const Packing pk =
      prepare_packing(spec(300, 0.3, 4), ContactLaw{}, 0.05, InertiaShape::disc, quick_protocol());
  EXPECT_LT(overlaps(pk).max, 0.02);
}

TEST(Packing, TinySystemsWork) {
  // Boxes so small that a pair touches through two images run frictionless (see packing.cpp).
  for (std::int64_t n : {2, 3, 5, 9, 16}) {
    for (double phi : {0.5, 0.81, 0.84}) {
      const Packing pk = prepare_packing(spec(n, phi, static_cast<std::uint64_t>(n)), ContactLaw{},
                                         0.05, InertiaShape::disc, quick_protocol());
      ASSERT_EQ(pk.particles.size(), static_cast<std::size_t>(n));
      EXPECT_NEAR(disk_area(pk.particles) / (pk.lx * pk.ly), phi, 1e-12);
      for (std::size_t k = 0; k < pk.particles.size(); ++k) {
        EXPECT_TRUE(pk.particles.x[k] >= 0.0 && pk.particles.x[k] < pk.lx);
        EXPECT_TRUE(pk.particles.y[k] >= 0.0 && pk.particles.y[k] < pk.ly);
      }
      EXPECT_LT(overlaps(pk).max, 0.2) << "n=" << n << " phi=" << phi;
    }
  }
}

TEST(Packing, RejectsInvalidSpecs) {
  const ContactLaw law;
  EXPECT_THROW(prepare_packing(spec(1, 0.8), law, 0.05, InertiaShape::disc), std::invalid_argument);
  EXPECT_THROW(prepare_packing(spec(100, 0.0), law, 0.05, InertiaShape::disc),
               std::invalid_argument);
  EXPECT_THROW(prepare_packing(spec(100, 0.95), law, 0.05, InertiaShape::disc),
               std::invalid_argument);
  EXPECT_THROW(prepare_packing(spec(100, 0.8), law, 0.0, InertiaShape::disc),
               std::invalid_argument);
  PackingSpec big = spec(2, 0.8);
  big.size_ratio = 4.0;  // box side ~3.1, neighbour cutoff 4.2
  EXPECT_THROW(prepare_packing(big, law, 0.05, InertiaShape::disc), std::invalid_argument);
  PackingSpec thin = spec(50, 0.8);
  thin.aspect = 0.01;
  EXPECT_THROW(prepare_packing(thin, law, 0.05, InertiaShape::disc), std::invalid_argument);
}

// prepare_packing returns positions through wrap_into_primary_cell. A particle a hair below
// y = 0 (y + Ly rounds to Ly) used to be put at y = 0 while keeping the image shift of the
// crossing: displaced by the offset s in x and by rate Ly in vx.
TEST(WrapIntoPrimaryCell, ParticleJustBelowTheBottomKeepsItsPositionAndVelocity) {
  Particles p;
  p.resize(1);
  p.id[0] = 1;
  p.radius[0] = 0.5;
  p.mass[0] = M_PI * 0.25;
  p.x[0] = 5.0;
  p.y[0] = -1e-16;
  p.vx[0] = 0.0;
  const LeesEdwardsBox box(38.335, 38.335, 1e-3, 0.05);
  const auto w = wrap_into_primary_cell(p, box, 10.0, 0);
  EXPECT_EQ(p.y[0], 0.0);
  EXPECT_NEAR(p.x[0], 5.0, 1e-14);
  EXPECT_NEAR(p.vx[0], 0.0, 1e-17);
  EXPECT_EQ(w.crossings, 0);
}

}  // namespace
}  // namespace dstmd
