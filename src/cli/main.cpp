// dstmd command line:
//   dstmd run [PROFILE.toml] [--set section.key=value]... [--overwrite | --resume] [--threads N]
//   dstmd sweep PROFILE.toml [--set ...]... [--resume] [--force] [--member I] [--list-members]
//                            [--threads N]
//   dstmd status DIR
//   dstmd analyze DIR
//   dstmd profile show [PROFILE.toml] [--set section.key=value]...
//   dstmd --version
// Without PROFILE the embedded default profile is used (outputs in the current directory).
// Exit codes: 0 success, 2 bad input (InputError or a command-line error, message
// "dstmd: error: ..." on stderr), 1 any other failure (a run failure: instability, an output
// that cannot be written, out of memory; README "Running profiles").
#include <omp.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <new>
#include <optional>
#include <string>
#include <toml.hpp>
#include <vector>

#include <dstmd/core/input_error.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/ensemble.hpp>
#include <dstmd/app/flow_curve_analysis.hpp>
#include <dstmd/app/power_analysis.hpp>
#include <dstmd/app/torque_analysis.hpp>
#include <dstmd/app/run_driver.hpp>
#include <dstmd/app/sweep.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/app/sweep_status.hpp>

namespace {

std::string version_text() {
  return "dstmd " + dstmd::dstmd_version() + " (commit " + dstmd::dstmd_commit() + "; toml11 " +
         std::to_string(TOML11_VERSION_MAJOR) + "." + std::to_string(TOML11_VERSION_MINOR) + "." +
         std::to_string(TOML11_VERSION_PATCH) + ", CLI11 " + CLI11_VERSION + ", OpenMP " +
         std::to_string(_OPENMP) + ")";
}

/// The profile named on the command line, or the embedded default (paths relative to the
/// current directory).
dstmd::RunProfile resolve_profile(const std::string& path, const std::vector<std::string>& sets) {
  if (path.empty())
    return dstmd::parse_profile(dstmd::embedded_default_profile(), dstmd::kEmbeddedProfileName,
                                std::filesystem::current_path().string(), sets);
  return dstmd::load_profile(path, sets);
}

/// SIGINT / SIGTERM: the sweep stops at the next piece boundary with a checkpoint. The
/// handler resets itself (SA_RESETHAND): a second Ctrl-C ends the process at once.
volatile std::sig_atomic_t g_stop_signal = 0;

extern "C" void on_stop_signal(int sig) {
  g_stop_signal = sig;
  const char msg[] =
      "\ndstmd: stopping after the current piece with a checkpoint (again to abort without one)\n";
  const ssize_t ignored = ::write(STDERR_FILENO, msg, sizeof msg - 1);
  (void)ignored;
}

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// CPUs this process may run on (an MPI launcher binds ranks to cores).
int allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 0;
  return CPU_COUNT(&set);
}

/// More threads than allowed CPUs turn OpenMP's busy-wait barriers into a 100x slowdown:
/// capped, with the reason.
dstmd::RunProfile cap_threads(dstmd::RunProfile p) {
  const int cpus = allowed_cpus();
  if (cpus > 0 && p.threads > cpus) {
    std::cout << "dstmd: run.threads = " << p.threads << " but this process may run on " << cpus
              << " CPU(s) only (a launcher's binding?): using " << cpus << " thread(s)\n";
    p.threads = cpus;
  }
  return p;
}

int run_sweep_command(const std::string& path, const std::vector<std::string>& sets, bool resume,
                      bool force, std::optional<std::size_t> member, bool list_members,
                      bool plan_only) {
  const dstmd::RunProfile profile = dstmd::load_profile(path, sets);
  if (!profile.sweep)
    throw dstmd::InputError(profile.source, 0, "sweep",
                            "no [sweep] table: this profile is a run; use 'dstmd run'");
  if (list_members) {
    const std::vector<dstmd::RunProfile> members = dstmd::ensemble_members(profile);
    std::cout << "members: " << members.size() << "\n";
    for (const auto& m : members)
      std::cout << *m.member_index << " " << m.sweep->directory << " " << m.member_label << "\n";
    return 0;
  }
  install_stop_handlers();
  dstmd::SweepOptions o;
  o.resume = resume;
  o.force = force;
  o.plan_only = plan_only;
  o.log = &std::cout;
  o.live_progress = ::isatty(STDOUT_FILENO) == 1;
  o.stop_requested = [] { return g_stop_signal != 0; };
  std::cout << "dstmd: sweep profile " << profile.source << "\n";
  if (!profile.ensemble) {
    if (member)
      throw dstmd::InputError(profile.source, 0, "ensemble",
                              "--member needs an [ensemble] table in the profile");
    dstmd::run_sweep(cap_threads(profile), o);
    return 0;
  }
  dstmd::EnsembleOptions e;
  e.sweep = o;
  e.member = member;
  e.share = dstmd::rank_share_from_environment();
  dstmd::RunProfile capped = cap_threads(profile);
  const dstmd::EnsembleReport r = dstmd::run_ensemble(capped, e);
  std::cout << "dstmd: " << r.finished << " of the " << r.run.size()
            << " member(s) this process ran are done" << (r.stopped ? " (stopped)" : "") << "\n";
  return 0;
}

/// The flow curve of DIR into DIR/analysis/ (created; its files replaced: they are derived
/// from the sweep's outputs and written again from them at any time).
int run_analyze_command(const std::string& dir) {
  const std::vector<dstmd::FlowCurve> curves = dstmd::analyze_flow_curves(dir);
  const std::vector<dstmd::PowerCurve> power = dstmd::analyze_local_power(dir);
  const std::vector<dstmd::TorqueCurve> torque = dstmd::analyze_torque(dir);
  const std::filesystem::path out = std::filesystem::path(dir) / "analysis";
  std::filesystem::create_directories(out);
  dstmd::write_flow_curve_csv((out / "flow_curve.csv").string(), curves);
  dstmd::write_power_csv((out / "power.csv").string(), power);
  dstmd::write_torque_csv((out / "torque.csv").string(), torque);
  const auto report = [&](std::ostream& o) {
    dstmd::write_flow_curve_report(o, dir, curves);
    dstmd::write_power_report(o, power);
    dstmd::write_torque_report(o, torque);
  };
  {
    std::ofstream file(out / "report.md");
    report(file);
    if (!file) throw std::runtime_error("cannot write " + (out / "report.md").string());
  }
  report(std::cout);
  std::cout << "dstmd: wrote flow_curve.csv, power.csv, torque.csv and report.md in "
            << out.string() << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "dstmd: sheared 2D frictional disks (LAMMPS gran/hooke/history + fix deform, "
      "Lees-Edwards)"};
  app.set_version_flag("--version", version_text());
  app.require_subcommand(1);

  std::string profile_path;
  std::vector<std::string> sets;
  bool overwrite = false, resume = false;
  int threads = -1;

  CLI::App* run = app.add_subcommand("run", "run a profile (the embedded default if none given)");
  run->add_option("profile", profile_path, "profile TOML file (default: the embedded profile)");
  run->add_option("--set", sets, "override a profile key: section.key=value (repeatable)")
      ->allow_extra_args(false);
  CLI::Option* ow = run->add_flag("--overwrite", overwrite, "replace existing output files");
  CLI::Option* rs =
      run->add_flag("--resume", resume, "continue from the profile's [output.checkpoint]");
  ow->excludes(rs);
  run->add_option("--threads", threads, "OpenMP threads (sets run.threads)")
      ->check(CLI::Range(0, 65536));

  bool force = false, list_members = false;
  std::optional<std::size_t> member;
  std::string status_dir;
  CLI::App* sweep = app.add_subcommand(
      "sweep", "run a rate sweep ([sweep]) or an ensemble of them ([ensemble]); resumable");
  sweep->add_option("profile", profile_path, "profile TOML file with a [sweep] table")
      ->required();
  sweep->add_option("--set", sets, "override a profile key: section.key=value (repeatable)")
      ->allow_extra_args(false);
  sweep->add_flag("--resume", resume,
                  "continue from the newest valid checkpoint (or start if nothing was written)");
  sweep->add_flag("--force", force, "start even if the projected outputs exceed the free disk");
  sweep->add_option("--member", member, "run only this member of the [ensemble] (0-based)");
  sweep->add_flag("--list-members", list_members, "print the ensemble's members and exit");
  bool plan_only = false;
  sweep->add_flag("--plan", plan_only,
                  "print the stages and the projected wall time and disk use; run nothing");
  sweep->add_option("--threads", threads, "OpenMP threads (sets run.threads)")
      ->check(CLI::Range(0, 65536));

  CLI::App* status = app.add_subcommand(
      "status", "summarise a sweep or ensemble directory (exit 0: all done, 3: not yet)");
  status->add_option("directory", status_dir, "the sweep's or the ensemble's directory")
      ->required();

  std::string analyze_dir;
  CLI::App* analyze = app.add_subcommand(
      "analyze", "the flow curve, local power and mean torque of a sweep or an ensemble: "
                 "DIR/analysis/flow_curve.csv, power.csv, torque.csv and report.md");
  analyze->add_option("directory", analyze_dir, "the sweep's or the ensemble's directory")
      ->required();

  CLI::App* profile_cmd = app.add_subcommand("profile", "inspect profiles");
  profile_cmd->require_subcommand(1);
  CLI::App* show = profile_cmd->add_subcommand(
      "show", "print the resolved profile (defaults filled in, paths absolute)");
  show->add_option("profile", profile_path, "profile TOML file (default: the embedded profile)");
  show->add_option("--set", sets, "override a profile key: section.key=value (repeatable)")
      ->allow_extra_args(false);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "dstmd: error: " << e.what() << "\n(run 'dstmd --help' for usage)\n";
    return 2;
  }

  try {
    if (*run) {
      if (threads >= 0) sets.push_back("run.threads=" + std::to_string(threads));
      const dstmd::RunProfile profile = resolve_profile(profile_path, sets);
      if (profile_path.empty())
        std::cout << "dstmd: no profile given: running the embedded default profile (see "
                     "'dstmd profile show'; outputs go to the current directory)\n";
      else
        std::cout << "dstmd: profile " << profile.source << "\n";
      dstmd::RunOptions options;
      options.overwrite = overwrite;
      options.resume = resume;
      options.log = &std::cout;
      dstmd::run_profile(profile, options);
      return 0;
    }
    if (*sweep) {
      if (threads >= 0) sets.push_back("run.threads=" + std::to_string(threads));
      return run_sweep_command(profile_path, sets, resume, force, member, list_members,
                               plan_only);
    }
    if (*status) return dstmd::print_status(status_dir, std::cout);
    if (*analyze) return run_analyze_command(analyze_dir);
    if (*show) {
      const dstmd::RunProfile profile = resolve_profile(profile_path, sets);
      std::cout << dstmd::resolved_profile_toml(profile);
      return 0;
    }
  } catch (const dstmd::InputError& e) {
    std::cerr << "dstmd: error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "dstmd: error: out of memory: the run needs more memory than this machine "
                 "gave it (fewer disks, or a machine with more memory)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "dstmd: error: " << e.what() << "\n";
    return 1;
  }
  return 1;
}
