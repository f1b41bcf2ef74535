// The engine: owns the particle store, the box, the Verlet list and the tangential history,
// and advances them by velocity-Verlet steps exactly as LAMMPS fix nve/sphere +
// gran/hooke/history + fix deform xy erate remap v (SPEC.md sections 1-3).
//
// One step() (ARCHITECTURE.md), three passes:
//   1. half kick + drift + non-affine displacement maxima          (per particle)
//   2. [rebuild: wrap, re-sort, list, history migration] + contact kernel (per pair)
//   3. per-particle reduction + half kick                          (per particle)
// run(k) does the same operations streamed: after the rebuild check, one pass per step in
// which passes 2, 3 and the next step's pass 1 follow each other chunk by chunk
// (stream_schedule.hpp). The forces of step n see the offset s(n-1): LAMMPS sets the tilt
// at the end of a step.
#pragma once

#include <omp.h>

#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include <dstmd/kernels/dispatch.hpp>
#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>
#include <dstmd/core/contact_law.hpp>
#include <dstmd/kernels/particle/kinematic_rows.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/neighbour/near_list.hpp>
#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/kernels/particle/pair_force_reduction.hpp>
#include <dstmd/kernels/particle/particle_pass.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/engine/stream_balance.hpp>
#include <dstmd/engine/stream_schedule.hpp>
#include <dstmd/kernels/particle/velocity_verlet.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

namespace dstmd {

struct EngineSettings {
  ContactLaw law;
  InertiaShape inertia = InertiaShape::disc;
  double dt = 0.05;
  NeighbourSettings neighbours;
  /// Drag f -= viscous_damping * v on every particle (LAMMPS fix viscous), applied after
  /// the contact forces; 0 for shear runs, used by packing preparation.
  double viscous_damping = 0.0;
  /// Contact kernel: automatic picks the widest vector kernel the CPU runs; reference is the
  /// scalar kernel in LAMMPS's operation order (bitwise LAMMPS arithmetic).
  KernelIsa kernel = KernelIsa::automatic;
};

/// The arrays of p and list (and the kinematic rows) wired into a particle pass, with the
/// settings' dt and drag; which parts run (reduce, open) and the skin reference are left
/// to the caller.
ParticlePassArgs particle_pass_args(Particles& p, const VerletList& list, double* rows,
                                    const EngineSettings& settings);

/// A hook "observes in the kernel" when the recording kernel can write its measurements
/// directly (Recording::observations, kernels/contact_observables.hpp) instead of a sample
/// per contact. It provides, besides contact(s) / separation(s):
///   void ensure_fresh() const;  // throws if it cannot take an evaluation (before any work)
///   void begin_kernel_observation(std::size_t chunks, int threads);   // serial, before
///   ObservationTarget open_chunk(std::size_t chunk, int thread, std::size_t pairs);
///   void close_chunk(std::size_t chunk);            // concurrent across chunks, per thread
///   void end_kernel_observation();                                    // serial, after
/// GlobalObservablesHook (src/observables.hpp) is one.
template <class Hook, class = void>
struct observes_in_kernel : std::false_type {};
template <class Hook>
struct observes_in_kernel<
    Hook, std::void_t<decltype(std::declval<Hook&>().begin_kernel_observation(std::size_t{}, 0))>>
    : std::true_type {};

/// How a hooked force evaluation records, block by block (kRecordingBlock pairs): what the
/// kernel records, and where each block writes. Simulation makes one from the hook
/// (HookRecorder below); begin() comes after any list rebuild, open() / close() around
/// each block's kernel call on the thread that runs it.
class BlockRecorder {
 public:
  virtual Recording recording() const = 0;
  virtual void begin(std::size_t blocks, int threads) = 0;
  virtual KernelRecording open(std::size_t block, int thread, std::size_t pairs) = 0;
  virtual void close(std::size_t block) = 0;

 protected:
  ~BlockRecorder() = default;
};

/// A hook that observes in the kernel gets the kernel's observations; any other hook gets
/// every contact's sample, replayed in block order by finish().
template <class Hook>
class HookRecorder final : public BlockRecorder {
 public:
  HookRecorder(Hook& hook, std::vector<ContactSampleBuffer>& samples)
      : hook_(hook), samples_(samples) {
    if constexpr (kInKernel) hook_.ensure_fresh();  // before the step changes anything
  }
  Recording recording() const override {
    return kInKernel ? Recording::observations : Recording::samples;
  }
  void begin(std::size_t blocks, int threads) override {
    blocks_ = blocks;
    if constexpr (kInKernel) {
      hook_.begin_kernel_observation(blocks, threads);
    } else if (samples_.size() < blocks) {
      samples_.resize(blocks);
    }
  }
  KernelRecording open(std::size_t block, int thread, std::size_t pairs) override {
    KernelRecording r;
    if constexpr (kInKernel) {
      r.observations = hook_.open_chunk(block, thread, pairs);
    } else {
      r.samples = &samples_[block];
      r.samples->prepare(pairs);
    }
    return r;
  }
  void close(std::size_t block) override {
    if constexpr (kInKernel) hook_.close_chunk(block);
  }
  /// After the evaluation: the hook's results are complete.
  void finish() {
    if constexpr (kInKernel) {
      hook_.end_kernel_observation();
    } else {
      for (std::size_t b = 0; b < blocks_; ++b) samples_[b].replay(hook_);
    }
  }

 private:
  static constexpr bool kInKernel = observes_in_kernel<Hook>::value;
  Hook& hook_;
  std::vector<ContactSampleBuffer>& samples_;
  std::size_t blocks_ = 0;
};

class Simulation {
 public:
  /// The box gives Lx, Ly, the shear rate, dt and the offset s(n) of every step n; the run
  /// starts at step `start_step` (the LAMMPS timestep of the initial state). Throws
  /// std::invalid_argument for a dt at or above the velocity-Verlet stability limit of one
  /// contact between the two lightest particles (time_step_stability.hpp).
  ///
  /// Every step checks its state: a step that finds a blown-up integration (a particle
  /// moved half a box side since the list build, or a coordinate is not finite) throws
  /// NumericalInstability naming the step; the state is then not usable.
  Simulation(Particles particles, LeesEdwardsBox box, EngineSettings settings,
             std::int64_t start_step = 0);

  /// LAMMPS's run setup: build the list and evaluate forces without updating the history.
  /// Called by step() if the forces are not valid; call it explicitly to see step-0 forces.
  void setup();

  /// One velocity-Verlet step. The hook sees every touching contact of this step's force
  /// evaluation (positions of the new step, half-step velocities). Same as run(1, hook).
  template <class Hook>
  void step(Hook& hook) {
    run(1, hook);
  }
  void step() { run(1); }
  /// `steps` plain steps (no hook): bitwise the same as calling step() that many times,
  /// each step streamed in one pass (stream_schedule.hpp).
  void run(std::int64_t steps) { run_streamed(steps, nullptr); }
  /// `steps` steps of which the last is hooked: bitwise the same as run(steps - 1) then
  /// step(hook), without the passes over memory that the break between them would cost
  /// (the sampled step is streamed and fused with the steps before it).
  template <class Hook>
  void run(std::int64_t steps, Hook& hook) {
    if constexpr (!Hook::enabled) {
      run(steps);
    } else {
      if (steps <= 0) return;
      HookRecorder<Hook> recorder(hook, samples_);
      run_streamed(steps, &recorder);
      recorder.finish();
    }
  }

  /// Re-evaluate forces at the current state without touching the history, with a hook
  /// (for analyses at the current step). The stored forces are overwritten with equal values
  /// only if the history needs no Coulomb reset; use with care inside a run.
  template <class Hook>
  void evaluate_forces_without_history_update(Hook& hook) {
    evaluate_forces(hook);
  }

  const Particles& particles() const { return particles_; }
  /// Mutable access invalidates the forces and the list: the next step runs setup again.
  /// The tangential histories are keyed by particle id at the first call (before the
  /// caller's changes), so the caller may move, reorder, add or remove particles (ids stay
  /// unique); contacts between particles that remain keep their history.
  Particles& mutable_particles() {
    forces_valid_ = false;
    retire_near_list();
    near_.forget_reference();
    search_.keep_histories_by_id(particles_, list_);
    return particles_;
  }
  const LeesEdwardsBox& box() const { return box_; }
  const EngineSettings& settings() const { return settings_; }
  /// The whole Verlet list, with the histories and force records of the last evaluation
  /// (brought up to date from the near list the kernels ran on, if they did: so not to be
  /// called concurrently with another call on the same Simulation).
  const VerletList& verlet_list() const {
    sync_verlet_list();
    return list_;
  }
  /// Mutable access: the next run() checks the owner grouping of the pairs (and regroups).
  VerletList& mutable_verlet_list() {
    sync_verlet_list();
    retire_near_list();
    list_grouped_ = false;
    return list_;
  }
  /// The near list (near_list.hpp): active while the kernels run on it.
  const NearList& near_list() const { return near_; }
  /// The streamed step's split of particle chunks between threads (stream_balance.hpp).
  const StreamBalancer& stream_balancer() const { return balancer_; }
  const NeighbourSearch& neighbour_search() const { return search_; }
  /// Number of completed steps (the LAMMPS timestep).
  std::int64_t step_count() const { return step_; }
  bool forces_valid() const { return forces_valid_; }
  /// Offset used by the force evaluation of the state at hand (the one-step tilt lag).
  double geometry_offset() const { return box_.offset(step_ - (forces_valid_ ? 1 : 0)); }
  /// Scale the box and all positions affinely by (fx, fy) (LAMMPS fix deform remap x),
  /// keeping the shear rate; invalidates the list and the forces. For compression.
  void rescale_box(double factor_x, double factor_y);
  /// Replace the shear rate from the current step on (the offset stays continuous: the
  /// new box starts at the current offset). Invalidates forces (a new setup follows).
  void set_shear_rate(double rate);

  /// Total y-boundary crossings wrapped so far.
  std::int64_t boundary_crossings() const { return crossings_; }
  /// Sum of the lab-frame kinetic-energy jumps of wrapped particles (vx -/+ rate Ly): part
  /// of the work done by the boundary in an energy balance. Not checkpointed.
  double wrap_kinetic_energy() const { return wrap_energy_; }

  /// Everything needed to continue bit for bit (the checkpoint's content).
  struct Snapshot {
    Particles particles;
    VerletList list;
    NeighbourSearch::BuildState build;
    std::int64_t step = 0;
    std::int64_t crossings = 0;
    bool forces_valid = false;
  };
  Snapshot snapshot() const;
  void restore(Snapshot s);

 private:
  /// Contact forces for the current positions without a history update and without a
  /// kick (LAMMPS's setup evaluation; analyses at the current state). Steps go through
  /// run_streamed().
  template <class Hook>
  void evaluate_forces(Hook& hook);
  /// Rebuild if due, then the setup kernel (no history update) over all pairs: the per-pair
  /// records, and with a recorder the hook's recording, block by block.
  void compute_pair_records(BlockRecorder* recorder);
  /// `steps` streamed steps; the last one records through `last` if not null.
  void run_streamed(std::int64_t steps, BlockRecorder* last);
  /// Rebuild if due. Throws NumericalInstability naming `state_step` (the step whose
  /// positions are checked) when the skin check or the wrap finds a blown-up state.
  void maybe_rebuild(std::int64_t geometry_step, std::int64_t state_step);
  /// Before the kernel runs: rebuild if due, refresh stale rows; the image shifts of the
  /// geometry (that of step n for the evaluation made during step n + 1, whose positions
  /// are those of `state_step` = n + 1).
  /// With `prune`, the kernels may run on the near list; without (a recording or setup
  /// evaluation), on the Verlet list, with the near list kept for the next plain step.
  ShiftTable prepare_force_evaluation(std::int64_t state_step, bool prune);
  ParticleView particle_view() const;
  /// First half of a step: opening half kick, drift, skin measurement, kinematic rows.
  void kick_drift();
  /// Point the pass's skin measurement at the build positions, with the strain since the
  /// build at `geometry_step`; false (no measurement) if there is no build for these
  /// particles.
  /// The near list's reference too while it is active.
  bool set_skin_reference(ParticlePassArgs& args, std::int64_t geometry_step) const;
  /// Strain between the near list's prune and the geometry of `geometry_step`.
  double strain_since_prune(std::int64_t geometry_step) const;
  /// Keep a pass's maxima (merged over its chunks) for the next skin checks; `measured`:
  /// the pass measured against the current references.
  void take_maxima(const std::vector<SkinMaxima>& maxima, bool measured);
  /// The per-particle reduction of the records, without a kick (evaluate_forces).
  void reduce();
  void refresh_kinematic_rows();
  /// One step of run(): rebuild if due, then kernel + reduction + closing kick, and if
  /// open_next the next step's opening kick + drift + rows, streamed chunk by chunk; the
  /// kernel records through `recorder` if not null.
  void streamed_step(bool open_next, BlockRecorder* recorder);
  /// Regroup the list by owner if it is not (after restore() or mutable access).
  void ensure_owner_groups();
  /// Before a force evaluation on the near list: prune it again if it is not active or its
  /// check fires (near_list.hpp).
  void maybe_prune(const ShiftTable& shifts);
  /// The list the kernels run on: the near list if active, else the Verlet list.
  VerletList& active_list() { return kernels_on_near_ ? near_.list() : list_; }
  /// Copy the near list's histories and records into the Verlet list if it is behind.
  void sync_verlet_list() const;
  void sync_histories() const;
  /// Sync, then run the kernels on the Verlet list until the next prune.
  void retire_near_list();

  Particles particles_;
  LeesEdwardsBox box_;
  EngineSettings settings_;
  NeighbourSearch search_;
  // The Verlet list; mutable for verlet_list() const, which brings its histories and
  // records up to date from the near list (sync_verlet_list).
  mutable VerletList list_;
  NearList near_;              ///< pruned from list_ between builds (near_list.hpp)
  /// Which list holds the newest tangential histories while the near list is active: the
  /// near list after the kernels ran on it, the Verlet list after an evaluation on the
  /// whole list (a sampled step), both after a copy either way.
  enum class NewestHistories { both, near_list, verlet_list };
  mutable NewestHistories newest_histories_ = NewestHistories::both;
  /// The kernels ran on near_ since its records were last copied into list_.
  mutable bool records_behind_ = false;
  DisplacementMaxima near_displacement_;  ///< against the near list's reference
  bool near_displacement_valid_ = false;
  std::int64_t near_pruned_at_ = 0;  ///< step of the last prune (for its lifetime)
  bool kernels_on_near_ = false;       ///< this evaluation runs on near_ (set when prepared)
  ContactKernelFn update_kernel_ = nullptr, setup_kernel_ = nullptr;
  ParticlePassFn particle_pass_ = nullptr;  ///< per-particle passes for the kernel's ISA
  DisplacementMaxima displacement_;         ///< measured by kick_drift() for the rebuild decision
  std::vector<SkinMaxima> chunk_maxima_;    ///< per-chunk scratch of the passes
  bool displacement_valid_ = false;
  // (x, y, vx, vy) rows for the vector kernels (kinematic_rows.hpp), written by
  // kick_drift() and, when stale, before a force evaluation.
  aligned_vector<double> kinematic_rows_;
  bool rows_current_ = false;  ///< rows match the arrays; cleared after every evaluation
  std::vector<ContactSampleBuffer> samples_;  ///< one per recording block, at sampling steps
  bool list_grouped_ = true;                  ///< list_ known to be grouped by owner
  bool schedule_stale_ = true;                ///< list_ changed since schedule_ was made
  StreamSchedule schedule_;                   ///< of list_, for schedule_.threads threads
  bool near_schedule_stale_ = true;           ///< the same for the near list
  StreamSchedule near_schedule_;
  StreamBalancer balancer_;                   ///< the schedule's split of chunks by thread
  std::int64_t step_ = 0;
  std::int64_t crossings_ = 0;
  double wrap_energy_ = 0.0;
  bool forces_valid_ = false;
};

// ---------------------------------------------------------------------------------------

template <class Hook>
void Simulation::evaluate_forces(Hook& hook) {
  if constexpr (Hook::enabled) {
    HookRecorder<Hook> recorder(hook, samples_);
    compute_pair_records(&recorder);
    recorder.finish();
  } else {
    compute_pair_records(nullptr);
  }
  reduce();
  rows_current_ = false;  // the kick changed v; and callers may edit the particles next
  forces_valid_ = true;
}

}  // namespace dstmd
