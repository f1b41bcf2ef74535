// Fuzz target: a LAMMPS text dump through read_lammps_dump (the reader of the LAMMPS
// cross-checks, also offered to library users). Accepted outcomes: the frames or an
// InputError; anything else (a crash, a sanitizer report, another exception) is a bug.
#include <cstdint>

#include "fuzz_support.hpp"
#include <dstmd/core/input_error.hpp>
#include <dstmd/io/lammps_dump.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dstmd;
  static const std::string path = fuzz::scratch_path(".dump");
  fuzz::write_file(path, data, size);
  try {
    read_lammps_dump(path);
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_lammps_dump", e);
  }
  return 0;
}
