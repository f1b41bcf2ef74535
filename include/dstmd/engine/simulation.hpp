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
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include <dstmd/core/aligned_vector.hpp>
#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/engine/hook_composition.hpp>
#include <dstmd/engine/pair_lists.hpp>
#include <dstmd/engine/stream_balance.hpp>
#include <dstmd/engine/stream_schedule.hpp>
#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>
#include <dstmd/kernels/dispatch.hpp>
#include <dstmd/kernels/particle/kinematic_rows.hpp>
#include <dstmd/kernels/particle/pair_force_reduction.hpp>
#include <dstmd/kernels/particle/particle_pass.hpp>
#include <dstmd/kernels/particle/velocity_verlet.hpp>
#include <dstmd/neighbour/near_list.hpp>
#include <dstmd/neighbour/neighbour_search.hpp>
#include <dstmd/neighbour/verlet_list.hpp>

namespace dstmd {

/// How the engine computes: contact law, inertia, neighbour lists, drag, kernels. The time
/// step is not here: the box owns it (LeesEdwardsBox::dt maps steps to time and offset).
struct EngineSettings {
  ContactLaw law;
  InertiaShape inertia = InertiaShape::disc;
  NeighbourSettings neighbours;
  /// Drag f -= viscous_damping * v on every particle (LAMMPS fix viscous), applied after
  /// the contact forces; 0 for shear runs, used by packing preparation.
  double viscous_damping = 0.0;
  /// Contact kernel: automatic picks the widest vector kernel the CPU runs; reference is the
  /// scalar kernel in LAMMPS's operation order (bitwise LAMMPS arithmetic).
  KernelIsa kernel = KernelIsa::automatic;
};

/// The arrays of p, a list's records (and the kinematic rows) wired into a particle pass,
/// with the time step and the drag; which parts run (reduce, open) and the skin reference
/// are left to the caller.
ParticlePassArgs particle_pass_args(Particles& p, const PairRecordView& records, double* rows,
                                    double dt, double viscous_damping);

/// A hook "observes in the kernel" when the recording kernel can write its measurements
/// directly (Recording::observations, kernels/recording/contact_observables.hpp) instead of a sample
/// per contact. It provides, besides contact(s) / separation(s):
///   void ensure_fresh() const;  // throws if it cannot take an evaluation (before any work)
///   void begin_kernel_observation(std::size_t chunks, int threads);   // serial, before
///   ObservationTarget open_chunk(std::size_t chunk, int thread, std::size_t pairs);
///   void close_chunk(std::size_t chunk);            // concurrent across chunks, per thread
///   void end_kernel_observation();                                    // serial, after
/// GlobalObservablesHook (analysis/observables.hpp) is one.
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
/// every contact's sample, replayed in block order by finish(). A hook that takes the box of
/// the evaluation (takes_evaluation_box, hook_composition.hpp) gets it before the kernel.
template <class Hook>
class HookRecorder final : public BlockRecorder {
 public:
  HookRecorder(Hook& hook, std::vector<ContactSampleBuffer>& samples, const LeesEdwardsBox& box)
      : hook_(hook), samples_(samples) {
    if constexpr (kInKernel) hook_.ensure_fresh();  // before the step changes anything
    if constexpr (takes_evaluation_box<Hook>::value) hook_.begin_evaluation(box);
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
      HookRecorder<Hook> recorder(hook, samples_, box_);
      run_streamed(steps, &recorder);
      recorder.finish();
    }
  }

  /// Observe the current state: a force evaluation without a history update whose contacts
  /// the hook sees (analyses at the current step), after which the state is exactly as it
  /// was. An evaluation without an update still applies the Coulomb rescale of a history
  /// beyond mu f_n (LAMMPS's setup does the same), and a second one rescales such a history
  /// once more by rounding: the stored histories, records and forces are therefore kept
  /// and put back, so that observing never changes the trajectory. Before any setup it is
  /// the setup (with the hook).
  template <class Hook>
  void evaluate_forces_without_history_update(Hook& hook) {
    if (!forces_valid_) {
      evaluate_forces(hook);
      return;
    }
    // A rebuild due now comes first, so that the evaluation runs on the pairs it puts back;
    // without one, the maxima for the next rebuild decision stay as measured.
    const std::optional<DisplacementMaxima> measured = displacement_;
    const std::int64_t builds = search_.builds();
    maybe_rebuild(step_, step_);
    if (search_.builds() == builds) displacement_ = measured;
    const KeptState kept = keep_state();
    evaluate_forces(hook);
    restore_state(kept);
  }

  const Particles& particles() const { return particles_; }
  /// Mutable access invalidates the forces and the list: the next step runs setup again.
  /// The tangential histories are keyed by particle id at the first call (before the
  /// caller's changes), so the caller may move, reorder, add or remove particles (ids stay
  /// unique); contacts between particles that remain keep their history.
  Particles& mutable_particles() {
    forces_valid_ = false;
    search_.keep_histories_by_id(particles_, lists_.before_particles_change());
    return particles_;
  }
  /// The box owns dt, the shear rate and the offset of every step.
  const LeesEdwardsBox& box() const { return box_; }
  const EngineSettings& settings() const { return settings_; }
  /// The whole Verlet list, with the histories and force records of the last evaluation
  /// (brought over from the near list the kernels ran on, if they did).
  const VerletList& verlet_list() { return lists_.verlet_list(); }
  /// The same on a const Simulation, which brings nothing over: valid after a setup, a
  /// hooked step or evaluation, a restore, or the non-const verlet_list(); throws
  /// std::logic_error if the near list holds newer histories or records
  /// (PairLists::verlet_list_current).
  const VerletList& verlet_list() const { return std::as_const(lists_).verlet_list(); }
  /// Mutable access: the next run() checks the owner grouping of the pairs (and regroups).
  VerletList& mutable_verlet_list() { return lists_.mutable_verlet_list(); }
  /// The pair lists (pair_lists.hpp): the Verlet list, the near list, their schedules.
  const PairLists& pair_lists() const { return lists_; }
  /// The near list (near_list.hpp): active while the kernels run on it.
  const NearList& near_list() const { return lists_.near_list(); }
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
  /// Replace the shear rate from the current step on, as LAMMPS does between two runs with
  /// a new fix deform: the new box starts at the current offset and step (the offset stays
  /// continuous and is still a function of the step count), positions, velocities and
  /// tangential histories carry over, and the next step (or setup()) rebuilds the list and
  /// sets up the forces at the new rate without a history update (the boundary velocity
  /// changed). A rate sweep is a sequence of run() calls with set_shear_rate() between them.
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
  /// Changes nothing (the histories and records are brought over into the copy).
  Snapshot snapshot() const;
  void restore(Snapshot s);

 private:
  /// The kinematic rows (kinematic_rows.hpp) of the particles. Invariant: while current(),
  /// every particle's row equals its x, y, vx, vy.
  class KinematicRowStore {
   public:
    /// Sized for n particles, contents to be written by the caller (not current).
    double* resize(std::size_t n) {
      current_ = false;
      rows_.resize(kKinematicRow * padded_size(n));
      return rows_.data();
    }
    double* data() { return rows_.data(); }
    const double* data() const { return rows_.data(); }
    bool current() const { return current_; }
    /// A pass wrote every particle's row.
    void mark_current() { current_ = true; }
    /// x, y, vx or vy changed (a kick, a wrap, a caller's access may follow).
    void mark_stale() { current_ = false; }
    /// Pack the rows if they are not current.
    void refresh(const Particles& p);

   private:
    aligned_vector<double> rows_;
    bool current_ = false;
  };

  /// What evaluate_forces_without_history_update puts back.
  struct KeptState {
    PairLists::KeptEvaluation pairs;
    aligned_vector<double> fx, fy, torque;
    std::optional<DisplacementMaxima> displacement;
  };
  KeptState keep_state();
  void restore_state(const KeptState& kept);

  /// One force evaluation: the image shifts of its geometry and the list it runs on.
  struct Evaluation {
    ShiftTable shifts;
    PairLists::Target target;
  };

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
  /// are those of `state_step` = n + 1) and the list to run on (PairLists::prepare_evaluation:
  /// with `prune` the near list if worth it, else the Verlet list).
  Evaluation prepare_force_evaluation(std::int64_t state_step, bool prune);
  ParticleView particle_view() const;
  /// First half of a step: opening half kick, drift, skin measurement, kinematic rows.
  void kick_drift();
  /// Point the pass's skin measurement at the build positions (and the near list's
  /// reference while it is active), with the strain since the build at `geometry_step`;
  /// false (no measurement) if there is no build for these particles.
  bool set_skin_reference(ParticlePassArgs& args, std::int64_t geometry_step) const;
  /// Keep a pass's maxima (merged over its chunks) for the next skin checks; `measured`:
  /// the pass measured against the current references.
  void take_maxima(const std::vector<SkinMaxima>& maxima, bool measured);
  /// The per-particle reduction of the Verlet list's records, without a kick
  /// (evaluate_forces).
  void reduce();
  /// One step of run(): rebuild if due, then kernel + reduction + closing kick, and if
  /// open_next the next step's opening kick + drift + rows, streamed chunk by chunk; the
  /// kernel records through `recorder` if not null.
  void streamed_step(bool open_next, BlockRecorder* recorder);

  Particles particles_;
  LeesEdwardsBox box_;
  EngineSettings settings_;
  KernelSet kernels_;  ///< every kernel of settings_.kernel, selected at construction
  NeighbourSearch search_;
  PairLists lists_;
  /// Measured by the last pass for the next rebuild decision, against the current build.
  std::optional<DisplacementMaxima> displacement_;
  std::vector<SkinMaxima> chunk_maxima_;  ///< per-chunk scratch of the passes
  /// (x, y, vx, vy) rows for the vector kernels, written by the opening pass and, when
  /// stale, before a force evaluation.
  KinematicRowStore rows_;
  std::vector<ContactSampleBuffer> samples_;  ///< one per recording block, at sampling steps
  StreamBalancer balancer_;                   ///< the schedules' split of chunks by thread
  std::int64_t step_ = 0;
  std::int64_t crossings_ = 0;
  double wrap_energy_ = 0.0;
  /// The stored forces are those of the current positions (LAMMPS's setup has run since the
  /// last change): the state's own phase, checkpointed, not a copy's validity.
  bool forces_valid_ = false;
};

// ---------------------------------------------------------------------------------------

template <class Hook>
void Simulation::evaluate_forces(Hook& hook) {
  if constexpr (Hook::enabled) {
    HookRecorder<Hook> recorder(hook, samples_, box_);
    compute_pair_records(&recorder);
    recorder.finish();
  } else {
    compute_pair_records(nullptr);
  }
  reduce();
  rows_.mark_stale();  // callers may edit the particles next
  forces_valid_ = true;
}

}  // namespace dstmd
