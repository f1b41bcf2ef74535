// Full time steps, paper parameters, phi = 0.81, rate 1e-5, dt 0.05, hooks off.
// Counter ns_per_particle_step is wall time per particle per step (UseRealTime: without it
// Google Benchmark divides by the main thread's CPU time, within about 1 % of wall time
// here with OpenMP's spinning threads, but not what the counter claims). One iteration is
// Simulation::run(kStepsPerIteration), the way the driver runs plain steps (each step's
// kernel, reduction and kicks streamed in one pass); BM_SingleStep times step() alone.
// BM_SampledRun is the driver's sampling: run(every, hook) with the global observables
// hook on the last step, then finish() (the CSV write excluded); its cost over BM_Step is
// the analysis hooks' overhead at that sampling interval. BM_StepWholeList is BM_Step with
// the kernels on the whole Verlet list (neighbour.near_skin = 0), for the near list's gain.
#include <benchmark/benchmark.h>
#include <omp.h>

#include "bench_scene.hpp"
#include <dstmd/analysis/observables.hpp>

namespace {

constexpr std::int64_t kStepsPerIteration = 10;

template <bool Fused>
void step_benchmark(benchmark::State& state,
                    double near_skin = dstmd::NeighbourSettings{}.near_skin) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  dstmd::Simulation sim = dstmd::bench::sheared(n, 1e-5, near_skin);
  sim.run(100);  // warm up: setup, first rebuild, caches
  const std::int64_t builds0 = sim.neighbour_search().builds();
  const std::int64_t prunes0 = sim.near_list().prunes();
  for (auto _ : state) {
    if constexpr (Fused) {
      sim.run(kStepsPerIteration);
    } else {
      sim.step();
    }
  }
  const double steps =
      static_cast<double>(state.iterations()) * static_cast<double>(Fused ? kStepsPerIteration : 1);
  state.counters["N"] = static_cast<double>(n);
  state.counters["threads"] = threads;
  state.counters["ns_per_particle_step"] =
      benchmark::Counter(steps * static_cast<double>(n) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["steps_per_rebuild"] =
      steps / std::max<double>(1.0, static_cast<double>(sim.neighbour_search().builds() - builds0));
  state.counters["pairs_per_particle"] =
      static_cast<double>(sim.verlet_list().size()) / static_cast<double>(n);
  if (near_skin > 0.0)
    state.counters["steps_per_prune"] =
        steps / std::max<double>(1.0, static_cast<double>(sim.near_list().prunes() - prunes0));
}

void BM_Step(benchmark::State& state) { step_benchmark<true>(state); }
void BM_StepWholeList(benchmark::State& state) { step_benchmark<true>(state, 0.0); }

void BM_SampledRun(benchmark::State& state) {
  const std::size_t n = 16384;
  const std::int64_t every = state.range(0);
  omp_set_num_threads(static_cast<int>(state.range(1)));
  dstmd::Simulation sim = dstmd::bench::sheared(n, 1e-5);
  sim.run(100);
  dstmd::GlobalObservablesHook hook(n);
  double sink = 0;
  for (auto _ : state) {
    hook.reset();
    sim.run(every, hook);
    sink += hook.finish(sim).stress_tangential.xy;
  }
  benchmark::DoNotOptimize(sink);
  const double steps = static_cast<double>(state.iterations()) * static_cast<double>(every);
  state.counters["ns_per_particle_step"] =
      benchmark::Counter(steps * static_cast<double>(n) * 1e-9,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
void BM_SingleStep(benchmark::State& state) { step_benchmark<false>(state); }

BENCHMARK(BM_Step)
    ->ArgNames({"N", "threads"})
    ->Args({1024, 1})
    ->Args({1024, 2})
    ->Args({16384, 1})
    ->Args({16384, 2})
    ->Args({262144, 1})
    ->Args({262144, 2})
    ->Args({1048576, 1})
    ->Args({1048576, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_StepWholeList)
    ->ArgNames({"N", "threads"})
    ->Args({16384, 2})
    ->Args({1048576, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();

BENCHMARK(BM_SampledRun)
    ->ArgNames({"every", "threads"})
    ->Args({1, 2})
    ->Args({10, 2})
    ->Args({100, 2})
    ->Args({100, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_SingleStep)
    ->ArgNames({"N", "threads"})
    ->Args({16384, 1})
    ->Args({16384, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
