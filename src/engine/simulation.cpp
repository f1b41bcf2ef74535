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
      step_(start_step) {
  if (!(settings_.dt > 0.0)) throw std::invalid_argument("time step must be positive");
  require_stable_time_step(particles_, settings_.law, settings_.inertia, settings_.viscous_damping,
                           settings_.dt);
  particles_.update_integration_factors(settings_.dt, settings_.inertia);
  update_kernel_ = select_contact_kernel(settings_.kernel, true, Recording::none);
  particle_pass_ = select_particle_pass(settings_.kernel);
  setup_kernel_ = select_contact_kernel(settings_.kernel, false, Recording::none);
}

void Simulation::setup() {
  search_.invalidate();
  displacement_valid_ = false;
  NoHook none;
  evaluate_forces(none);
}

void Simulation::maybe_rebuild(std::int64_t geometry_step, std::int64_t state_step) {
  try {
    const bool rebuild = displacement_valid_
                             ? search_.needs_rebuild(displacement_, box_, geometry_step)
                             : search_.needs_rebuild(particles_, box_, geometry_step);
    displacement_valid_ = false;
    if (!rebuild) return;
    retire_near_list();  // the rebuild carries the histories over from list_
    near_.forget_reference();  // the rebuild wraps and may re-sort the particles
    // The rebuild zeroes the records (the next evaluation writes them) and renumbers the
    // pairs, so the near list's records are no longer to be copied over.
    records_behind_ = false;
    near_.note_build(geometry_step);
    const NeighbourSearch::WrapResult w = search_.rebuild(particles_, box_, geometry_step, list_);
    crossings_ += w.crossings;
    list_grouped_ = true;  // rebuild() groups by owner
    schedule_stale_ = true;
    rows_current_ = false;  // wrapped and possibly re-sorted
    wrap_energy_ += w.kinetic_energy_change;
  } catch (const NumericalInstability& e) {
    // The search knows the geometry's step; the user wants the step of the broken state.
    throw NumericalInstability(state_step, e.detail());
  }
}

ShiftTable Simulation::prepare_force_evaluation(std::int64_t state_step, bool prune) {
  maybe_rebuild(step_, state_step);
  refresh_kinematic_rows();
  const ShiftTable shifts = ShiftTable::make(box_.lx(), box_.ly(),
                                             search_.list_offset(box_, step_),
                                             box_.boundary_velocity());
  kernels_on_near_ = false;
  if (prune && settings_.neighbours.near_skin > 0.0) {
    maybe_prune(shifts);
    kernels_on_near_ = near_.active();
    if (kernels_on_near_ && newest_histories_ == NewestHistories::verlet_list) {
      near_.refresh_histories(list_);
      newest_histories_ = NewestHistories::both;
    }
  } else if (near_.active()) {
    // This evaluation runs on the whole list, which then holds the newest histories; the
    // near list stays valid (its check goes on) and takes them back before it runs again.
    sync_histories();
    newest_histories_ = NewestHistories::verlet_list;
  }
  return shifts;
}

void Simulation::maybe_prune(const ShiftTable& shifts) {
  const double near_skin = settings_.neighbours.near_skin;
  const bool measured = near_.active() && near_displacement_valid_;
  const bool expired =
      measured && near_.expired(near_displacement_, strain_since_prune(step_),
                                search_.build_state().max_radius, near_skin);
  near_displacement_valid_ = false;
  if (measured && !expired) return;
  const NeighbourSettings& nb = settings_.neighbours;
  if (expired) near_.note_expiry(step_ - near_pruned_at_, nb.near_min_lifetime);
  if (!near_.worth_pruning(near_skin, nb.skin, nb.near_min_lifetime)) {
    retire_near_list();
    return;
  }
  // Unless a build, a restore or a caller's access came between, the last prune's reference
  // positions are of these particles and show which of them moved fast.
  const bool renew = near_.has_reference();
  retire_near_list();  // list_ must hold the current histories
  ensure_owner_groups();
  near_.prune(list_, particles_, shifts, near_skin, search_.list_offset(box_, step_), box_.ly(),
              renew);
  newest_histories_ = NewestHistories::both;  // copied from list_
  near_pruned_at_ = step_;
  near_schedule_stale_ = true;
}

void Simulation::sync_verlet_list() const {
  sync_histories();
  if (!records_behind_) return;
  near_.write_back_records(list_);
  records_behind_ = false;
}

void Simulation::sync_histories() const {
  if (newest_histories_ != NewestHistories::near_list) return;
  near_.write_back_histories(list_);
  newest_histories_ = NewestHistories::both;
}

void Simulation::retire_near_list() {
  // The records are brought over only when asked for (verlet_list()): at N = 1M zeroing the
  // dropped pairs' records at every prune moved ~100 MB.
  sync_histories();
  newest_histories_ = NewestHistories::both;  // (the near list's, if older, are dropped)
  near_.deactivate();
  near_displacement_valid_ = false;
}

ParticleView Simulation::particle_view() const {
  const Particles& p = particles_;
  return ParticleView{p.x.data(),     p.y.data(),      p.vx.data(),   p.vy.data(),
                      p.omega.data(), p.radius.data(), p.mass.data(), kinematic_rows_.data()};
}

namespace {
// Particle chunks (chunked_sum.hpp holds the length, shared with the analyses).
constexpr std::int64_t kChunkParticles = static_cast<std::int64_t>(kParticleChunk);
// Particles per chunk of a streamed step: long enough for the hardware prefetcher's streams
// (2048 against 512: the same at N = 16384, -11 % at N = 1M, bench/RESULTS.md 4a), short
// enough that a chunk's records are still in L2 when its particles are reduced, and at most
// a sixteenth of a thread's share (down to 512) so that the balancer can move a thread's
// work in steps of a few per cent (stream_balance.hpp).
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
  const EngineSettings* settings;
  /// Pairs [begin, end) for (planned) thread `thread`.
  void operator()(int thread, std::size_t begin, std::size_t end) const {
    const ContactLaw& law = settings->law;
    if (!recorder) {
      kernel(particles, pairs, begin, end, *shifts, law, settings->dt, nullptr);
      return;
    }
    for (std::size_t b = begin; b < end; b += kRecordingBlock) {
      const std::size_t block_end = std::min(b + kRecordingBlock, end);
      KernelRecording record = recorder->open(b / kRecordingBlock, thread, block_end - b);
      kernel(particles, pairs, b, block_end, *shifts, law, settings->dt, &record);
      recorder->close(b / kRecordingBlock);
    }
  }
};
}  // namespace

ParticlePassArgs particle_pass_args(Particles& p, const VerletList& list, double* rows,
                                    const EngineSettings& settings) {
  ParticlePassArgs a;
  a.records = list.record_view();
  a.radius = p.radius.data();
  a.drag = settings.viscous_damping;
  a.dt = settings.dt;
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
  if (near_.active()) args.near_reference = near_.reference(strain_since_prune(geometry_step));
  return true;
}

double Simulation::strain_since_prune(std::int64_t geometry_step) const {
  return near_.strain_since_prune(search_.list_offset(box_, geometry_step), box_.ly());
}

void Simulation::kick_drift() {
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  std::vector<SkinMaxima>& per_chunk = chunk_maxima_;
  kinematic_rows_.resize(kKinematicRow * padded_size(p.size()));
  per_chunk.assign(static_cast<std::size_t>(chunks), SkinMaxima{});
  ParticlePassArgs args = particle_pass_args(particles_, list_, kinematic_rows_.data(), settings_);
  args.open = true;
  // The displacement is measured for the geometry of the coming force evaluation.
  const bool reference = set_skin_reference(args, step_);
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    particle_pass_(args, static_cast<std::size_t>(b), chunk_end(b, n),
                   per_chunk[static_cast<std::size_t>(k)]);
  }
  rows_current_ = true;
  take_maxima(per_chunk, reference);
}

void Simulation::take_maxima(const std::vector<SkinMaxima>& maxima, bool measured) {
  SkinMaxima all;
  for (const auto& m : maxima) all.merge(m);  // order-independent maxima
  displacement_ = all.list;
  displacement_valid_ = measured;
  near_displacement_ = all.near;
  near_displacement_valid_ = measured && near_.active();
}

void Simulation::compute_pair_records(BlockRecorder* recorder) {
  const ShiftTable shifts = prepare_force_evaluation(step_, false);
  const std::size_t npairs = list_.size();
  const std::size_t blocks = recording_blocks(npairs);
  const ContactKernelFn kernel =
      recorder ? select_contact_kernel(settings_.kernel, false, recorder->recording())
               : setup_kernel_;
  if (recorder) recorder->begin(blocks, omp_get_max_threads());
  const KernelCalls calls{kernel, recorder, particle_view(), list_.view(), &shifts, &settings_};
  const std::int64_t nblocks = static_cast<std::int64_t>(blocks);
  records_behind_ = false;  // the setup kernel writes every record of list_
#pragma omp parallel for schedule(static)
  for (std::int64_t b = 0; b < nblocks; ++b) {
    const std::size_t begin = static_cast<std::size_t>(b) * kRecordingBlock;
    calls(omp_get_thread_num(), begin, std::min(begin + kRecordingBlock, npairs));
  }
}

void Simulation::run_streamed(std::int64_t steps, BlockRecorder* last) {
  if (steps <= 0) return;
  if (!forces_valid_) setup();
  ensure_owner_groups();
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
  rows_current_ = false;
  forces_valid_ = true;
}

void Simulation::ensure_owner_groups() {
  if (list_grouped_) return;
  if (!list_.grouped_by_owner(particles_.size(), particles_.id.data()))
    list_.group_by_owner(particles_.size(), particles_.id.data());
  list_grouped_ = true;
  schedule_stale_ = true;
}

void Simulation::streamed_step(bool open_next, BlockRecorder* recorder) {
  // Positions of step n + 1; a recording step runs on the whole list (its records name
  // the Verlet list's pairs, and its sums come out the same however the list was pruned).
  const ShiftTable shifts = prepare_force_evaluation(step_ + 1, recorder == nullptr);
  Particles& p = particles_;
  const std::size_t n = p.size();
  const int threads = omp_get_max_threads();
  const std::size_t chunk = stream_chunk(n, threads), chunks_now = (n + chunk - 1) / chunk;
  if (balancer_.threads() != threads || balancer_.chunks() != chunks_now) {
    balancer_.reset(threads, chunks_now);
    schedule_stale_ = near_schedule_stale_ = true;
  }
  const bool near = kernels_on_near_;
  VerletList& list = active_list();
  StreamSchedule& plan = near ? near_schedule_ : schedule_;
  bool& stale = near ? near_schedule_stale_ : schedule_stale_;
  if (stale || plan.threads != threads || plan.particles != n) {
    // Kernel calls start at multiples of kRecordingBlock, so that a recording step's
    // blocks are never split between calls (nor threads).
    plan = make_stream_schedule(list, n, threads, chunk, kRecordingBlock, balancer_.split());
    stale = false;
  }
  const StreamSchedule& s = plan;
  const std::size_t chunks = s.chunks();

  ParticlePassArgs args = particle_pass_args(p, list, kinematic_rows_.data(), settings_);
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
      recorder ? select_contact_kernel(settings_.kernel, true, recorder->recording())
               : update_kernel_;
  if (recorder) recorder->begin(recording_blocks(list.size()), threads);
  // The schedule's pair ranges start at block boundaries (made with kRecordingBlock).
  const KernelCalls calls{kernel, recorder, particle_view(), list.view(), &shifts, &settings_};
  if (near) {
    newest_histories_ = NewestHistories::near_list;
    records_behind_ = true;
  } else {
    records_behind_ = false;  // the kernel writes every record of list_
  }
  auto own_chunks = [&](int t) {
    for (std::size_t k = s.chunk_begin[t]; k < s.chunk_begin[t + 1]; ++k) {
      calls(t, s.pair_begin[k], s.pair_begin[k + 1]);
      for (std::size_t r = s.run_begin[k]; r < s.run_begin[k + 1]; ++r)
        particle_pass_(args, s.runs[r].begin, s.runs[r].end, maxima[k]);
    }
  };
  auto deferred_runs = [&](int t) {
    for (std::size_t r = s.deferred_begin[t]; r < s.deferred_begin[t + 1]; ++r)
      particle_pass_(args, s.deferred[r].begin, s.deferred[r].end, maxima[chunks + t]);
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
  rows_current_ = open_next;
  take_maxima(maxima, open_next && reference);
  // A new split: same results, new plans.
  if (balancer_.end_step()) schedule_stale_ = near_schedule_stale_ = true;
}

void Simulation::refresh_kinematic_rows() {
  if (rows_current_) return;
  Particles& p = particles_;
  const std::int64_t n = static_cast<std::int64_t>(p.size());
  kinematic_rows_.resize(kKinematicRow * padded_size(p.size()));
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::int64_t b = k * kChunkParticles;
    pack_kinematic_rows(static_cast<std::size_t>(b), chunk_end(b, n), p.x.data(), p.y.data(),
                        p.vx.data(), p.vy.data(), kinematic_rows_.data());
  }
}

void Simulation::reduce() {
  const std::int64_t n = static_cast<std::int64_t>(particles_.size());
  const std::int64_t chunks = (n + kChunkParticles - 1) / kChunkParticles;
  ParticlePassArgs args = particle_pass_args(particles_, list_, kinematic_rows_.data(), settings_);
  args.reduce = true;
  args.kick_after_reduce = false;
  args.open = false;
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    SkinMaxima unused;
    const std::int64_t b = k * kChunkParticles;
    particle_pass_(args, static_cast<std::size_t>(b), chunk_end(b, n), unused);
  }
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
  sync_verlet_list();
  return Snapshot{particles_, list_, search_.build_state(), step_, crossings_, forces_valid_};
}

void Simulation::restore(Snapshot s) {
  particles_ = std::move(s.particles);
  particles_.update_integration_factors(settings_.dt, settings_.inertia);
  near_.deactivate();  // pruned from the list being replaced
  near_.forget_reference();
  newest_histories_ = NewestHistories::both;
  records_behind_ = false;
  near_displacement_valid_ = false;
  list_ = std::move(s.list);
  list_.update_pair_constants(particles_.mass.data(), particles_.radius.data());
  list_grouped_ = false;  // a list from an older version may be grouped differently
  search_.set_build_state(std::move(s.build));
  step_ = s.step;
  crossings_ = s.crossings;
  forces_valid_ = s.forces_valid;
}

}  // namespace dstmd
