// Pieces of a run loop (run_driver, sweeps, ThreadAdapter): the step at which the next piece should end so
// that it lasts about `seconds` of wall time at the speed of the last piece (never more
// than 4x longer than it, starting at `first_steps`). A loop looks at stop requests, clocks,
// thread counts and logs between pieces; splitting Simulation::run calls changes no result.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

namespace dstmd {

class PieceTimer {
 public:
  PieceTimer(double seconds, std::int64_t first_steps) : seconds_(seconds), steps_(first_steps) {}

  /// The end of the next piece, starting at `step` at wall time `now` (seconds); the time
  /// since the last call measures the speed.
  std::int64_t next_stop(std::int64_t step, double now) {
    if (last_step_ && step > *last_step_ && now > last_time_) {
      const double rate = static_cast<double>(step - *last_step_) / (now - last_time_);
      const double want = std::min(rate * seconds_, 4.0 * static_cast<double>(steps_));
      steps_ = std::max<std::int64_t>(1, std::llround(want));
    }
    last_step_ = step;
    last_time_ = now;
    return step + steps_;
  }

 private:
  double seconds_;
  std::int64_t steps_;
  std::optional<std::int64_t> last_step_;
  double last_time_ = 0;
};

}  // namespace dstmd
