#include <dstmd/engine/simulation.hpp>

#include <omp.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include <dstmd/core/chunked_sum.hpp>
#include <dstmd/engine/time_step_stability.hpp>

namespace dstmd {

Simulation::Simulation(Particles particles, LeesEdwardsBox box, EngineSettings settings,
                       std::int64_t start_step)
    : particles_(std::move(particles)),
      box_(box),
      settings_(settings),
      search_(settings.neighbours),
      lists_(settings.neighbours),
      step_(start_step) {
  if (!(box_.dt() > 0.0)) throw std::invalid_argument("time step must be positive");
  require_stable_time_step(particles_, settings_.law, settings_.inertia, settings_.viscous_damping,
                           box_.dt());
  particles_.update_integration_factors(box_.dt(), settings_.inertia);
  kernels_ = select_kernels(settings_.kernel);
}

void Simulation::setup() {
  search_.invalidate();
  displacement_.reset();
  NoHook none;
  evaluate_forces(none);
}

void Simulation::maybe_rebuild(std::int64_t geometry_step, std::int64_t state_step) {
  try {
    const bool rebuild = displacement_
                             ? search_.needs_rebuild(*displacement_, box_, geometry_step)
                             : search_.needs_rebuild(particles_, box_, geometry_step);
    displacement_.reset();
    if (!rebuild) return;
    NeighbourSearch::WrapResult w;
    lists_.rebuild(geometry_step, [&](VerletList& list) {
      w = search_.rebuild(particles_, box_, geometry_step, list);
    });
    crossings_ += w.crossings;
    rows_.mark_stale();  // wrapped and possibly re-sorted
    wrap_energy_ += w.kinetic_energy_change;
  } catch (const NumericalInstability& e) {
    // The search knows the geometry's step; the user wants the step of the broken state.
    throw NumericalInstability(state_step, e.detail());
  }
}

Simulation::Evaluation Simulation::prepare_force_evaluation(std::int64_t state_step, bool prune) {
  maybe_rebuild(step_, state_step);
  rows_.refresh(particles_);
  const double offset = search_.list_offset(box_, step_);
  const ShiftTable shifts =
      ShiftTable::make(box_.lx(), box_.ly(), offset, box_.boundary_velocity());
  PairLists::Geometry g;
  g.shifts = &shifts;
  g.offset = offset;
  g.ly = box_.ly();
  g.max_radius = search_.build_state().max_radius;
  g.step = step_;
  return Evaluation{shifts, lists_.prepare_evaluation(particles_, g, prune)};
}

ParticleView Simulation::particle_view() const {
  const Particles& p = particles_;
  return ParticleView{p.x.data(),     p.y.data(),      p.vx.data(),   p.vy.data(),
                      p.omega.data(), p.radius.data(), p.mass.data(), rows_.data()};
}

namespace {
// Particle chunks (chunked_sum.hpp holds the length, shared with the analyses).
constexpr std::int64_t kChunkParticles = static_cast<std::int64_t>(kParticleChunk);
// Particles per chunk of a streamed step: long enough for the hardware prefetcher's streams,
// short enough that a chunk's records are still in L2 when its
// particles are reduced, and at most a sixteenth of a thread's share (down to 512) so that
// the balancer can move a thread's work in small steps (stream_balance.hpp).
std::size_t stream_chunk(std::size_t n, int threads) {
  std::size_t chunk = 2048;
  while (chunk > 512 && chunk * 16 * static_cast<std::size_t>(threads) > n) chunk /= 2;
  return chunk;
}
std::size_t chunk_end(std::int64_t b, std::int64_t n) {
  return static_cast<std::size_t>(b + kChunkParticles < n ? b + kChunkParticles : n);
}

/// One force evaluation's kernel calls: the plain kernel, or with a recorder the recording
/// kernel block by block (ranges then start at block boundaries), each block opened and
/// closed on the thread that runs it.
struct KernelCalls {
  ContactKernelFn kernel;
  BlockRecorder* recorder;
  ParticleView particles;
  PairView pairs;
  const ShiftTable* shifts;
  const ContactLaw* law;
  double dt;
  /// Pairs [begin, end) for (planned) thread `thread`.
  void operator()(int thread, std::size_t begin, std::size_t end) const {
    if (!recorder) {
      kernel(particles, pairs, begin, end, *shifts, *law, dt, nullptr);
      return;
    }
    for (std::size_t b = begin; b < end; b += kRecordingBlock) {
      const std::size_t block_end = std::min(b + kRecordingBlock, end);
      KernelRecording record = recorder->open(b / kRecordingBlock, thread, block_end - b);
      kernel(particles, pairs, b, block_end, *shifts, *law, dt, &record);
      recorder->close(b / kRecordingBlock);
    }
  }
};
}  // namespace

ParticlePassArgs particle_pass_args(Particles& p, const PairRecordView& records, double* rows,
                                    double dt, double viscous_damping) {
  ParticlePassArgs a;
  a.records = records;
  a.radius = p.radius.data();
  a.drag = viscous_damping;
  a.dt = dt;
  a.half_dt_over_mass = p.half_dt_over_mass.data();
  a.half_dt_over_inertia = p.half_dt_over_inertia.data();
  a.fx = p.fx.data();
  a.fy = p.fy.data();
  a.torque = p.torque.data();
  a.vx = p.vx.data();
  a.vy = p.vy.data();
  a.omega = p.omega.data();
  a.x = p.x.data();
  a.y = p.y.data();
  a.rows = rows;
  return a;
}

bool Simulation::set_skin_reference(ParticlePassArgs& args, std::int64_t geometry_step) const {
  const NeighbourSearch::BuildState& build = search_.build_state();
  const bool reference = build.built && build.x.size() == particles_.size();
  args.list_reference = DisplacementReference{};
  args.near_reference = DisplacementReference{};
  if (!reference) return false;
  args.list_reference = DisplacementReference{build.x.data(), build.y.data(),
                                              search_.strain_since_build(box_, geometry_step)};
  args.near_reference = lists_.near_reference(search_.list_offset(box_, geometry_step), box_.ly());
  return true;
}

void Simulation::kick_drift() {
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  std::vector<SkinMaxima>& per_chunk = chunk_maxima_;
  double* rows = rows_.resize(p.size());
  per_chunk.assign(static_cast<std::size_t>(chunks), SkinMaxima{});
  // An opening pass reads no records.
  ParticlePassArgs args =
      particle_pass_args(particles_, PairRecordView{}, rows, box_.dt(), settings_.viscous_damping);
  args.open = true;
  // The displacement is measured for the geometry of the coming force evaluation.
  const bool reference = set_skin_reference(args, step_);
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    kernels_.particle_pass(args, static_cast<std::size_t>(b), chunk_end(b, n),
                           per_chunk[static_cast<std::size_t>(k)]);
  }
  rows_.mark_current();
  take_maxima(per_chunk, reference);
}

void Simulation::take_maxima(const std::vector<SkinMaxima>& maxima, bool measured) {
  SkinMaxima all;
  for (const auto& m : maxima) all.merge(m);  // order-independent maxima
  if (measured)
    displacement_ = all.list;
  else
    displacement_.reset();
  lists_.take_near_maxima(all.near, measured);
}

void Simulation::compute_pair_records(BlockRecorder* recorder) {
  const Evaluation e = prepare_force_evaluation(step_, false);
  VerletList& list = e.target.list();  // the Verlet list (not pruned)
  const std::size_t npairs = list.size();
  const std::size_t blocks = recording_blocks(npairs);
  const ContactKernelFn kernel =
      recorder ? kernels_.contact(false, recorder->recording()) : kernels_.setup;
  if (recorder) recorder->begin(blocks, omp_get_max_threads());
  const KernelCalls calls{kernel,    recorder,          particle_view(), list.view(),
                          &e.shifts, &settings_.law, box_.dt()};
  const std::int64_t nblocks = static_cast<std::int64_t>(blocks);
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < nblocks; ++b) {
    const std::size_t begin = static_cast<std::size_t>(b) * kRecordingBlock;
    calls(omp_get_thread_num(), begin, std::min(begin + kRecordingBlock, npairs));
  }
}

void Simulation::run_streamed(std::int64_t steps, BlockRecorder* last) {
  if (steps <= 0) return;
  if (!forces_valid_) setup();
  lists_.ensure_owner_groups(particles_);
  // Streamed (stream_schedule.hpp): each step is one pass in which the kernel, the
  // reduction, the closing half kick and the next step's opening half kick + drift + rows
  // follow each other chunk by chunk; the last step closes normally and leaves the complete
  // state. The same operations per pair and per particle as step(), in the same order.
  kick_drift();
  forces_valid_ = false;
  for (std::int64_t k = 0; k < steps; ++k) {
    streamed_step(k + 1 < steps, k + 1 < steps ? nullptr : last);
    ++step_;
  }
  rows_.mark_stale();
  forces_valid_ = true;
}

void Simulation::streamed_step(bool open_next, BlockRecorder* recorder) {
  // Positions of step n + 1; a recording step runs on the whole list (its records name
  // the Verlet list's pairs, and its sums come out the same however the list was pruned).
  const Evaluation e = prepare_force_evaluation(step_ + 1, recorder == nullptr);
  Particles& p = particles_;
  const std::size_t n = p.size();
  const int threads = omp_get_max_threads();
  const std::size_t chunk = stream_chunk(n, threads), chunks_now = (n + chunk - 1) / chunk;
  if (balancer_.threads() != threads || balancer_.chunks() != chunks_now) {
    balancer_.reset(threads, chunks_now);
    lists_.invalidate_schedules();
  }
  VerletList& list = e.target.list();
  // Kernel calls start at multiples of kRecordingBlock, so that a recording step's blocks
  // are never split between calls (nor threads).
  const StreamSchedule& s = e.target.schedule(n, threads, chunk, kRecordingBlock, balancer_.split());
  const std::size_t chunks = s.chunks();

  ParticlePassArgs args = particle_pass_args(p, list.record_view(), rows_.data(), box_.dt(),
                                             settings_.viscous_damping);
  args.records.order = s.reduction_order.data();
  args.reduce = true;
  args.kick_after_reduce = true;
  args.open = open_next;
  // The opening drift belongs to the next step: its displacement is measured for the
  // geometry of the next force evaluation.
  const bool reference = set_skin_reference(args, step_ + 1);
  // One slot per chunk, then one per thread for its deferred runs.
  std::vector<SkinMaxima>& maxima = chunk_maxima_;
  maxima.assign(chunks + static_cast<std::size_t>(threads), SkinMaxima{});

  const ContactKernelFn kernel =
      recorder ? kernels_.contact(true, recorder->recording()) : kernels_.update;
  if (recorder) recorder->begin(recording_blocks(list.size()), threads);
  // The schedule's pair ranges start at block boundaries (made with kRecordingBlock).
  const KernelCalls calls{kernel,    recorder,          particle_view(), list.view(),
                          &e.shifts, &settings_.law, box_.dt()};
  auto own_chunks = [&](int t) {
    for (std::size_t k = s.chunk_begin[t]; k < s.chunk_begin[t + 1]; ++k) {
      calls(t, s.pair_begin[k], s.pair_begin[k + 1]);
      for (std::size_t r = s.run_begin[k]; r < s.run_begin[k + 1]; ++r)
        kernels_.particle_pass(args, s.runs[r].begin, s.runs[r].end, maxima[k]);
    }
  };
  auto deferred_runs = [&](int t) {
    for (std::size_t r = s.deferred_begin[t]; r < s.deferred_begin[t + 1]; ++r)
      kernels_.particle_pass(args, s.deferred[r].begin, s.deferred[r].end, maxima[chunks + t]);
  };
#pragma omp parallel num_threads(threads)
  {
    if (omp_get_num_threads() == threads) {
      const int t = omp_get_thread_num();
      const double start = omp_get_wtime();
      own_chunks(t);
      // Only the part before the barrier can be balanced by moving chunks: the deferred
      // runs after it are shared out evenly by the schedule.
      balancer_.record(t, omp_get_wtime() - start);
#pragma omp barrier
      deferred_runs(t);
    } else {
      // A smaller team than planned (OpenMP may give fewer threads): one thread runs the
      // plan in an order that keeps its dependencies (all kernels before any deferred run).
#pragma omp master
      {
        for (int t = 0; t < threads; ++t) own_chunks(t);
        for (int t = 0; t < threads; ++t) deferred_runs(t);
      }
    }
  }
  if (open_next)
    rows_.mark_current();
  else
    rows_.mark_stale();  // the closing kick changed v
  take_maxima(maxima, open_next && reference);
  // A new split: same results, new plans.
  if (balancer_.end_step()) lists_.invalidate_schedules();
}

void Simulation::KinematicRowStore::refresh(const Particles& p) {
  if (current_) return;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  double* rows = resize(p.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    pack_kinematic_rows(static_cast<std::size_t>(b), chunk_end(b, n), p.x.data(), p.y.data(),
                        p.vx.data(), p.vy.data(), rows);
  }
  current_ = true;
}

void Simulation::reduce() {
  const std::int64_t n = static_cast<std::int64_t>(particles_.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  // After the setup evaluation on the whole list (checked: it holds the newest records).
  const VerletList& list = std::as_const(lists_).verlet_list();
  ParticlePassArgs args = particle_pass_args(particles_, list.record_view(), rows_.data(),
                                             box_.dt(), settings_.viscous_damping);
  args.reduce = true;
  args.kick_after_reduce = false;
  args.open = false;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    SkinMaxima unused;
    const std::int64_t b = k * kChunkParticles;
    kernels_.particle_pass(args, static_cast<std::size_t>(b), chunk_end(b, n), unused);
  }
}

Simulation::KeptState Simulation::keep_state() {
  KeptState k;
  k.pairs = lists_.keep_evaluation();
  k.fx = particles_.fx;
  k.fy = particles_.fy;
  k.torque = particles_.torque;
  k.displacement = displacement_;
  return k;
}

void Simulation::restore_state(const KeptState& k) {
  lists_.restore_evaluation(k.pairs);
  particles_.fx = k.fx;
  particles_.fy = k.fy;
  particles_.torque = k.torque;
  displacement_ = k.displacement;
}

void Simulation::rescale_box(double factor_x, double factor_y) {
  for (std::size_t a = 0; a < particles_.size(); ++a) {
    particles_.x[a] *= factor_x;
    particles_.y[a] *= factor_y;
  }
  box_ = box_.scaled(factor_x, factor_y, step_);
  search_.invalidate();
  forces_valid_ = false;
}

void Simulation::set_shear_rate(double rate) {
  box_ = box_.with_shear_rate(rate, step_);
  search_.invalidate();
  forces_valid_ = false;
}

Simulation::Snapshot Simulation::snapshot() const {
  return Snapshot{particles_,         lists_.verlet_list_copy(), search_.build_state(), step_,
                  crossings_, forces_valid_};
}

void Simulation::restore(Snapshot s) {
  particles_ = std::move(s.particles);
  particles_.update_integration_factors(box_.dt(), settings_.inertia);
  lists_.restore(std::move(s.list), particles_);
  search_.set_build_state(std::move(s.build));
  step_ = s.step;
  crossings_ = s.crossings;
  forces_valid_ = s.forces_valid;
}

}  // namespace dstmd
