// `dstmd status DIR`: what a sweep or an ensemble directory holds, from its manifests
// (sweep_manifest.hpp): per stage the rate, the status, the steps done, the wall time and
// the speed; whether the process that writes it still runs; the time left at its speed.
#pragma once

#include <ostream>
#include <string>

namespace dstmd {

/// The summary of DIR (a sweep: sweep.json; an ensemble: ensemble.json and its members).
/// Returns 0 when everything in it is done, 3 otherwise (running, stopped, failed, not
/// started). Throws InputError naming DIR when it holds neither.
int print_status(const std::string& dir, std::ostream& out);

}  // namespace dstmd
