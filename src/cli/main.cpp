// dstmd command line:
//   dstmd run [PROFILE.toml] [--set section.key=value]... [--overwrite | --resume] [--threads N]
//   dstmd profile show [PROFILE.toml] [--set section.key=value]...
//   dstmd --version
// Without PROFILE the embedded default profile is used (outputs in the current directory).
// Exit codes: 0 success, 2 bad input (InputError or a command-line error, message
// "dstmd: error: ..." on stderr), 1 any other failure (a run failure: instability, an output
// that cannot be written, out of memory; README "Running profiles").
#include <omp.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <filesystem>
#include <iostream>
#include <new>
#include <string>
#include <toml.hpp>
#include <vector>

#include <dstmd/core/input_error.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/run_driver.hpp>

#ifndef DSTMD_VERSION
#define DSTMD_VERSION "0.1.0"
#endif

namespace {

std::string version_text() {
  return std::string("dstmd ") + DSTMD_VERSION + " (toml11 " +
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
