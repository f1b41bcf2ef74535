// Deterministic parallel sums for analyses (observables, strip profiles): [0, n) is cut
// into fixed chunks, each chunk is summed into its own part over the OpenMP threads, and
// the parts are added in chunk order. The result is the same for any thread count (not
// bitwise the serial left-to-right sum: the association differs). The chunk length is the
// Simulation's particle chunk, and the static schedule gives each thread the chunks it
// also integrates, so every chunk is read by the core that last wrote it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dstmd {

/// Particles per chunk of the Simulation's particle loops.
inline constexpr std::size_t kParticleChunk = 512;

/// Part must be default-constructible with `void add(const Part&)`; make() gives an empty
/// part (for parts holding arrays), accumulate(Part&, begin, end) sums one chunk.
template <class Part, class Make, class Accumulate>
Part chunked_sum(std::size_t n, Make&& make, Accumulate&& accumulate) {
  const std::int64_t chunks = static_cast<std::int64_t>((n + kParticleChunk - 1) / kParticleChunk);
  std::vector<Part> parts(static_cast<std::size_t>(chunks), make());
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < chunks; ++k) {
    const std::size_t begin = static_cast<std::size_t>(k) * kParticleChunk;
    const std::size_t end = begin + kParticleChunk < n ? begin + kParticleChunk : n;
    accumulate(parts[static_cast<std::size_t>(k)], begin, end);
  }
  Part total = make();
  for (const Part& part : parts) total.add(part);
  return total;
}

}  // namespace dstmd
