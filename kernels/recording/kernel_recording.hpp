// What a contact kernel records besides its per-pair records, chosen per call site at
// compile time and passed at run time through one pointer (kernels/dispatch.hpp).
#pragma once

#include <cstddef>

#include <dstmd/kernels/recording/contact_observables.hpp>
#include <dstmd/kernels/recording/contact_sample_buffer.hpp>

namespace dstmd {

/// Pairs per recording block. A hooked force evaluation records block by block, each block
/// into its own buffer or sums, combined in block order afterwards: the results do not
/// depend on how blocks are spread over threads. A multiple of every vector width.
inline constexpr std::size_t kRecordingBlock = 512;
/// Recording blocks of a list of `pairs` pairs (the last may be partial).
inline std::size_t recording_blocks(std::size_t pairs) {
  return (pairs + kRecordingBlock - 1) / kRecordingBlock;
}

enum class Recording {
  none,          ///< forces and history only (every plain step)
  samples,       ///< a ContactSample per touching contact, replayed into any hook
  observations,  ///< the global observables' sums and power records (contact_observables.hpp)
};

/// The kernel's recording destination: `samples` for Recording::samples, `observations`
/// for Recording::observations; unused for Recording::none (the pointer may be null).
struct KernelRecording {
  ContactSampleBuffer* samples = nullptr;
  ObservationTarget observations;
};

}  // namespace dstmd
