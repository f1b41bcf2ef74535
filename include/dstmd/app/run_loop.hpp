// The run loop: a Stage (a step range and the sinks that record it) run on a Simulation.
//
//   Stage stage(n0, n0 + steps, profile_sinks(profile));
//   stage.check_locations(OpenMode::create, error);     // before anything is written
//   Simulation sim(...);  sim.setup();
//   stage.open(sim, OpenMode::create);
//   RunLoop loop(sim, stage);
//   loop.record_initial_state();                         // records due at n0
//   loop.run_to(stage.last());                           // or in pieces (progress lines)
//   loop.finish();                                       // final records, flush
//
// Each stop of the loop is the next step at which some sink is due: the steps up to it run
// in one Simulation::run call, the last hooked with what the due sinks need (sampler.hpp);
// then the due sinks write, in the stage's order, a checkpoint after every other sink is
// flushed. Nothing non-finite is written: the state is checked once per step that writes.
//
// A stage starts from whatever state the Simulation holds, so a sequence of stages (a
// rate sweep) runs on one Simulation: stage k + 1 starts at stage k's last step, after
// Simulation::set_shear_rate(), with its own sinks and its own RunLoop (the hooks depend on
// the box's shear rate).
#pragma once

#include <cstdint>
#include <dstmd/app/output_sink.hpp>
#include <dstmd/app/sampler.hpp>
#include <dstmd/engine/simulation.hpp>
#include <memory>
#include <optional>
#include <vector>

namespace dstmd {

/// Where a stage's periodic records fall: at multiples of each sink's `every` (a run, as
/// LAMMPS), or at first + k every (a sweep stage: every stage samples from its own start).
enum class RecordAlignment { multiples, stage_start };

class Stage {
 public:
  /// The state runs from step `first` to step `last` (>= first).
  Stage(std::int64_t first, std::int64_t last, std::vector<std::unique_ptr<OutputSink>> sinks,
        RecordAlignment alignment = RecordAlignment::multiples);

  std::int64_t first() const { return first_; }
  std::int64_t last() const { return last_; }
  const std::vector<std::unique_ptr<OutputSink>>& sinks() const { return sinks_; }

  /// Every sink's location (output_sink.hpp); touches nothing.
  void check_locations(OpenMode mode, const InputErrorAt& error) const;
  /// Every appended sink's file checked against the checkpoint of `checkpoint_step`;
  /// touches nothing.
  void prepare_resume(const Simulation& sim, std::int64_t checkpoint_step,
                      const InputErrorAt& error);
  /// Create, replace or cut and continue every file.
  void open(const Simulation& sim, OpenMode mode);
  void flush();
  /// The step of the last checkpoint written or resumed from, if any.
  std::optional<std::int64_t> last_resume_point() const;

 private:
  std::int64_t first_, last_;
  std::vector<std::unique_ptr<OutputSink>> sinks_;
};

class RunLoop {
 public:
  /// sim: at the stage's first step (forces set up) or a resume point inside the stage.
  RunLoop(Simulation& sim, Stage& stage);

  /// The records of the stage's initial state (its first step): those without a
  /// measurement (the dump: setup forces), then the measured ones.
  void record_initial_state();
  /// Step to `step` (at most the stage's last), writing every record due on the way.
  void run_to(std::int64_t step);
  /// Records due at the stage's end that are not written yet (a run of 0 steps, a resume
  /// at the last step), then flush.
  void finish();

 private:
  std::vector<OutputSink*> due_at(std::int64_t step) const;
  Measurements needs_of(const std::vector<OutputSink*>& sinks) const;
  void write(const std::vector<OutputSink*>& sinks, const StepSample& sample);
  void require_finite_state();

  Simulation& sim_;
  Stage& stage_;
  std::vector<Measurements> needs_;  ///< per sink, in the stage's order
  Sampler sampler_;
  std::optional<std::int64_t> finite_step_;  ///< last step found finite
};

/// Every sink's location (OutputSink::check_location); touches nothing.
void check_output_locations(const std::vector<std::unique_ptr<OutputSink>>& sinks, OpenMode mode,
                            const InputErrorAt& error);

/// The measurements of all of `sinks` (what a Sampler must be made for).
Measurements measurements_of(const Simulation& sim,
                             const std::vector<std::unique_ptr<OutputSink>>& sinks);

}  // namespace dstmd
