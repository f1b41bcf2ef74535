// Ensembles: the members of a profile's [ensemble] (sweep_spec.hpp), each a sweep in its own
// directory <sweep directory>/member-NNNN, run one after another, spread over the ranks of
// an MPI or Slurm launch, or one at a time (--member I, a Slurm job array).
//
// No MPI library is linked: the members never communicate, so the launcher's rank and size
// are read from its environment (Open MPI's OMPI_COMM_WORLD_RANK / _SIZE, PMI_RANK /
// PMI_SIZE of MPICH and Intel MPI, SLURM_PROCID / SLURM_NTASKS of srun, inside a job step
// only), and rank r runs the members r, r + size, r + 2 size, ...
//
// The ensemble directory holds profile.toml (the ensemble's profile: its identity),
// ensemble.json (the members: index, directory, settings) and the member directories.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep.hpp>

namespace dstmd {

/// This process's share of a parallel launch.
struct RankShare {
  int rank = 0;
  int size = 1;
  std::string launcher;  ///< "Open MPI", "PMI", "srun", or "" (no launcher)
};
/// From the environment (see above); rank 0 of 1 without a launcher.
RankShare rank_share_from_environment();

struct EnsembleOptions {
  SweepOptions sweep;
  std::optional<std::size_t> member;  ///< run this member only (ranks ignored)
  RankShare share;
};

struct EnsembleReport {
  std::size_t members = 0;
  std::vector<std::size_t> run;  ///< the members this process ran
  std::size_t finished = 0;      ///< of those, finished
  bool stopped = false;
};

/// One member as ensemble.json lists it.
struct EnsembleEntry {
  std::size_t index = 0;
  std::string directory;  ///< absolute: <ensemble directory>/member-NNNN
  std::string settings;   ///< "system.phi = 0.8, system.seed = 2"
};
/// The members listed in DIR/ensemble.json, or nothing when DIR holds no ensemble; throws
/// InputError naming the file when it is not readable.
std::optional<std::vector<EnsembleEntry>> read_ensemble_listing(const std::string& dir);

/// Run this process's members of `profile` (which has [ensemble]). Throws InputError for a
/// bad member index or directory before writing anything.
EnsembleReport run_ensemble(const RunProfile& profile, const EnsembleOptions& options);

}  // namespace dstmd
