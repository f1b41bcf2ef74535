// CPU contention: how many of this process's CPUs other processes keep busy, and the OpenMP
// thread count that follows from it.
//
// libgomp's threads spin at barriers. When another process takes one of 2 cores, dstmd's two
// threads time-share the other, each spinning while the other is descheduled, and a step
// runs several times slower than on one thread. Results are bitwise independent of the
// thread count, so the run loops may change it between pieces of work:
//
//   ThreadAdapter threads;                       // requested = omp_get_max_threads()
//   if (auto line = threads.start()) log(*line); // ~0.2 s sample before the first step
//   while (...) {
//     loop.run_to(std::min(next, threads.next_stop(sim.step_count())));
//     if (auto line = threads.poll()) log(*line);  // measures at most every 10 s
//   }                                            // the destructor restores the request
//
// Off (does nothing, never splits a loop) when the requested count is 1, when
// DSTMD_ADAPT_THREADS=0, when OMP_WAIT_POLICY is set (the user chose how threads wait), or
// when /proc/stat cannot be read.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/app/piece_timer.hpp>

namespace dstmd {

/// One reading of the counters the measurement subtracts.
struct CpuSample {
  double wall = 0;  ///< seconds of a monotonic clock
  double busy = 0;  ///< CPU-seconds this process's CPUs spent busy, all processes (NaN: unknown)
  double own = 0;   ///< CPU-seconds of this process (user + system)
};

/// CPUs that other processes kept busy between two samples (0 if the interval is empty).
double other_load(const CpuSample& before, const CpuSample& after);

/// Busy CPU-seconds in the text of /proc/stat, summed over the lines `cpuN` of the CPUs in
/// `cpus` (user + nice + system + irq + softirq; idle, iowait and steal are not busy: steal
/// is the hypervisor's, not a process here). NaN if no such line is found.
double proc_stat_busy_seconds(const std::string& proc_stat, const std::vector<int>& cpus,
                              double ticks_per_second);

/// Where the measurement reads its numbers: the system's (system_cpu_probe()) or a test's.
struct CpuProbe {
  std::function<double()> now;        ///< wall seconds, monotonic
  std::function<CpuSample()> sample;  ///< the counters now
  std::function<void(double)> wait;   ///< sleep this many seconds
  int cpus = 1;                       ///< CPUs this process may run on
};

/// /proc/stat over the CPUs of sched_getaffinity, getrusage(RUSAGE_SELF), steady_clock.
CpuProbe system_cpu_probe();

/// Hysteresis of the thread count, in CPUs of others' load beyond the spare ones.
struct ThreadPolicy {
  double shrink_above = 0.4;  ///< drop a thread when others keep more than this of its CPU
  double grow_below = 0.2;    ///< take it back when they keep less than this
};

/// The thread count to use for `requested` threads on `cpus` CPUs of which other processes
/// keep `other` busy, with `current` threads in use now: fewer when requested + other >
/// cpus, at least 1; `current` is kept inside the hysteresis band so noise does not flip it.
/// (Time-sharing hides part of the load: one busy process beside 2 spinning threads on 2
/// CPUs measures 2/3 CPU, hence a threshold below one half.)
int choose_threads(int requested, int cpus, double other, int current,
                   const ThreadPolicy& policy = {});

struct ThreadAdapterOptions {
  double interval = 10.0;     ///< wall seconds between measurements of poll()
  double start_sample = 0.2;  ///< wall seconds of the measurement of start()
  /// Wall seconds of the pieces next_stop() proposes: short, because a piece that starts
  /// just before another process does runs ~100x longer than planned.
  double piece = 0.25;
  ThreadPolicy policy;
};

/// Adapts omp_set_num_threads to the measured contention (see the top of this file).
class ThreadAdapter {
 public:
  /// requested = omp_get_max_threads(); off as the top of this file says.
  ThreadAdapter();
  /// For tests and embedders: `enabled` = false is the off state.
  ThreadAdapter(int requested, bool enabled, CpuProbe probe, ThreadAdapterOptions options = {});
  ~ThreadAdapter();
  ThreadAdapter(const ThreadAdapter&) = delete;
  ThreadAdapter& operator=(const ThreadAdapter&) = delete;

  /// The first measurement, before any step (waits start_sample); a line if it changed the
  /// thread count.
  std::optional<std::string> start();
  /// Between pieces of work: measures when `interval` has passed since the last
  /// measurement; a line if it changed the thread count.
  std::optional<std::string> poll();
  /// The step to end the next piece at so that poll() is called about every `piece`
  /// seconds, from the speed of the pieces so far; no limit when off.
  std::int64_t next_stop(std::int64_t step);

  bool enabled() const { return enabled_; }
  int requested() const { return requested_; }
  int threads() const { return current_; }
  /// Others' load of the last measurement (CPUs), if any.
  std::optional<double> last_other() const { return last_other_; }

 private:
  std::optional<std::string> decide(const CpuSample& now);
  std::string message(double other, int from, int to) const;

  int requested_, current_;
  bool enabled_;
  CpuProbe probe_;
  ThreadAdapterOptions options_;
  std::optional<CpuSample> last_;
  std::optional<double> last_other_;
  PieceTimer pieces_;  ///< next_stop()
};

}  // namespace dstmd
