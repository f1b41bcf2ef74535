// Fuzz target: a LAMMPS data file as the initial state of a short run (run_profile, the
// path of `dstmd run`). Accepted outcomes: the run, an InputError, or the driver's report of
// a state that blows up (a std::runtime_error starting "numerical instability"); anything
// else (a crash, a sanitizer report, another exception) is a bug.
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include <dstmd/core/input_error.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/run_driver.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dstmd;
  static const std::string path = fuzz::scratch_path(".data");
  fuzz::write_file(path, data, size);
  try {
    const RunProfile p = parse_profile(
        "[system]\nlammps_data = \"" + path + "\"\n[shear]\nrate = 1e-3\n[run]\nsteps = 3\n",
        "fuzz.toml", "/");
    RunOptions o;
    o.calibration_steps = 0;
    run_profile(p, o);
  } catch (const InputError&) {
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind("numerical instability at step ", 0) != 0)
      fuzz::unexpected("fuzz_lammps_data", e);
  } catch (const std::exception& e) {
    fuzz::unexpected("fuzz_lammps_data", e);
  }
  return 0;
}
