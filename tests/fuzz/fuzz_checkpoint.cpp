// Fuzz target: checkpoint bytes through read_checkpoint, then restore_simulation and a few
// steps. The harness first rewrites the header's file size and the trailing FNV-1a
// checksum (checkpoint.cpp's layout) so that mutated content reaches the decoder instead of
// stopping at the checksum. Accepted outcomes: an InputError from the reader; from the
// restored run, success, a NumericalInstability or the engine's std::invalid_argument for
// settings it cannot run. Anything else (a crash, a sanitizer report) is a bug.
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <dstmd/io/checkpoint.hpp>
#include "fuzz_support.hpp"
#include <dstmd/core/input_error.hpp>
#include <dstmd/engine/time_step_stability.hpp>

namespace {

std::uint64_t fnv1a(const std::uint8_t* p, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 1099511628211ull;
  return h;
}

void put_u64(std::uint8_t* at, std::uint64_t v) {
  for (int b = 0; b < 8; ++b) at[b] = static_cast<std::uint8_t>(v >> (8 * b));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dstmd;
  static const std::string path = fuzz::scratch_path(".ckpt");
  std::vector<std::uint8_t> bytes(data, data + size);
  // magic (8) + version (4) + file size (8) ... checksum (8)
  if (bytes.size() >= 28) {
    put_u64(bytes.data() + 12, bytes.size());
    put_u64(bytes.data() + bytes.size() - 8, fnv1a(bytes.data(), bytes.size() - 8));
  }
  fuzz::write_file(path, bytes.data(), bytes.size());
  CheckpointContent c;
  try {
    c = read_checkpoint(path);
  } catch (const InputError&) {
    return 0;
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_checkpoint", e);
  }
  if (c.snapshot.particles.size() > 500) return 0;
  try {
    Simulation sim = restore_simulation(std::move(c));
    sim.run(2);
  } catch (const NumericalInstability&) {
  } catch (const std::invalid_argument&) {
    // The engine's documented refusal of settings it cannot run (an unstable dt, say).
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_checkpoint", e);
  }
  return 0;
}
