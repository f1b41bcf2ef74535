#include <dstmd/app/sinks.hpp>

namespace dstmd {

// Measurement sinks first: a checkpoint at the same step comes after every other record.
std::vector<std::unique_ptr<OutputSink>> profile_sinks(const RunProfile& p) {
  std::vector<std::unique_ptr<OutputSink>> sinks;
  if (p.observables) sinks.push_back(make_observables_sink(*p.observables));
  if (p.strips) sinks.push_back(make_strip_profile_sink(*p.strips));
  if (p.particles) sinks.push_back(make_particle_snapshot_sink(*p.particles));
  if (p.dump) sinks.push_back(make_dump_sink(*p.dump));
  if (p.checkpoint) sinks.push_back(make_checkpoint_sink(*p.checkpoint, p.text));
  if (p.final_data) sinks.push_back(make_final_data_sink(*p.final_data));
  return sinks;
}

}  // namespace dstmd
