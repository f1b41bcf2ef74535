#include <dstmd/app/sampler.hpp>
#include <dstmd/engine/hook_composition.hpp>
#include <stdexcept>
#include <utility>

namespace dstmd {

Sampler::Sampler(const Simulation& sim, const Measurements& wanted)
    : observables_(sim.particles().size(), sim.box().boundary_velocity(), sim.box().dt()) {
  if (wanted.strips) strips_.emplace(sim.box(), wanted.strip_width);
  if (wanted.particles) particles_.emplace(sim.particles().size());
}

template <class Advance>
void Sampler::measure_strips_and_particles(Simulation& sim, const Measurements& m,
                                           Advance&& advance, StepSample& out) {
  if ((m.strips && !strips_) || (m.particles && !particles_))
    throw std::logic_error("Sampler: a measurement it was not made for");
  if (m.strips) strips_->clear();
  if (m.particles) particles_->clear();
  if (m.strips && m.particles) {
    CompositeHook both(*strips_, *particles_);
    advance(both);
  } else if (m.strips) {
    advance(*strips_);
  } else {
    advance(*particles_);
  }
  if (m.strips) {
    strips_result_ = strips_->finish(sim);
    out.strips = &strips_result_;
  }
  if (m.particles) {
    particles_result_ = particles_->finish(sim);
    out.particles = &particles_result_;
  }
}

const GlobalObservables* Sampler::finish_observables(const Simulation& sim) {
  observables_result_ = observables_.finish(sim);
  return &observables_result_;
}

StepSample Sampler::run(Simulation& sim, std::int64_t steps, const Measurements& m) {
  StepSample out;
  const bool others = m.strips || m.particles;
  if (!others) {
    if (!m.observables) {
      sim.run(steps);
      return out;
    }
    observables_.reset();
    sim.run(steps, observables_);
    out.observables = finish_observables(sim);
    return out;
  }
  if (!m.observables) {
    measure_strips_and_particles(
        sim, m, [&](auto& hook) { sim.run(steps, hook); }, out);
    return out;
  }
  // run(k - 1) then step(hook) is bitwise run(k, hook) (simulation.hpp).
  if (steps > 1) sim.run(steps - 1);
  Simulation::Snapshot before = sim.snapshot();
  measure_strips_and_particles(
      sim, m, [&](auto& hook) { sim.step(hook); }, out);
  sim.restore(std::move(before));
  observables_.reset();
  sim.step(observables_);
  out.observables = finish_observables(sim);
  return out;
}

StepSample Sampler::measure_current(Simulation& sim, const Measurements& m) {
  StepSample out;
  if (m.strips || m.particles) {
    // From a snapshot: a further evaluation may reset capped histories once more.
    Simulation::Snapshot before = sim.snapshot();
    measure_strips_and_particles(
        sim, m, [&](auto& hook) { sim.evaluate_forces_without_history_update(hook); }, out);
    sim.restore(std::move(before));
  }
  if (m.observables) {
    observables_.reset();
    sim.evaluate_forces_without_history_update(observables_);
    out.observables = finish_observables(sim);
  }
  return out;
}

}  // namespace dstmd
