#include "sweep_progress.hpp"

#include <fmt/format.h>

#include <utility>

#include "run_start.hpp"

namespace dstmd {

SweepProgress::SweepProgress(std::ostream* log, bool live, double log_seconds,
                             std::size_t particles, double dt, std::vector<StagePlan> stages)
    : log_(log),
      live_(live),
      log_seconds_(log_seconds),
      particles_(particles),
      dt_(dt),
      stages_(std::move(stages)),
      stage_start_(Clock::now()),
      last_line_(Clock::now()) {}

void SweepProgress::begin_stage(std::size_t k, std::int64_t step) {
  stage_ = k;
  stage_start_step_ = step_ = step;
  stage_start_ = last_line_ = Clock::now();
  if (!log_) return;
  interrupt();
  const StagePlan& s = stages_[k];
  *log_ << fmt::format("stage {} of {}: rate {:g}, steps {} .. {} ({} steps, true strain {:g}){}\n",
                       k + 1, stages_.size(), s.rate, s.first, s.last, s.steps(),
                       s.rate * dt_ * static_cast<double>(s.steps()),
                       step > s.first ? fmt::format(", resumed at step {}", step) : "");
  log_->flush();
}

double SweepProgress::stage_seconds() const {
  return std::chrono::duration<double>(Clock::now() - stage_start_).count();
}

double SweepProgress::seconds_per_step() const {
  const std::int64_t run = step_ - stage_start_step_;
  return run > 0 ? stage_seconds() / static_cast<double>(run) : 0.0;
}

std::string SweepProgress::line() const {
  const StagePlan& s = stages_[stage_];
  const double per_step = seconds_per_step();
  const double done = static_cast<double>(step_ - s.first) / static_cast<double>(s.steps());
  // Remaining steps of this stage and of the stages after it.
  std::int64_t later = 0;
  for (std::size_t k = stage_ + 1; k < stages_.size(); ++k) later += stages_[k].steps();
  const double stage_left = per_step * static_cast<double>(s.last - step_);
  const double sweep_left = stage_left + per_step * static_cast<double>(later);
  const double strain_per_step = s.rate * dt_;
  return fmt::format(
      "stage {}/{} rate {:.4g}: strain {:.4g} / {:.4g} ({:.1f}%), {:.0f} steps/s, {:.3g} ns per "
      "particle-step, ETA stage {}, sweep {}",
      stage_ + 1, stages_.size(), s.rate, strain_per_step * static_cast<double>(step_ - s.first),
      strain_per_step * static_cast<double>(s.steps()), 100.0 * done,
      per_step > 0 ? 1.0 / per_step : 0.0,
      1e9 * per_step / static_cast<double>(particles_), format_seconds(stage_left),
      format_seconds(sweep_left));
}

void SweepProgress::update(std::int64_t step) {
  step_ = step;
  if (!log_) return;
  const double since = std::chrono::duration<double>(Clock::now() - last_line_).count();
  if (live_) {
    if (since < 1.0) return;
    *log_ << "\r\033[K" << line() << std::flush;
    live_line_open_ = true;
  } else {
    if (since < log_seconds_) return;
    *log_ << line() << std::endl;
  }
  last_line_ = Clock::now();
}

void SweepProgress::end_stage(std::size_t k) {
  if (!log_) return;
  interrupt();
  const StagePlan& s = stages_[k];
  const double t = stage_seconds();
  const std::int64_t run = step_ - stage_start_step_;
  *log_ << fmt::format("stage {} of {} done: rate {:g}, {} steps in {} ({:.3g} ns per "
                       "particle-step)\n",
                       k + 1, stages_.size(), s.rate, run, format_seconds(t),
                       run > 0 ? 1e9 * t / (static_cast<double>(run) * particles_) : 0.0);
  log_->flush();
}

void SweepProgress::interrupt() {
  if (log_ && live_line_open_) *log_ << "\r\033[K" << std::flush;
  live_line_open_ = false;
}

}  // namespace dstmd
