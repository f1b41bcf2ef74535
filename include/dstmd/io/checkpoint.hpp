// Versioned binary checkpoint: everything needed to continue a run bit for bit.
//
// Content: magic "DSTMDCKP", format version, the profile text, the box (Lx, Ly, rate, dt,
// origin offset and step), the engine settings, the full Simulation::Snapshot (particles
// with forces, Verlet list with tangential history and incident order, neighbour build
// state, step, crossing count), and a trailing FNV-1a checksum of all preceding bytes.
// Written to `path.tmp` and renamed, so a crash never leaves a half-written checkpoint.
#pragma once

#include <cstdint>
#include <string>

#include <dstmd/engine/simulation.hpp>

namespace dstmd {

/// Version 2 added the near list's settings (near_skin, near_min_lifetime) to ENGN: a run
/// resumed from version 1 used the defaults instead of its profile's. Version 1 files are
/// still read, with those two at their defaults (which list the kernels run on changes no
/// result, only the speed).
inline constexpr std::uint32_t kCheckpointVersion = 2;
inline constexpr std::uint32_t kOldestCheckpointVersion = 1;

struct CheckpointContent {
  std::string profile_text;
  LeesEdwardsBox box;
  EngineSettings settings;  ///< settings.kernel as configured (automatic stays automatic)
  Simulation::Snapshot snapshot;
  /// The instruction set the writing run's kernel resolved to. A resumed run continues bit
  /// for bit only if resolve_isa(settings.kernel) gives the same one on this CPU.
  KernelIsa kernel_used = KernelIsa::reference;
};

/// Throws std::runtime_error naming `path` if it cannot be written; a checkpoint already at
/// `path` is then left as it was. Layout: see checkpoint.cpp. Not stored: the observables
/// accumulator Simulation::wrap_kinetic_energy() (a resumed run counts it from zero).
void write_checkpoint(const std::string& path, const Simulation& sim,
                      const std::string& profile_text);
/// Throws InputError naming the file on a wrong magic, unknown version, truncation or
/// checksum mismatch, and on any count, index or value that no run could have written
/// (ranges as the profile and data readers enforce them; see checkpoint.cpp).
CheckpointContent read_checkpoint(const std::string& path);
/// A Simulation in exactly the checkpointed state.
Simulation restore_simulation(CheckpointContent content);

}  // namespace dstmd
