// Helpers shared by the tests: paths and small scene builders.
#pragma once

#include <omp.h>

#include <cmath>
#include <cstdint>
#include <string>

#include <dstmd/core/particles.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd::test {

/// The repository root (for profiles/ and tests/data/).
std::string source_dir();
/// ../shared/reference/... relative to the repository (as laid out for sessions and CI).
std::string shared_reference_dir();
/// A fresh empty temporary directory, unique per call.
std::string make_temp_dir(const std::string& tag);

/// The enclosing scope runs on `threads` OpenMP threads; the previous count is restored.
class ThreadCount {
 public:
  explicit ThreadCount(int threads) : saved_(omp_get_max_threads()) {
    omp_set_num_threads(threads);
  }
  ~ThreadCount() { omp_set_num_threads(saved_); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int saved_;
};

/// splitmix64: a tiny, fully specified generator (same numbers on every platform; the
/// <random> distributions are implementation-defined).
struct SplitMix {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double symmetric() { return 2.0 * uniform() - 1.0; }                       // [-1, 1)
  /// A standard normal deviate (Box-Muller from two uniforms).
  double gaussian() {
    const double u = std::fmax(uniform(), 1e-300), v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * v);
  }
};

/// n particles with ids 1..n, radius r, mass pi r^2, at rest at the given positions.
Particles make_particles(std::size_t n, double r);

/// A dense bidisperse scene for dynamics tests: nx * ny disks (radii 0.5 / 0.7, random
/// types, mass = area) on a square lattice of the given spacing (1.15 gives contacts with
/// small overlaps), jittered by +-jitter, with random velocities of size v and spins w.
/// Box is nx*spacing by ny*spacing. Deterministic in seed (own generator, no <random>
/// distributions).
struct Scene {
  Particles particles;
  double lx, ly;
};
Scene lattice_scene(int nx, int ny, double spacing, double jitter, double v, double w,
                    std::uint64_t seed);
/// lattice_scene relaxed with viscous drag (LAMMPS fix viscous 0.5) for `steps` steps at
/// rest, then given fresh random velocities v and spins w: a dense contact network with
/// small overlaps.
Scene relaxed_scene(int nx, int ny, double spacing, double v, double w, std::uint64_t seed,
                    int steps = 3000);
/// Uniform random disks (overlaps allowed) for geometry-only tests.
Scene random_scene(std::size_t n, double lx, double ly, std::uint64_t seed);

/// A relaxed 40 x 40 dense scene (~3700 pairs, several particle chunks, so two threads
/// split the work) sheared at `rate` with random velocities and spins of size v, the paper's
/// contact law with mu 0.5, skin 0.2, re-sorting every 3rd build; `near_skin` 0: the kernels
/// always run on the whole Verlet list; `min_lifetime` 0: prune however short the near
/// lists live (NearList::paused).
Simulation sheared_dense_scene(double near_skin, std::int64_t min_lifetime = 0,
                               double rate = 2e-3, double v = 2e-3);

/// The whole file as bytes ("" if it cannot be read).
std::string read_file(const std::string& path);

/// The first n values of a and b are the same bits.
bool same_bits(const aligned_vector<double>& a, const aligned_vector<double>& b, std::size_t n);
/// Positions, velocities, spins, forces and torques bit for bit (a gtest failure per array).
void expect_same_dynamics(const Particles& p, const Particles& q);
/// The pairs, shifts, histories and force records of two lists bit for bit.
void expect_same_list(const VerletList& l, const VerletList& m);

/// Reverse the storage order of the list's pairs (every per-pair array, the incident
/// entries follow; owner_start is left stale): the same list, no longer grouped by owner.
void reverse_pair_order(VerletList& list);

}  // namespace dstmd::test
