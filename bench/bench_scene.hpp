// Benchmark scenes: paper-parameter packings at phi = 0.81, cached per N. Packings larger
// than 16384 disks are periodic tilings of the 16384 packing (same phi, same local
// structure), which keeps setup time reasonable.
#pragma once

#include <cstddef>
#include <map>

#include <dstmd/app/packing.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd::bench {

inline ContactLaw paper_law() { return ContactLaw{1.0, 0.5, 1.0, 1.0, 1.0, true, true}; }

inline Packing tile(const Packing& base, int copies_x, int copies_y) {
  Packing out;
  const std::size_t n0 = base.particles.size();
  out.particles.resize(n0 * copies_x * copies_y);
  out.lx = base.lx * copies_x;
  out.ly = base.ly * copies_y;
  std::size_t k = 0;
  for (int cy = 0; cy < copies_y; ++cy)
    for (int cx = 0; cx < copies_x; ++cx)
      for (std::size_t a = 0; a < n0; ++a, ++k) {
        const Particles& b = base.particles;
        out.particles.id[k] = static_cast<std::int64_t>(k + 1);
        out.particles.type[k] = b.type[a];
        out.particles.radius[k] = b.radius[a];
        out.particles.mass[k] = b.mass[a];
        out.particles.x[k] = b.x[a] + cx * base.lx;
        out.particles.y[k] = b.y[a] + cy * base.ly;
      }
  return out;
}

/// Packing of n disks at phi = 0.81 (n = 1024 or n = 16384 * 4^k).
inline const Packing& packing(std::size_t n) {
  static std::map<std::size_t, Packing> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  PackingSpec spec;
  spec.phi = 0.81;
  spec.seed = 2024;
  if (n <= 16384) {
    spec.n = static_cast<std::int64_t>(n);
    return cache.emplace(n, prepare_packing(spec, paper_law(), 0.05, InertiaShape::disc))
        .first->second;
  }
  int copies = 1;
  while (16384u * copies * copies < n) copies *= 2;
  return cache.emplace(n, tile(packing(16384), copies, copies)).first->second;
}

/// A sheared simulation of the packing, velocities set to the affine profile, with the
/// engine's default inner skin (near_list.hpp) unless given.
inline Simulation sheared(std::size_t n, double rate,
                          double near_skin = NeighbourSettings{}.near_skin) {
  Packing p = packing(n);
  for (std::size_t a = 0; a < p.particles.size(); ++a) p.particles.vx[a] = rate * p.particles.y[a];
  EngineSettings s;
  s.law = paper_law();
  s.neighbours.skin = 0.2;
  s.neighbours.sort_every = 20;
  s.neighbours.near_skin = near_skin;
  return Simulation(p.particles, LeesEdwardsBox(p.lx, p.ly, rate, 0.05), s);
}

}  // namespace dstmd::bench
