// The pieces of one time step, each alone, single-threaded, on the N = 16384, phi = 0.81
// paper packing sheared at rate 1e-5 (dt 0.05, skin 0.2) after 100 steps, so that the list
// carries the histories of a running simulation:
//   ContactKernel/<isa>      contact kernel (history update, no recording) per instruction set
//   NeighbourRebuild/sort:k  NeighbourSearch::rebuild (wrap, bin, [re-sort], pairs, history
//                            migration, incident lists)
//   HistoryMigration         TangentialHistoryMap alone: clear_and_reserve, insert every
//                            stored history, find for every pair
//   ReducePairForces         reduce_pair_forces over all particles (order:0 index order,
//                            order:1 the streamed step's order by incident count)
//   HalfKick, Drift          the velocity-Verlet pieces over all particles
//   KickDrift                the fused first pass the step runs (kick, drift, skin measure)
// Every benchmark reports its scene as counters N, phi, rate and threads; times per item
// are counters named ns_per_<item> (benchmark::Counter kIsRate | kInvert on items * 1e-9;
// the console reporter appends an "s" to inverted rates, the values are nanoseconds).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "bench_scene.hpp"
#include <dstmd/kernels/dispatch.hpp>
#include <dstmd/kernels/particle/kinematic_rows.hpp>
#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/kernels/particle/pair_force_reduction.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/engine/stream_schedule.hpp>
#include <dstmd/neighbour/tangential_history_map.hpp>
#include <dstmd/kernels/particle/velocity_verlet.hpp>

namespace {

using namespace dstmd;

constexpr std::size_t kN = 16384;
constexpr double kPhi = 0.81;  // bench::packing's area fraction
constexpr double kRate = 1e-5;
constexpr std::int64_t kWarmupSteps = 100;

/// The sheared packing after the warm-up, frozen: particles, list, shift table.
struct Scene {
  Particles particles;
  LeesEdwardsBox box;
  EngineSettings settings;
  VerletList list;
  ShiftTable shifts;
  std::int64_t geometry_step = 0;
  std::size_t touching = 0;  ///< pairs in contact, counted once
  std::size_t stored_histories = 0;
  aligned_vector<double> build_x, build_y;  ///< positions at the last list build
  double strain_since_build = 0.0;
  aligned_vector<double> rows;  ///< kinematic rows of the particles

  /// The kernels' view; with_rows: the vector kernels load the kinematic rows instead of
  /// gathering x, y, vx, vy.
  ParticleView view(bool with_rows = true) const {
    return ParticleView{particles.x.data(),     particles.y.data(),      particles.vx.data(),
                        particles.vy.data(),    particles.omega.data(),  particles.radius.data(),
                        particles.mass.data(),  with_rows ? rows.data() : nullptr};
  }
};

const Scene& scene() {
  static const Scene s = [] {
    Simulation sim = bench::sheared(kN, kRate);
    sim.run(kWarmupSteps);
    Scene out;
    out.particles = sim.particles();
    out.box = sim.box();
    out.settings = sim.settings();
    out.list = sim.verlet_list();
    // The list and shift table of the next force evaluation (geometry of the current step).
    out.geometry_step = sim.step_count();
    out.shifts = ShiftTable::make(out.box.lx(), out.box.ly(),
                                  sim.neighbour_search().list_offset(out.box, out.geometry_step),
                                  out.box.boundary_velocity());
    const NeighbourSearch::BuildState& build = sim.neighbour_search().build_state();
    out.build_x = build.x;
    out.build_y = build.y;
    out.strain_since_build =
        (sim.neighbour_search().list_offset(out.box, out.geometry_step) - build.offset) /
        out.box.ly();
    const Particles& p = out.particles;
    out.rows.assign(kKinematicRow * padded_size(p.size()), 0.0);
    pack_kinematic_rows(0, p.size(), p.x.data(), p.y.data(), p.vx.data(), p.vy.data(),
                        out.rows.data());
    for (std::size_t c = 0; c < out.list.size(); ++c) {
      const std::int32_t i = out.list.i[c], j = out.list.j[c];
      const std::uint8_t k = out.list.shift[c];
      const double dx = p.x[i] - (p.x[j] + out.shifts.x[k]);
      const double dy = p.y[i] - (p.y[j] + out.shifts.y[k]);
      const double rs = p.radius[i] + p.radius[j];
      out.touching += dx * dx + dy * dy < rs * rs;
      out.stored_histories += out.list.history_x[c] != 0.0 || out.list.history_y[c] != 0.0;
    }
    return out;
  }();
  return s;
}

void report_scene(benchmark::State& state) {
  state.counters["N"] = static_cast<double>(kN);
  state.counters["phi"] = kPhi;
  state.counters["rate"] = kRate;
  state.counters["threads"] = 1;
}

/// Counter "time per item in ns" for `items` items per iteration.
benchmark::Counter ns_per(benchmark::State& state, double items) {
  return benchmark::Counter(static_cast<double>(state.iterations()) * items * 1e-9,
                            benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// (a) The contact kernel over the whole list. The history is restored before every call
// (outside the timed region) so that each call sees the same contacts and the same
// sliding pattern; otherwise the history would grow by v_t dt per call.
void BM_ContactKernel(benchmark::State& state, KernelIsa isa, bool rows) {
  const Scene& s = scene();
  VerletList list = s.list;
  const PairView pairs = list.view();
  const ParticleView particles = s.view(rows);
  const ContactKernelFn kernel = select_contact_kernel(isa, true, Recording::none);
  const std::size_t n = list.size();
  for (auto _ : state) {
    state.PauseTiming();
    std::copy(s.list.history_x.begin(), s.list.history_x.end(), list.history_x.begin());
    std::copy(s.list.history_y.begin(), s.list.history_y.end(), list.history_y.begin());
    state.ResumeTiming();
    kernel(particles, pairs, 0, n, s.shifts, s.settings.law, s.box.dt(), nullptr);
    benchmark::DoNotOptimize(list.force_x.data());
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["pairs"] = static_cast<double>(n);
  state.counters["touching_fraction"] = static_cast<double>(s.touching) / static_cast<double>(n);
  state.counters["ns_per_pair"] = ns_per(state, static_cast<double>(n));
  state.counters["ns_per_contact"] = ns_per(state, static_cast<double>(s.touching));
  state.counters["pairs_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(n), benchmark::Counter::kIsRate);
}

// (b) A full list rebuild. Repeating it on the same state is a steady state: the wrap is
// the identity after the first call and the histories migrate into the same list. With
// sort:1 every call also re-sorts the particles by cell (already in cell order after the
// first call, so the permutation costs its copies but no cache misses are gained or lost).
void BM_NeighbourRebuild(benchmark::State& state) {
  const Scene& s = scene();
  NeighbourSettings settings = s.settings.neighbours;
  settings.sort_every = static_cast<int>(state.range(0));
  NeighbourSearch search(settings);
  Particles p = s.particles;
  VerletList list = s.list;
  for (auto _ : state) {
    search.rebuild(p, s.box, s.geometry_step, list);
    benchmark::DoNotOptimize(list.i.data());
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["skin"] = settings.skin;
  state.counters["pairs_per_particle"] = static_cast<double>(list.size()) / static_cast<double>(kN);
  state.counters["ns_per_particle"] = ns_per(state, static_cast<double>(kN));
}

// (c) History migration alone, as a rebuild does it: reserve, insert every non-zero
// history of the list by id pair, then look up every pair of the (same) list.
void BM_HistoryMigration(benchmark::State& state) {
  const Scene& s = scene();
  const VerletList& list = s.list;
  const Particles& p = s.particles;
  const std::size_t n = list.size();
  std::vector<std::int64_t> id_i(n), id_j(n);
  for (std::size_t c = 0; c < n; ++c) {
    id_i[c] = p.id[list.i[c]];
    id_j[c] = p.id[list.j[c]];
  }
  std::vector<double> found_x(n), found_y(n);
  TangentialHistoryMap map;
  for (auto _ : state) {
    map.clear_and_reserve(s.stored_histories);
    for (std::size_t c = 0; c < n; ++c)
      if (list.history_x[c] != 0.0 || list.history_y[c] != 0.0)
        map.insert(id_i[c], id_j[c], {list.history_x[c], list.history_y[c]});
    for (std::size_t c = 0; c < n; ++c) {
      const HistoryVector h = map.find(id_i[c], id_j[c]);
      found_x[c] = h.x;
      found_y[c] = h.y;
    }
    benchmark::DoNotOptimize(found_x.data());
    benchmark::DoNotOptimize(found_y.data());
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["stored_contacts"] = static_cast<double>(s.stored_histories);
  state.counters["pairs"] = static_cast<double>(n);
  state.counters["map_bytes_per_contact"] =
      static_cast<double>(map.bytes()) / static_cast<double>(s.stored_histories);
  state.counters["ns_per_contact"] = ns_per(state, static_cast<double>(s.stored_histories));
  state.counters["ns_per_pair"] = ns_per(state, static_cast<double>(n));
}

// (d) Per-particle sums of the force records in partner-id order; order:1 processes each
// block of 64 particles in the streamed step's order (by incident count), order:0 by index.
void BM_ReducePairForces(benchmark::State& state) {
  const Scene& s = scene();
  VerletList list = s.list;
  select_contact_kernel(KernelIsa::reference, true, Recording::none)(
      s.view(), list.view(), 0, list.size(), s.shifts, s.settings.law, s.box.dt(), nullptr);
  Particles p = s.particles;
  PairRecordView records = list.record_view();
  const std::vector<std::uint32_t> order = reduction_order(list.incident_start.data(), p.size());
  if (state.range(0) != 0) records.order = order.data();
  for (auto _ : state) {
    reduce_pair_forces(records, p.radius.data(), p.fx.data(), p.fy.data(), p.torque.data(), 0,
                       p.size());
    benchmark::DoNotOptimize(p.fx.data());
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["pairs_per_particle"] = static_cast<double>(list.size()) / static_cast<double>(kN);
  state.counters["ns_per_particle"] = ns_per(state, static_cast<double>(kN));
}

// (e) Half kick and drift over all particles (streaming; the values drift harmlessly).
void BM_HalfKick(benchmark::State& state) {
  Particles p = scene().particles;
  for (auto _ : state) {
    half_kick(0, p.size(), p.half_dt_over_mass.data(), p.half_dt_over_inertia.data(), p.fx.data(),
              p.fy.data(), p.torque.data(), p.vx.data(), p.vy.data(), p.omega.data());
    benchmark::DoNotOptimize(p.vx.data());
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["ns_per_particle"] = ns_per(state, static_cast<double>(kN));
}

void BM_Drift(benchmark::State& state) {
  Particles p = scene().particles;
  const double dt = scene().box.dt();
  for (auto _ : state) {
    drift(0, p.size(), dt, p.vx.data(), p.vy.data(), p.x.data(), p.y.data());
    benchmark::DoNotOptimize(p.x.data());
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["ns_per_particle"] = ns_per(state, static_cast<double>(kN));
}

void BM_KickDrift(benchmark::State& state) {
  const Scene& s = scene();
  Particles p = s.particles;
  SkinMaxima maxima;
  const DisplacementReference build{s.build_x.data(), s.build_y.data(), s.strain_since_build};
  for (auto _ : state) {
    kick_drift(0, p.size(), s.box.dt(), p.half_dt_over_mass.data(),
               p.half_dt_over_inertia.data(), p.fx.data(), p.fy.data(), p.torque.data(),
               p.vx.data(), p.vy.data(), p.omega.data(), p.x.data(), p.y.data(), build,
               DisplacementReference{}, maxima);
    benchmark::DoNotOptimize(maxima);
    benchmark::ClobberMemory();
  }
  report_scene(state);
  state.counters["ns_per_particle"] = ns_per(state, static_cast<double>(kN));
}

BENCHMARK(BM_NeighbourRebuild)->ArgName("sort")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_HistoryMigration)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ReducePairForces)->ArgName("order")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HalfKick)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Drift)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_KickDrift)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  // One contact-kernel benchmark per instruction set this CPU runs, plus the reference.
  for (KernelIsa isa :
       {KernelIsa::reference, KernelIsa::sse2, KernelIsa::avx2, KernelIsa::avx512}) {
    if (!isa_available(isa)) continue;
    for (bool rows : {false, true}) {
      if (rows && isa == KernelIsa::reference) continue;  // it reads the arrays
      const std::string name = std::string("BM_ContactKernel/isa:") + isa_name(isa) +
                               (rows ? "/load:rows" : "/load:gather");
      benchmark::RegisterBenchmark(name.c_str(), BM_ContactKernel, isa, rows)
          ->Unit(benchmark::kMicrosecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
