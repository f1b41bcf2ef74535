// The output sinks of dstmd (output_sink.hpp): one factory per file kind, and the sinks a
// profile names, in the order the run loop writes them at a step.
#pragma once

#include <dstmd/app/output_sink.hpp>
#include <dstmd/app/profile.hpp>
#include <memory>
#include <string>
#include <vector>

namespace dstmd {

/// LAMMPS text dump (io/lammps_dump.hpp), frames at multiples of `every` from n0 on.
std::unique_ptr<OutputSink> make_dump_sink(const OutputDump& spec);
/// CSV time series of the global observables (analysis/observables.hpp).
std::unique_ptr<OutputSink> make_observables_sink(const OutputSeries& spec);
/// CSV of strip profiles (strip_profile_writer.hpp); strip width resolved against the
/// largest radius of the system when the stage opens it.
std::unique_ptr<OutputSink> make_strip_profile_sink(const OutputStrips& spec);
/// Per-particle snapshots (particle_snapshot_writer.hpp).
std::unique_ptr<OutputSink> make_particle_snapshot_sink(const OutputParticles& spec);
/// Checkpoint at multiples of `every` after n0 and at the last step; profile_text is
/// stored in it (RunProfile::text).
std::unique_ptr<OutputSink> make_checkpoint_sink(const OutputCheckpoint& spec,
                                                 std::string profile_text);
/// LAMMPS data file of the final state (replaces an existing one on resume).
std::unique_ptr<OutputSink> make_final_data_sink(const std::string& path);

/// The sinks of a profile: observables, strips, particles, dump, checkpoint, final data.
std::vector<std::unique_ptr<OutputSink>> profile_sinks(const RunProfile& profile);

}  // namespace dstmd
