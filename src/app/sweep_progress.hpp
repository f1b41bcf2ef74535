// The progress of a sweep (private to src/app): a live line on a terminal (stage k of n,
// rate, strain done / stage strain, steps per second, ns per particle-step, ETA of the stage
// and of the sweep), otherwise a line every log_seconds; a line at each stage's start and end.
#pragma once

#include <chrono>
#include <cstdint>
#include <ostream>
#include <vector>

#include <dstmd/app/sweep.hpp>

namespace dstmd {

class SweepProgress {
 public:
  SweepProgress(std::ostream* log, bool live, double log_seconds, std::size_t particles,
                double dt, std::vector<StagePlan> stages);

  /// Stage `k` starts (or resumes) at `step`.
  void begin_stage(std::size_t k, std::int64_t step);
  /// After a piece of the loop: the state is at `step`. Prints when a line is due.
  void update(std::int64_t step);
  /// Stage `k` reached its last step.
  void end_stage(std::size_t k);
  /// Clears a live line before other output.
  void interrupt();

  /// Seconds per step measured in this process in the current stage (0 before a piece).
  double seconds_per_step() const;
  /// Wall seconds since the current stage began in this process.
  double stage_seconds() const;
  /// Steps run in this process in the current stage.
  std::int64_t stage_steps_run() const { return step_ - stage_start_step_; }

 private:
  std::string line() const;

  using Clock = std::chrono::steady_clock;
  std::ostream* log_;
  bool live_;
  double log_seconds_;
  std::size_t particles_;
  double dt_;
  std::vector<StagePlan> stages_;
  std::size_t stage_ = 0;
  std::int64_t stage_start_step_ = 0, step_ = 0;
  Clock::time_point stage_start_, last_line_;
  bool live_line_open_ = false;
};

}  // namespace dstmd
