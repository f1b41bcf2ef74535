// Rate sweeps: the paper's protocol (SPEC.md section 7) as one resumable job.
//
// A sweep profile ([sweep], sweep_spec.hpp) runs one system through stages of shear rate
// r_1, r_2, ..., each to a true strain `strain`, each from the previous stage's final state
// in the same process: positions, velocities and tangential histories carry over, and the
// rate changes as Simulation::set_shear_rate() changes it (a LAMMPS run boundary). The
// result is bitwise that of the library loop
//     for k: { if (k) sim.set_shear_rate(r_k); sim.run(steps_k); }
// whatever the interruptions.
//
// The sweep directory (README "Sweeps"):
//   profile.toml          the sweep's canonical profile (identity: a directory holding a
//                         different sweep is never written to)
//   sweep.json            the manifest (sweep_manifest.hpp): version, commit, stages, status
//   stage-01/ ...         per stage: its outputs (names from the profile's [output.*]),
//                         final.data (with [output.data]), final.ckpt (the stage's final
//                         state: the start of the next stage), and while the stage runs
//                         checkpoint.ckpt / checkpoint.prev.ckpt (wall-time checkpoints)
// Records of periodic outputs fall at first + k every of each stage (RecordAlignment::
// stage_start), the first record is the stage's initial state (setup forces at its rate).
//
// Resume (`--resume`): the newest valid checkpoint over all stages (a corrupt one is
// reported and the one before it used), every appended file checked through its last
// complete record and cut at the checkpoint step, then on as if never stopped.
#pragma once

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include <dstmd/app/profile.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd {

/// One stage of a sweep: its rate and its step range.
struct StagePlan {
  std::size_t index = 0;    ///< 0-based
  double rate = 0;
  std::int64_t first = 0;   ///< step of its initial state (the previous stage's last)
  std::int64_t last = 0;
  std::int64_t steps() const { return last - first; }
  std::string directory;    ///< absolute: <sweep>/stage-NN
};

/// Steps of a stage: round(strain / (rate dt)), at least 1.
std::int64_t stage_steps(double strain, double rate, double dt);
/// The stages of `profile`'s sweep starting at step `first_step`; InputError naming
/// sweep.strain when the sweep would run beyond the step range of checkpoints (kMaxStep).
std::vector<StagePlan> plan_stages(const RunProfile& profile, std::int64_t first_step);
/// The profile a stage runs (a plain run profile): the sweep's without [sweep] and
/// [ensemble], with the stage's rate and steps, its outputs in the stage directory and
/// their strain spacings resolved for box height ly and small diameter d_small.
RunProfile stage_profile(const RunProfile& sweep, const StagePlan& stage, double ly,
                         double small_diameter);

struct SweepOptions {
  /// Continue from the newest valid checkpoint (or start when nothing was written yet).
  bool resume = false;
  /// Start even when the projected disk use exceeds the free space.
  bool force = false;
  /// Only print the stages and the projected wall time and disk use (from the initial
  /// state, or the state a resume would continue from), then return: nothing is written.
  bool plan_only = false;
  /// Header, projection, stage lines and progress; nullptr for a silent sweep.
  std::ostream* log = nullptr;
  /// A live progress line (carriage returns; a terminal) instead of a line every
  /// log_seconds.
  bool live_progress = false;
  double log_seconds = 300;
  /// Polled between pieces of about half a second: true stops the sweep at the next step
  /// boundary with a checkpoint (SIGINT / SIGTERM in the CLI).
  std::function<bool()> stop_requested;
};

struct SweepReport {
  bool finished = false;  ///< every stage done
  bool stopped = false;   ///< stopped on request, with a checkpoint
  std::size_t stages = 0;
  std::size_t stages_done = 0;
  std::int64_t step = 0;  ///< the step the state is at
  double wall_seconds = 0;  ///< this process
};

/// Run (or resume) the sweep of `profile` (which has [sweep] and no [ensemble]). Throws
/// InputError for bad input or a directory that holds something else, before writing;
/// std::runtime_error for a run failure (the last checkpoint is kept and named).
SweepReport run_sweep(const RunProfile& profile, const SweepOptions& options);

}  // namespace dstmd
