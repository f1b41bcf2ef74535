#include "simulation.hpp"

#include <stdexcept>
#include <utility>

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
  NoHook none;
  evaluate_forces<false>(none);
}

void Simulation::maybe_rebuild(std::int64_t geometry_step) {
  if (search_.needs_rebuild(particles_, box_, geometry_step)) {
    const NeighbourSearch::WrapResult w = search_.rebuild(particles_, box_, geometry_step, list_);
    crossings_ += w.crossings;
    wrap_energy_ += w.kinetic_energy_change;
  }
}

void Simulation::kick() {
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const std::int64_t chunk = 4096;
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < n; b += chunk) {
    half_kick(static_cast<std::size_t>(b), static_cast<std::size_t>(b + chunk < n ? b + chunk : n),
              p.half_dt_over_mass.data(), p.half_dt_over_inertia.data(), p.fx.data(), p.fy.data(),
              p.torque.data(), p.vx.data(), p.vy.data(), p.omega.data());
  }
}

void Simulation::drift() {
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const std::int64_t chunk = 4096;
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < n; b += chunk) {
    dstmd::drift(static_cast<std::size_t>(b),
                 static_cast<std::size_t>(b + chunk < n ? b + chunk : n), settings_.dt,
                 p.vx.data(), p.vy.data(), p.x.data(), p.y.data());
  }
}

void Simulation::reduce() {
  Particles& p = particles_;
  const PairRecordView r{list_.force_x.data(), list_.force_y.data(), list_.torque_unit.data(),
                         list_.incident_start.data(), list_.incident.data()};
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const std::int64_t chunk = 1024;
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < n; b += chunk) {
    reduce_pair_forces(r, p.radius.data(), p.fx.data(), p.fy.data(), p.torque.data(),
                       static_cast<std::size_t>(b),
                       static_cast<std::size_t>(b + chunk < n ? b + chunk : n));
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

void Simulation::apply_viscous_drag() {
  const double g = settings_.viscous_damping;
  for (std::size_t a = 0; a < particles_.size(); ++a) {
    particles_.fx[a] -= g * particles_.vx[a];
    particles_.fy[a] -= g * particles_.vy[a];
  }
}

Simulation::Snapshot Simulation::snapshot() const {
  return Snapshot{particles_, list_, search_.build_state(), step_, crossings_, forces_valid_};
}

void Simulation::restore(Snapshot s) {
  particles_ = std::move(s.particles);
  particles_.update_integration_factors(settings_.dt, settings_.inertia);
  list_ = std::move(s.list);
  list_.update_effective_mass(particles_.mass.data());
  search_.set_build_state(std::move(s.build));
  step_ = s.step;
  crossings_ = s.crossings;
  forces_valid_ = s.forces_valid;
}

}  // namespace dstmd
