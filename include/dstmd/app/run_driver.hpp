// The high-level driver: runs a RunProfile from its initial state (a LAMMPS data file or a
// generated packing) to its last step, writing the outputs the profile names. `dstmd run`
// is a thin wrapper around run_profile(); embedding programs can call it directly.
//
// Guarantees:
// - Everything is checked before any file is created or changed: output directories,
//   existing outputs (refused unless overwrite), the input data file, the checkpoint and
//   the existing dump/observables files of a resume. An error never touches a file.
// - Step numbering follows LAMMPS: the initial state is step n0 (the data file's
//   timestep, 0 for a packing) and the run ends at step n0 + [run] steps. Dump frames,
//   observables rows, strip profiles and particle snapshots are written at every step that
//   is a multiple of their `every`, including n0 (a frame of the setup forces, as LAMMPS
//   writes at step 0); checkpoints at multiples of their `every` after n0 and at the last
//   step. The run is one Stage of sinks (run_loop.hpp, sinks.hpp).
// - Resume: the checkpoint named in [output.checkpoint] is restored bit for bit; its
//   profile must equal the current one except [run] steps and [run] threads. Records of
//   the appended files (dump, observables, strips, particles) after the checkpoint step
//   are dropped, then the files are appended to, so an interrupted and resumed run writes the same bytes as an
//   uninterrupted one. The [output.data] file of the resumed run replaces an existing one.
#pragma once

#include <cstdint>
#include <ostream>

#include <dstmd/app/profile.hpp>

namespace dstmd {

struct RunOptions {
  bool overwrite = false;  ///< replace existing output files
  bool resume = false;     ///< continue from the profile's checkpoint
  /// Header, calibration, progress and summary lines; nullptr for a silent run.
  std::ostream* log = nullptr;
  /// Steps timed before the projected wall time is printed.
  std::int64_t calibration_steps = 200;
};

struct RunReport {
  std::size_t particles = 0;
  std::int64_t first_step = 0;  ///< step of the state the loop started from
  std::int64_t last_step = 0;
  double wall_seconds = 0;          ///< the step loop, outputs included
  double ns_per_particle_step = 0;  ///< wall time of the loop / (steps * particles)
  std::int64_t neighbour_builds = 0;
  std::int64_t near_list_prunes = 0;  ///< near_list.hpp (0 with neighbour.near_skin = 0)
};

/// Run `profile`. Throws InputError for anything wrong with the profile, its inputs or
/// existing outputs (before creating any file).
RunReport run_profile(const RunProfile& profile, const RunOptions& options);

}  // namespace dstmd
