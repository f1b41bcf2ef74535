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
  particle_pass_ = select_particle_pass(settings_.kernel);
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

ParticlePassArgs particle_pass_args(Particles& p, const VerletList& list, double* rows,
                                    const EngineSettings& settings) {
  ParticlePassArgs a;
  a.records = list.record_view();
  a.radius = p.radius.data();
  a.drag = settings.viscous_damping;
  a.dt = settings.dt;
  a.half_dt_over_mass = p.half_dt_over_mass.data();
  a.half_dt_over_inertia = p.half_dt_over_inertia.data();
  a.fx = p.fx.data();
  a.fy = p.fy.data();
  a.torque = p.torque.data();
  a.vx = p.vx.data();
  a.vy = p.vy.data();
  a.omega = p.omega.data();
  a.x = p.x.data();
  a.y = p.y.data();
  a.rows = rows;
  return a;
}

void Simulation::kick_drift(bool close_previous_step) {
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const NeighbourSearch::BuildState& build = search_.build_state();
  const bool reference = build.built && build.x.size() == p.size();
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  std::vector<DisplacementMaxima>& per_chunk = chunk_maxima_;
  kinematic_rows_.resize(kKinematicRow * padded_size(p.size()));
  per_chunk.assign(static_cast<std::size_t>(chunks), DisplacementMaxima{});
  ParticlePassArgs args = particle_pass_args(particles_, list_, kinematic_rows_.data(), settings_);
  // Fused: the previous step's reduction and closing half kick of the same particles (the
  // same operations in the same order as reduce(true) followed by this pass).
  args.reduce = close_previous_step;
  args.kick_after_reduce = true;
  args.open = true;
  args.x0 = reference ? build.x.data() : nullptr;
  args.y0 = reference ? build.y.data() : nullptr;
  // The displacement is measured for the geometry of the coming force evaluation.
  args.gamma = reference ? search_.strain_since_build(box_, step_) : 0.0;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    particle_pass_(args, static_cast<std::size_t>(b), chunk_end(b, n),
                   per_chunk[static_cast<std::size_t>(k)]);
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

void Simulation::reduce(bool kick_after) {
  const std::int64_t n = static_cast<std::int64_t>(particles_.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  ParticlePassArgs args = particle_pass_args(particles_, list_, kinematic_rows_.data(), settings_);
  args.reduce = true;
  args.kick_after_reduce = kick_after;
  args.open = false;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    DisplacementMaxima unused;
    const std::int64_t b = k * kChunkParticles;
    particle_pass_(args, static_cast<std::size_t>(b), chunk_end(b, n), unused);
  }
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
