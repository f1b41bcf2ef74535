#include <dstmd/app/packing.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd {

namespace {

/// A double uniform in [0, 1) from the top 53 bits of one raw 64-bit output: exact and the
/// same on every platform (std::uniform_real_distribution is implementation-defined).
double unit_interval(std::mt19937_64& engine) {
  return static_cast<double>(engine() >> 11) * 0x1.0p-53;
}

void validate(const PackingSpec& spec, double dt, const PackingProtocol& protocol) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("prepare_packing: " + what);
  };
  if (spec.n < 2) fail("n must be >= 2, got " + std::to_string(spec.n));
  if (spec.n >= std::int64_t{0x7FFFFFFF}) fail("n too large for 32-bit pair indices");
  if (!(spec.phi > 0.0 && spec.phi < 0.9)) fail("phi must lie in (0, 0.9)");
  if (!(spec.size_ratio >= 1.0)) fail("size_ratio must be >= 1");
  if (!(spec.small_fraction >= 0.0 && spec.small_fraction <= 1.0))
    fail("small_fraction must lie in [0, 1]");
  if (!(spec.small_radius > 0.0)) fail("small_radius must be > 0");
  if (!(spec.aspect > 0.0) || !std::isfinite(spec.aspect)) fail("aspect must be > 0");
  if (!(dt > 0.0)) fail("dt must be > 0");
  if (!(protocol.initial_phi > 0.0)) fail("initial_phi must be > 0");
  if (protocol.compression_steps < 0 || protocol.relax_damped_steps < 0 ||
      protocol.relax_free_steps < 0)
    fail("step counts must be >= 0");
  if (protocol.rescale_every < 1 || protocol.kinetic_energy_check_every < 1)
    fail("rescale_every and kinetic_energy_check_every must be >= 1");
}

/// Translational plus rotational kinetic energy per particle.
double kinetic_energy_per_particle(const Particles& p, InertiaShape inertia) {
  const double c = inertia_factor(inertia);
  double e = 0.0;
  for (std::size_t a = 0; a < p.size(); ++a) {
    const double m = p.mass[a], r = p.radius[a];
    e += 0.5 * m * (p.vx[a] * p.vx[a] + p.vy[a] * p.vy[a]) +
         0.5 * c * m * r * r * p.omega[a] * p.omega[a];
  }
  return e / static_cast<double>(p.size());
}

void require_finite(const Particles& p, const char* stage) {
  for (std::size_t a = 0; a < p.size(); ++a) {
    if (!(std::isfinite(p.x[a]) && std::isfinite(p.y[a]) && std::isfinite(p.vx[a]) &&
          std::isfinite(p.vy[a]) && std::isfinite(p.omega[a])))
      throw std::runtime_error(std::string("prepare_packing: non-finite state after ") + stage +
                               " (particle id " + std::to_string(p.id[a]) + ")");
  }
}

/// Run up to max_steps, stopping at a check once the kinetic energy per particle is below
/// the tolerance.
void relax(Simulation& sim, std::int64_t max_steps, const PackingProtocol& protocol,
           InertiaShape inertia) {
  std::int64_t done = 0;
  while (done < max_steps) {
    const std::int64_t chunk = std::min(protocol.kinetic_energy_check_every, max_steps - done);
    sim.run(chunk);
    done += chunk;
    if (kinetic_energy_per_particle(sim.particles(), inertia) < protocol.kinetic_energy_tolerance)
      break;
  }
}

}  // namespace

Packing prepare_packing(const PackingSpec& spec, const ContactLaw& law, double dt,
                        InertiaShape inertia) {
  return prepare_packing(spec, law, dt, inertia, PackingProtocol{});
}

Packing prepare_packing(const PackingSpec& spec, const ContactLaw& law, double dt,
                        InertiaShape inertia, const PackingProtocol& protocol) {
  validate(spec, dt, protocol);
  const std::size_t n = static_cast<std::size_t>(spec.n);
  const std::size_t n_small =
      static_cast<std::size_t>(std::llround(spec.small_fraction * static_cast<double>(spec.n)));
  const double r_small = spec.small_radius;
  const double r_large = spec.small_radius * spec.size_ratio;

  // Disks: ids 1..N, the small ones first (as prep.in creates type 1 before type 2).
  Particles p;
  p.resize(n);
  double disk_area = 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    const bool small = a < n_small;
    const double r = small ? r_small : r_large;
    p.id[a] = static_cast<std::int64_t>(a + 1);
    p.type[a] = small ? 1 : 2;
    p.radius[a] = r;
    p.mass[a] = M_PI * r * r;  // density 1 per unit area
    disk_area += p.mass[a];
  }

  // Target box: Lx Ly = A / phi with Ly = aspect Lx.
  const double lx_target = std::sqrt(disk_area / (spec.phi * spec.aspect));
  const double ly_target = spec.aspect * lx_target;
  // The neighbour search sees no self-images and only the y images ky = -1..1 (cell_grid.hpp,
  // brute_force_pairs): each box side must exceed the largest cutoff.
  const NeighbourSettings neighbours{0.2, false, 20};
  const double max_cutoff = 2.0 * std::max(r_small, r_large) + neighbours.skin;
  if (!(std::min(lx_target, ly_target) > max_cutoff))
    throw std::invalid_argument(
        "prepare_packing: target box " + std::to_string(lx_target) + " x " +
        std::to_string(ly_target) + " is not wider than the largest neighbour cutoff " +
        std::to_string(max_cutoff) + "; use more disks or an aspect closer to 1");

  // Random placement (overlaps allowed, as LAMMPS create_atoms random) at initial_phi, or
  // directly in the target box if that is already dilute enough.
  const double phi0 = std::min(protocol.initial_phi, spec.phi);
  const double lx0 = phi0 < spec.phi ? std::sqrt(disk_area / (phi0 * spec.aspect)) : lx_target;
  const double ly0 = phi0 < spec.phi ? spec.aspect * lx0 : ly_target;
  std::mt19937_64 engine(spec.seed);
  for (std::size_t a = 0; a < n; ++a) {
    p.x[a] = unit_interval(engine) * lx0;
    p.y[a] = unit_interval(engine) * ly0;
    if (p.x[a] >= lx0) p.x[a] = 0.0;  // u * L may round up to L
    if (p.y[a] >= ly0) p.y[a] = 0.0;
  }

  // In a box narrower than twice the largest contact distance a pair can touch through two
  // images at once; the history map keys contacts by the id pair only, so there the
  // preparation runs frictionless (no tangential history at all). Only tiny N reach this.
  ContactLaw prep_law = law;
  if (std::min(lx_target, ly_target) < 4.0 * std::max(r_small, r_large)) {
    prep_law.mu = 0.0;
    prep_law.tangential_damping = false;
  }

  EngineSettings settings;
  // The vector kernels round differently per instruction set (fused multiply-adds): only
  // the scalar reference kernel gives the same packing on every CPU.
  settings.kernel = KernelIsa::reference;
  settings.law = prep_law;
  settings.inertia = inertia;
  settings.neighbours = neighbours;
  settings.viscous_damping = protocol.viscous_damping;
  Simulation sim(std::move(p), LeesEdwardsBox(lx0, ly0, 0.0, dt), settings);

  // Compression: box lengths interpolated linearly in time (LAMMPS fix deform ... final),
  // applied as an affine rescaling every `rescale_every` steps; the last factor lands on
  // the target exactly.
  if (lx0 != lx_target && protocol.compression_steps > 0) {
    const std::int64_t rescalings = std::max<std::int64_t>(
        1, (protocol.compression_steps + protocol.rescale_every - 1) / protocol.rescale_every);
    for (std::int64_t k = 1; k <= rescalings; ++k) {
      sim.run(protocol.rescale_every);
      const double t = static_cast<double>(k) / static_cast<double>(rescalings);
      const double lx_k = k == rescalings ? lx_target : lx0 + (lx_target - lx0) * t;
      const double ly_k = k == rescalings ? ly_target : ly0 + (ly_target - ly0) * t;
      sim.rescale_box(lx_k / sim.box().lx(), ly_k / sim.box().ly());
    }
  } else if (lx0 != lx_target) {
    sim.rescale_box(lx_target / sim.box().lx(), ly_target / sim.box().ly());
  }
  require_finite(sim.particles(), "compression");

  relax(sim, protocol.relax_damped_steps, protocol, inertia);
  require_finite(sim.particles(), "damped relaxation");

  // Drag off (LAMMPS unfix viscous), tangential history kept; a fresh force setup follows.
  if (protocol.relax_free_steps > 0) {
    Simulation::Snapshot state = sim.snapshot();
    state.forces_valid = false;
    EngineSettings free_settings = settings;
    free_settings.viscous_damping = 0.0;
    Simulation free_sim(state.particles, sim.box(), free_settings, state.step);
    free_sim.restore(std::move(state));
    relax(free_sim, protocol.relax_free_steps, protocol, inertia);
    require_finite(free_sim.particles(), "free relaxation");
    sim = std::move(free_sim);
  }

  // Result: id order, wrapped into the primary cell, at rest.
  Packing out;
  out.lx = sim.box().lx();
  out.ly = sim.box().ly();
  Particles q = sim.particles();
  std::vector<std::uint32_t> by_id(q.size());
  std::iota(by_id.begin(), by_id.end(), 0u);
  std::sort(by_id.begin(), by_id.end(),
            [&](std::uint32_t a, std::uint32_t b) { return q.id[a] < q.id[b]; });
  q.permute(by_id);
  wrap_into_primary_cell(q, sim.box(), 0.0, sim.step_count());
  for (std::size_t a = 0; a < q.size(); ++a) {
    q.vx[a] = q.vy[a] = q.omega[a] = 0.0;
    q.fx[a] = q.fy[a] = q.torque[a] = 0.0;
  }
  out.particles = std::move(q);
  return out;
}

}  // namespace dstmd
