#include "simulation.hpp"

#include <stdexcept>
#include <utility>

#include "chunked_sum.hpp"

namespace dstmd {

Simulation::Simulation(Particles particles, LeesEdwardsBox box, EngineSettings settings,
                       std::int64_t start_step)
    : particles_(std::move(particles)),
      box_(box),
      settings_(settings),
      search_(settings.neighbours),
      step_(start_step) {
  if (!(settings_.dt > 0.0)) throw std::invalid_argument("time step must be positive");
  particles_.update_integration_factors(settings_.dt, settings_.inertia);
  update_kernel_ = select_contact_kernel(settings_.kernel, true, false);
  setup_kernel_ = select_contact_kernel(settings_.kernel, false, false);
}

void Simulation::setup() {
  search_.invalidate();
  displacement_valid_ = false;
  NoHook none;
  evaluate_forces<false, false>(none);
}

void Simulation::maybe_rebuild(std::int64_t geometry_step) {
  const bool rebuild = displacement_valid_
                           ? search_.needs_rebuild(displacement_, box_, geometry_step)
                           : search_.needs_rebuild(particles_, box_, geometry_step);
  displacement_valid_ = false;
  if (rebuild) {
    const NeighbourSearch::WrapResult w = search_.rebuild(particles_, box_, geometry_step, list_);
    crossings_ += w.crossings;
    rows_current_ = false;  // wrapped and possibly re-sorted
    wrap_energy_ += w.kinetic_energy_change;
  }
}

namespace {
// Particle chunks (chunked_sum.hpp holds the length, shared with the analyses).
constexpr std::int64_t kChunkParticles = static_cast<std::int64_t>(kParticleChunk);
std::size_t chunk_end(std::int64_t b, std::int64_t n) {
  return static_cast<std::size_t>(b + kChunkParticles < n ? b + kChunkParticles : n);
}
}  // namespace

void Simulation::kick_drift(bool close_previous_step) {
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const NeighbourSearch::BuildState& build = search_.build_state();
  const bool reference = build.built && build.x.size() == p.size();
  // The displacement is measured for the geometry of the coming force evaluation.
  const double gamma = reference ? search_.strain_since_build(box_, step_) : 0.0;
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  std::vector<DisplacementMaxima>& per_chunk = chunk_maxima_;
  kinematic_rows_.resize(kKinematicRow * padded_size(p.size()));
  per_chunk.assign(static_cast<std::size_t>(chunks), DisplacementMaxima{});
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    // Fused: the previous step's reduction and closing half kick of the same particles
    // (the same operations in the same order as reduce(true) followed by this loop).
    if (close_previous_step) reduce_chunk(k, true);
    dstmd::kick_drift(static_cast<std::size_t>(b), chunk_end(b, n), settings_.dt,
                      p.half_dt_over_mass.data(), p.half_dt_over_inertia.data(), p.fx.data(),
                      p.fy.data(), p.torque.data(), p.vx.data(), p.vy.data(), p.omega.data(),
                      p.x.data(), p.y.data(), reference ? build.x.data() : nullptr,
                      reference ? build.y.data() : nullptr, gamma,
                      per_chunk[static_cast<std::size_t>(k)]);
    // The kernel's copy of the new state, while the chunk is in cache.
    pack_kinematic_rows(static_cast<std::size_t>(b), chunk_end(b, n), p.x.data(), p.y.data(),
                        p.vx.data(), p.vy.data(), kinematic_rows_.data());
  }
  rows_current_ = true;
  displacement_ = DisplacementMaxima{};
  for (const auto& m : per_chunk) displacement_.merge(m);  // order-independent maxima
  displacement_valid_ = reference;
}

void Simulation::run(std::int64_t steps) {
  if (steps <= 0) return;
  if (!forces_valid_) setup();
  // Between steps the forces are only needed by the next step's first half kick, so the
  // reduction + closing kick of step k shares a pass with the opening kick + drift of
  // step k + 1; the last step closes normally and leaves the complete state.
  kick_drift(false);
  NoHook none;
  for (std::int64_t k = 0; k < steps; ++k) {
    if (k > 0) kick_drift(true);
    compute_pair_records<true>(none);
    forces_valid_ = false;  // records computed, not yet reduced
    ++step_;
  }
  reduce(true);
  rows_current_ = false;
  forces_valid_ = true;
}

void Simulation::refresh_kinematic_rows() {
  if (rows_current_) return;
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  kinematic_rows_.resize(kKinematicRow * padded_size(p.size()));
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    pack_kinematic_rows(static_cast<std::size_t>(b), chunk_end(b, n), p.x.data(), p.y.data(),
                        p.vx.data(), p.vy.data(), kinematic_rows_.data());
  }
}

void Simulation::reduce_chunk(std::int64_t k, bool kick_after) {
  Particles& p = particles_;
  const PairRecordView r{list_.force_x.data(), list_.force_y.data(), list_.torque_unit.data(),
                         list_.incident_start.data(), list_.incident.data()};
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const double drag = settings_.viscous_damping;
  const std::size_t b = static_cast<std::size_t>(k * kChunkParticles), e = chunk_end(k * kChunkParticles, n);
  reduce_pair_forces(r, p.radius.data(), p.fx.data(), p.fy.data(), p.torque.data(), b, e);
  if (drag != 0.0) {
    // LAMMPS fix viscous (post_force): f -= gamma v with the half-step velocity.
    for (std::size_t a = b; a < e; ++a) {
      p.fx[a] -= drag * p.vx[a];
      p.fy[a] -= drag * p.vy[a];
    }
  }
  if (kick_after)
    half_kick(b, e, p.half_dt_over_mass.data(), p.half_dt_over_inertia.data(), p.fx.data(),
              p.fy.data(), p.torque.data(), p.vx.data(), p.vy.data(), p.omega.data());
}

void Simulation::reduce(bool kick_after) {
  const std::int64_t n = static_cast<std::int64_t>(particles_.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) reduce_chunk(k, kick_after);
}

void Simulation::rescale_box(double factor_x, double factor_y) {
  for (std::size_t a = 0; a < particles_.size(); ++a) {
    particles_.x[a] *= factor_x;
    particles_.y[a] *= factor_y;
  }
  box_ = box_.scaled(factor_x, factor_y, step_);
  search_.invalidate();
  forces_valid_ = false;
}

void Simulation::set_shear_rate(double rate) {
  box_ = box_.with_shear_rate(rate, step_);
  search_.invalidate();
  forces_valid_ = false;
}

Simulation::Snapshot Simulation::snapshot() const {
  return Snapshot{particles_, list_, search_.build_state(), step_, crossings_, forces_valid_};
}

void Simulation::restore(Snapshot s) {
  particles_ = std::move(s.particles);
  particles_.update_integration_factors(settings_.dt, settings_.inertia);
  list_ = std::move(s.list);
  list_.update_pair_constants(particles_.mass.data(), particles_.radius.data());
  search_.set_build_state(std::move(s.build));
  step_ = s.step;
  crossings_ = s.crossings;
  forces_valid_ = s.forces_valid;
}

}  // namespace dstmd
