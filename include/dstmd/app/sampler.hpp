// The analysis hooks of a stage, and the one place where a set of wanted measurements
// (output_sink.hpp, Measurements) becomes a hook type for Simulation::run(k, hook).
//
//   observables alone          GlobalObservablesHook, observed in the kernel
//   any other set              the wanted hooks (a CompositeHook of two or three) in one
//                              evaluation; the observables hook then takes every contact's
//                              sample, which gives its values up to rounding (another
//                              summation order), not to the bit
// Hooks change no force, so the state after a sampled step is that of a plain one.
#pragma once

#include <cstdint>
#include <dstmd/analysis/observables.hpp>
#include <dstmd/analysis/particle_stress.hpp>
#include <dstmd/analysis/strip_stress.hpp>
#include <dstmd/app/output_sink.hpp>
#include <dstmd/engine/simulation.hpp>
#include <optional>

namespace dstmd {

class Sampler {
 public:
  /// Hooks for the measurements in `wanted`, for the simulation's box and particles (a new
  /// Sampler after the box changes, e.g. a new shear rate).
  Sampler(const Simulation& sim, const Measurements& wanted);

  /// `steps` >= 1 steps in one run call, the last measured as `m` asks (none: plain steps).
  /// The sample points into this Sampler (valid until the next call).
  StepSample run(Simulation& sim, std::int64_t steps, const Measurements& m);
  /// Measure the state at hand without a step (the initial state after Simulation::setup():
  /// forces evaluated again without a history update, as LAMMPS's step-0 output).
  StepSample measure_current(Simulation& sim, const Measurements& m);

 private:
  /// Reset the hooks of m, call evaluate(hook) with the hook that makes them all, finish.
  template <class Evaluate>
  StepSample measure(Simulation& sim, const Measurements& m, Evaluate&& evaluate);

  GlobalObservablesHook observables_;
  std::optional<StripStressHook> strips_;
  std::optional<ParticleStressHook> particles_;
  GlobalObservables observables_result_;
  StripProfile strips_result_;
  ParticleStress particles_result_;
};

}  // namespace dstmd
