// What a run and a sweep share before their first step (private to src/app): the initial
// state of a profile (a LAMMPS data file or a generated packing) with every check of its
// input, the engine settings, the stability checks of dt, and the scene's log lines.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>

#include <dstmd/app/profile.hpp>
#include <dstmd/app/run_loop.hpp>
#include <dstmd/engine/network_stability.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/time_step_stability.hpp>

namespace dstmd {

std::string format_seconds(double s);
/// "12.3 MB" for a byte count.
std::string format_bytes(double bytes);
double area_fraction(const Particles& p, double area);

/// integrate.dt is refused at or above this fraction of the contact network's limit
/// (network_stability.hpp): the estimate already carries a 5 % safety factor, and the
/// network changes under shear (contacts open and close), so the refusal keeps a margin for
/// a network stiffer than the initial one. The paper's dt = 0.05 is ~t_c / 60, far below.
inline constexpr double kNetworkDtMargin = 0.9;

/// integrate.dt must be below kNetworkDtMargin x the limit of the stiffest mode of the
/// contact network at hand (network_stability.hpp).
void require_stable_network_dt(const RunProfile& p, const NetworkStability& net,
                               const ContactStability& one);
/// The run's last step must stay within +-kMaxStep (lees_edwards_box.hpp), and first +
/// steps must not overflow.
std::int64_t checked_last_step(const RunProfile& p, std::int64_t first, const std::string& from);

EngineSettings engine_settings(const RunProfile& p);

/// The simulation a run steps, where its stage starts, and what it was made from.
struct StartingPoint {
  std::optional<Simulation> sim;
  std::int64_t first_step = 0;  ///< n0: the run ends at n0 + [run] steps
  std::string description;
};
/// The profile's initial state (data file or packing at the profile's rate), checked.
StartingPoint fresh_start(const RunProfile& p, std::ostream* log);

/// The lines that describe the scene before the first step.
void log_scene(std::ostream& log, const RunProfile& p, const Simulation& sim, const Stage& stage,
               const std::string& description, const NetworkStability& net);

}  // namespace dstmd
