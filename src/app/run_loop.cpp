#include <fmt/format.h>

#include <algorithm>
#include <dstmd/app/run_loop.hpp>
#include <dstmd/core/numerical_instability.hpp>
#include <dstmd/engine/state_guard.hpp>
#include <dstmd/engine/time_step_stability.hpp>
#include <stdexcept>

namespace dstmd {

Stage::Stage(std::int64_t first, std::int64_t last, std::vector<std::unique_ptr<OutputSink>> sinks,
             RecordAlignment alignment)
    : first_(first), last_(last), sinks_(std::move(sinks)) {
  if (last < first) throw std::invalid_argument("Stage: last step before the first");
  if (alignment == RecordAlignment::stage_start)
    for (const auto& s : sinks_) s->align_schedule(first);
}

void check_output_locations(const std::vector<std::unique_ptr<OutputSink>>& sinks, OpenMode mode,
                            const InputErrorAt& error) {
  for (const auto& s : sinks) s->check_location(mode, error);
}

void Stage::check_locations(OpenMode mode, const InputErrorAt& error) const {
  check_output_locations(sinks_, mode, error);
}

void Stage::prepare_resume(const Simulation& sim, std::int64_t checkpoint_step,
                           const InputErrorAt& error) {
  for (const auto& s : sinks_) s->prepare_resume(sim, first_, checkpoint_step, error);
}

void Stage::open(const Simulation& sim, OpenMode mode) {
  for (const auto& s : sinks_) s->open(sim, mode);
}

void Stage::flush() {
  for (const auto& s : sinks_) s->flush();
}

std::optional<std::int64_t> Stage::last_resume_point() const {
  std::optional<std::int64_t> step;
  for (const auto& s : sinks_)
    if (s->is_resume_point() && s->last_record())
      step = std::max(step.value_or(*s->last_record()), *s->last_record());
  return step;
}

Measurements measurements_of(const Simulation& sim,
                             const std::vector<std::unique_ptr<OutputSink>>& sinks) {
  Measurements m;
  for (const auto& s : sinks) m |= s->needs(sim);
  return m;
}

namespace {

std::vector<Measurements> needs_per_sink(const Simulation& sim, const Stage& stage) {
  std::vector<Measurements> needs;
  for (const auto& s : stage.sinks()) needs.push_back(s->needs(sim));
  return needs;
}

}  // namespace

RunLoop::RunLoop(Simulation& sim, Stage& stage)
    : sim_(sim),
      stage_(stage),
      needs_(needs_per_sink(sim, stage)),
      sampler_(sim, measurements_of(sim, stage.sinks())) {}

std::vector<OutputSink*> RunLoop::due_at(std::int64_t step) const {
  std::vector<OutputSink*> due;
  for (const auto& s : stage_.sinks())
    if (s->schedule().due(step, stage_.first(), stage_.last())) due.push_back(s.get());
  return due;
}

Measurements RunLoop::needs_of(const std::vector<OutputSink*>& sinks) const {
  Measurements m;
  for (std::size_t k = 0; k < stage_.sinks().size(); ++k)
    if (std::find(sinks.begin(), sinks.end(), stage_.sinks()[k].get()) != sinks.end())
      m |= needs_[k];
  return m;
}

void RunLoop::require_finite_state() {
  // The displacement check of every step catches blow-ups and NaN positions; this O(N + pairs)
  // scan before writing catches the rest (a NaN velocity that has not moved a particle).
  if (finite_step_ == sim_.step_count()) return;
  const std::size_t a = first_non_finite(sim_.particles());
  if (a < sim_.particles().size())
    throw NumericalInstability(sim_.step_count(),
                               fmt::format("particle id {} has a non-finite position or velocity",
                                           sim_.particles().id[a]));
  // Finite is not enough: a boiling integration (state_guard.hpp) stops here too.
  if (const std::optional<std::string> wrong = state_out_of_bounds(sim_))
    throw NumericalInstability(sim_.step_count(), *wrong);
  finite_step_ = sim_.step_count();
}

void RunLoop::write(const std::vector<OutputSink*>& sinks, const StepSample& sample) {
  if (sinks.empty()) return;
  require_finite_state();
  for (OutputSink* s : sinks) {
    if (s->is_resume_point()) stage_.flush();
    s->record(sim_, sample);
  }
}

void RunLoop::record_initial_state() {
  const std::vector<OutputSink*> due = due_at(stage_.first());
  std::vector<OutputSink*> plain, measured;
  for (OutputSink* s : due) (needs_of({s}).any() ? measured : plain).push_back(s);
  write(plain, {});
  if (!measured.empty()) write(measured, sampler_.measure_current(sim_, needs_of(measured)));
}

void RunLoop::run_to(std::int64_t step) {
  const std::int64_t target = std::min(step, stage_.last());
  while (sim_.step_count() < target) {
    const std::int64_t now = sim_.step_count();
    std::int64_t stop = target;
    for (const auto& s : stage_.sinks())
      if (const auto next = s->schedule().next(now, stage_.last())) stop = std::min(stop, *next);
    const std::vector<OutputSink*> due = due_at(stop);
    const StepSample sample = sampler_.run(sim_, stop - now, needs_of(due));
    write(due, sample);
  }
}

void RunLoop::finish() {
  const std::int64_t step = sim_.step_count();
  std::vector<OutputSink*> pending;
  if (step == stage_.last())
    for (const auto& s : stage_.sinks())
      if (s->schedule().at_last && s->last_record() != step) pending.push_back(s.get());
  stage_.flush();
  write(pending, {});
  stage_.flush();
}

}  // namespace dstmd
