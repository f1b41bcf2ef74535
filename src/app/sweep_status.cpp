#include <dstmd/app/sweep_status.hpp>

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <ctime>
#include <filesystem>
#include <fstream>

#include <dstmd/app/ensemble.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>

#include "run_start.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

/// Whether the process that wrote the manifest still runs (same host, pid alive).
bool writer_alive(const SweepManifest& m) {
  char host[256] = {0};
  if (gethostname(host, sizeof host - 1) != 0 || m.host != host || m.pid <= 0) return false;
  return ::kill(static_cast<pid_t>(m.pid), 0) == 0 || errno == EPERM;
}

std::string state_of(const SweepManifest& m) {
  if (m.status == "running") {
    const double age = static_cast<double>(std::time(nullptr)) - m.updated_unix;
    if (writer_alive(m)) return fmt::format("running (pid {}, updated {} ago)", m.pid, format_seconds(age));
    return fmt::format("interrupted (no process; last update {} ago): continue with --resume",
                       format_seconds(age));
  }
  if (m.status == "stopped") return "stopped: continue with --resume";
  if (m.status == "failed") return "failed: " + m.message;
  return m.status;
}

/// Time left at the speed measured so far.
double seconds_left(const SweepManifest& m) {
  double ns = 0;
  for (const auto& s : m.stages)
    if (s.ns_per_particle_step > 0) ns = s.ns_per_particle_step;
  double left = 0;
  for (const auto& s : m.stages)
    if (s.status != "done")
      left += 1e-9 * ns * static_cast<double>(m.particles) *
              static_cast<double>(s.last_step - s.step);
  return left;
}

int print_sweep(const std::string& dir, std::ostream& out, bool brief) {
  const SweepManifest m = read_manifest((fs::path(dir) / "sweep.json").string());
  std::size_t done = 0;
  double wall = 0;
  for (const auto& s : m.stages) {
    done += s.status == "done";
    wall += s.wall_seconds;
  }
  const bool finished = m.status == "done";
  const double left = seconds_left(m);
  if (brief) {
    out << fmt::format("{}: {}, {} of {} stages done, {} run{}\n", fs::path(dir).filename().string(),
                       state_of(m), done, m.stages.size(), format_seconds(wall),
                       finished || left <= 0 ? "" : ", ~" + format_seconds(left) + " left");
    return finished ? 0 : 3;
  }
  out << fmt::format("sweep {}\n  profile {}{}\n  dstmd {} ({}), N = {}\n  status: {}\n", dir,
                     m.profile_source,
                     m.member_index ? fmt::format(", member {} ({})", *m.member_index, m.member_settings) : "",
                     m.version, m.commit, m.particles, state_of(m));
  out << "  stage        rate      status       step / last step      done   wall time  ns/particle-step\n";
  for (const auto& s : m.stages) {
    const double frac = s.last_step > s.first_step
                            ? static_cast<double>(s.step - s.first_step) /
                                  static_cast<double>(s.last_step - s.first_step)
                            : 1.0;
    out << fmt::format("  {:>5}  {:>10.4g}  {:>8}  {:>12} / {:<12}  {:>5.1f}%  {:>10}  {:>8.3g}\n",
                       s.index, s.rate, s.status, s.step, s.last_step, 100.0 * frac,
                       format_seconds(s.wall_seconds), s.ns_per_particle_step);
  }
  out << fmt::format("  {} of {} stages done, {} of wall time{}\n", done, m.stages.size(),
                     format_seconds(wall),
                     finished || left <= 0 ? "" : ", about " + format_seconds(left) + " left at the measured speed");
  return finished ? 0 : 3;
}

}  // namespace

int print_status(const std::string& dir, std::ostream& out) {
  std::error_code ec;
  if (const auto listing = read_ensemble_listing(dir)) {
    const std::vector<EnsembleEntry>& members = *listing;
    out << fmt::format("ensemble {}: {} members\n", dir, members.size());
    int code = 0;
    std::size_t finished = 0;
    for (const auto& m : members) {
      const std::string& sub = m.directory;
      out << "  [" << m.settings << "] ";
      if (!fs::exists(fs::path(sub) / "sweep.json", ec)) {
        out << fs::path(sub).filename().string() << ": not started\n";
        code = 3;
        continue;
      }
      const int c = print_sweep(sub, out, true);
      finished += c == 0;
      if (c != 0) code = 3;
    }
    out << fmt::format("  {} of {} members done\n", finished, members.size());
    return code;
  }
  if (fs::exists(fs::path(dir) / "sweep.json", ec)) return print_sweep(dir, out, false);
  throw InputError(dir, 0, "", "not a dstmd sweep or ensemble directory (no sweep.json or ensemble.json)");
}

}  // namespace dstmd
