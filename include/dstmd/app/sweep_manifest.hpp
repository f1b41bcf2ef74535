// sweep.json: what a sweep directory holds, for people, scripts and `dstmd status`.
//
// Written atomically (temporary file + rename) when the sweep starts, at every checkpoint
// and progress report, at each stage's end and when it stops. It is a summary: a resume
// trusts the checkpoints and the profile, not this file (a lost manifest is rewritten).
//
// {"format": "dstmd-sweep 1", "dstmd": {"version", "commit"}, "profile": "<canonical TOML>",
//  "profile_source", "member": {"index", "settings"} or null, "status", "particles", "lx",
//  "ly", "small_diameter",
//  "host", "pid", "updated" (UTC ISO 8601), "updated_unix",
//  "stages": [{"index" (1-based), "directory", "rate", "strain", "first_step", "last_step",
//              "steps", "status", "step", "wall_seconds", "ns_per_particle_step",
//              "outputs": {"output.observables": every, ...}}]}
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace dstmd {

struct StageRecord {
  std::size_t index = 0;  ///< 1-based, as the directories
  std::string directory;  ///< relative to the sweep directory
  double rate = 0, strain = 0;
  std::int64_t first_step = 0, last_step = 0;
  std::string status = "pending";  ///< pending, running, stopped, failed, done
  std::int64_t step = 0;           ///< the step reached (checkpointed or done)
  double wall_seconds = 0;         ///< over every process that ran it
  double ns_per_particle_step = 0;
  std::map<std::string, std::int64_t> outputs;  ///< section -> every (steps)
};

struct SweepManifest {
  std::string version, commit;
  std::string profile, profile_source;
  std::optional<std::size_t> member_index;
  std::string member_settings;
  std::string status = "created";  ///< created, running, stopped, failed, done
  std::string message;             ///< why it stopped or failed, if it did
  std::size_t particles = 0;
  /// The box and the small diameter (the paper's gamma = true strain Ly / d_small); 0 in
  /// manifests written before they were recorded.
  double lx = 0, ly = 0, small_diameter = 0;
  std::string host;
  long pid = 0;
  std::string updated;
  double updated_unix = 0;
  std::vector<StageRecord> stages;
};

/// Write `m` (updated, host and pid filled in here) to `path` atomically; throws
/// std::runtime_error naming the file on failure.
void write_manifest(const std::string& path, SweepManifest m);
/// Read a manifest; throws InputError naming the file when it is not one.
SweepManifest read_manifest(const std::string& path);

/// The dstmd version and the commit it was built from ("unknown" outside git).
const std::string& dstmd_version();
const std::string& dstmd_commit();

}  // namespace dstmd
