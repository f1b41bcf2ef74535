#include <dstmd/app/sampler.hpp>

#include <stdexcept>

#include <dstmd/engine/hook_composition.hpp>

namespace dstmd {

Sampler::Sampler(const Simulation& sim, const Measurements& wanted)
    : observables_(sim.particles().size()) {
  if (wanted.strips) strips_.emplace(sim.box(), wanted.strip_width);
  if (wanted.particles) particles_.emplace(sim.particles().size());
}

template <class Evaluate>
StepSample Sampler::measure(Simulation& sim, const Measurements& m, Evaluate&& evaluate) {
  if ((m.strips && !strips_) || (m.particles && !particles_))
    throw std::logic_error("Sampler: a measurement it was not made for");
  if (m.observables) observables_.reset();
  if (m.strips) strips_->clear();
  if (m.particles) particles_->clear();
  // One evaluation sees every hook wanted; the observables hook alone observes in the
  // kernel, in a composite it takes the samples (the same values up to rounding).
  if (m.observables && m.strips && m.particles) {
    CompositeHook all(observables_, *strips_, *particles_);
    evaluate(all);
  } else if (m.observables && m.strips) {
    CompositeHook both(observables_, *strips_);
    evaluate(both);
  } else if (m.observables && m.particles) {
    CompositeHook both(observables_, *particles_);
    evaluate(both);
  } else if (m.strips && m.particles) {
    CompositeHook both(*strips_, *particles_);
    evaluate(both);
  } else if (m.observables) {
    evaluate(observables_);
  } else if (m.strips) {
    evaluate(*strips_);
  } else if (m.particles) {
    evaluate(*particles_);
  } else {
    NoHook none;
    evaluate(none);
  }
  StepSample out;
  if (m.observables) {
    observables_result_ = observables_.finish(sim);
    out.observables = &observables_result_;
  }
  if (m.strips) {
    strips_result_ = strips_->finish(sim);
    out.strips = &strips_result_;
  }
  if (m.particles) {
    particles_result_ = particles_->finish(sim);
    out.particles = &particles_result_;
  }
  return out;
}

StepSample Sampler::run(Simulation& sim, std::int64_t steps, const Measurements& m) {
  return measure(sim, m, [&](auto& hook) { sim.run(steps, hook); });
}

StepSample Sampler::measure_current(Simulation& sim, const Measurements& m) {
  if (!m.any()) return {};
  return measure(sim, m, [&](auto& hook) { sim.evaluate_forces_without_history_update(hook); });
}

}  // namespace dstmd
