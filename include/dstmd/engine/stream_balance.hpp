// Load balance of the streamed step between threads (ARCHITECTURE.md, "Streamed run").
//
// The cores of a shared machine do not run equally fast, for minutes at a time, and which
// one is slow changes; with the chunks split evenly, the
// fast thread would wait at the step's barrier.
// Which thread integrates which particles changes no result (every particle gets the same
// operations in the same order whichever thread runs it, stream_schedule.hpp), so the
// split can follow the threads' measured speed: every kPeriod steps the balancer moves
// each thread boundary half-way (else all the way) to where the measured busy times say
// both sides would reach the barrier together, if the slower side gets shorter by more
// than the hysteresis. (The
// deferred runs after the barrier are shared out evenly by the schedule itself.)
#pragma once

#include <cstddef>
#include <vector>

namespace dstmd {

class StreamBalancer {
 public:
  /// Steps measured before each decision, and the least relative shortening of the slower
  /// side of a boundary for which a chunk moves (so that noise does not make it flap).
  static constexpr int kPeriod = 32;
  static constexpr double kHysteresis = 0.02;

  /// Even split of `chunks` over `threads`; forgets all measurements.
  void reset(int threads, std::size_t chunks);
  int threads() const { return static_cast<int>(busy_.size()); }
  std::size_t chunks() const { return split_.empty() ? 0 : split_.back(); }
  /// Thread t owns chunks [split()[t], split()[t + 1]) (the stream schedule's chunk_begin).
  const std::vector<std::size_t>& split() const { return split_; }

  /// Thread t's busy time in the current step before the barrier (its chunks' kernels and
  /// particle passes); called by thread t only, inside the step's parallel region.
  void record(int t, double seconds) { busy_[static_cast<std::size_t>(t)].seconds += seconds; }
  /// After each step (serial): every kPeriod steps, decide on the split and start a new
  /// measurement. True if the split changed (the schedule must be rebuilt).
  bool end_step();

 private:
  struct alignas(64) Busy {  // one cache line per thread: no false sharing in the region
    double seconds = 0.0;
  };
  std::vector<Busy> busy_;
  std::vector<std::size_t> split_;
  int steps_ = 0;
};

}  // namespace dstmd
