#include <dstmd/app/ensemble.hpp>

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include <dstmd/core/input_error.hpp>

#include "text_file.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

std::optional<int> env_int(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return std::nullopt;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (*end != 0 || x < 0 || x > 1000000) return std::nullopt;
  return static_cast<int>(x);
}

/// `text` into `path` unless it holds it already (every rank writes the same files).
void write_shared_file(const std::string& path, const std::string& text) {
  std::error_code ec;
  if (fs::exists(path, ec) && read_text_file(path) == text) return;
  replace_text_file(path, text);
}

/// Temporary files of write_shared_file left by a killed process (its pid no longer runs).
void remove_dead_temporaries(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> dead;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const std::size_t at = name.find(".tmp.");
    if (at == std::string::npos) continue;
    const long pid = std::strtol(name.c_str() + at + 5, nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)
      dead.push_back(e.path());
  }
  for (const auto& p : dead) fs::remove(p, ec);
}

/// The ensemble directory is this ensemble's or free; its profile.toml and ensemble.json.
void claim_ensemble_directory(const RunProfile& p, const std::vector<RunProfile>& members) {
  const fs::path dir(p.sweep->directory);
  std::error_code ec;
  const fs::path prof = dir / "profile.toml";
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw profile_error(p, "sweep.directory", "'" + dir.string() + "' is not a directory");
    remove_dead_temporaries(dir);
    if (fs::exists(prof, ec)) {
      const auto diff = profile_differences(read_text_file(prof.string()), prof.string(), p.text,
                                            p.source, {"run.threads", "sweep.checkpoint_minutes"});
      if (!diff.empty())
        throw profile_error(p, "sweep.directory",
                            "'" + dir.string() + "' holds a different ensemble (" + diff.front() +
                                " differs); it is never overwritten: choose another directory");
      return;
    }
    // Another rank may be writing the files at this moment: only foreign names refuse.
    bool foreign = false;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      foreign |= name.rfind("ensemble.json", 0) != 0 && name.rfind("profile.toml", 0) != 0 &&
                 name.rfind("member-", 0) != 0;
    }
    if (foreign)
      throw profile_error(p, "sweep.directory",
                          "'" + dir.string() +
                              "' exists and holds files but no dstmd ensemble; choose another "
                              "[sweep] directory");
  }
  fs::create_directories(dir, ec);
  if (ec)
    throw profile_error(p, "sweep.directory",
                        "cannot create '" + dir.string() + "': " + ec.message());
  nlohmann::json list = nlohmann::json::array();
  for (const auto& m : members)
    list.push_back({{"index", *m.member_index},
                    {"directory", fs::path(m.sweep->directory).filename().string()},
                    {"settings", m.member_label}});
  const nlohmann::json j{{"format", "dstmd-ensemble 1"},
                         {"profile_source", p.source},
                         {"members", list}};
  write_shared_file((dir / "ensemble.json").string(), j.dump(1) + "\n");
  write_shared_file(prof.string(), p.text);
}

}  // namespace

std::optional<std::vector<EnsembleEntry>> read_ensemble_listing(const std::string& dir) {
  std::error_code ec;
  const fs::path path = fs::path(dir) / "ensemble.json";
  if (!fs::exists(path, ec)) return std::nullopt;
  std::ifstream in(path);
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    std::vector<EnsembleEntry> members;
    for (const auto& m : j.at("members"))
      members.push_back({m.at("index").get<std::size_t>(),
                         (fs::path(dir) / m.at("directory").get<std::string>()).string(),
                         m.at("settings").get<std::string>()});
    return members;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), 0, "", std::string("not a readable ensemble file: ") + e.what());
  }
}

RankShare rank_share_from_environment() {
  RankShare s;
  const auto take = [&](const char* rank, const char* size, const char* name) {
    const auto r = env_int(rank), n = env_int(size);
    if (!r || !n || *n < 1 || *r >= *n) return false;
    s.rank = *r;
    s.size = *n;
    s.launcher = name;
    return true;
  };
  if (take("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE", "Open MPI")) return s;
  if (take("PMI_RANK", "PMI_SIZE", "PMI")) return s;
  // A batch script's own environment has SLURM_PROCID = 0 and SLURM_NTASKS = --ntasks too;
  // only a job step (srun) sets SLURM_STEP_ID, and only there are there SLURM_NTASKS ranks.
  if (std::getenv("SLURM_STEP_ID") && take("SLURM_PROCID", "SLURM_NTASKS", "srun")) return s;
  return s;
}

EnsembleReport run_ensemble(const RunProfile& p, const EnsembleOptions& o) {
  if (!p.ensemble) throw profile_error(p, "ensemble", "the profile has no [ensemble]");
  const std::vector<RunProfile> members = ensemble_members(p);
  EnsembleReport report;
  report.members = members.size();
  if (o.member && *o.member >= members.size())
    throw InputError(p.source, 0, "ensemble",
                     fmt::format("--member {} is beyond the ensemble's {} members (0 .. {})",
                                 *o.member, members.size(), members.size() - 1));
  if (!o.sweep.plan_only) claim_ensemble_directory(p, members);
  std::vector<std::size_t> mine;
  if (o.member) {
    mine.push_back(*o.member);
  } else {
    for (std::size_t i = static_cast<std::size_t>(o.share.rank); i < members.size();
         i += static_cast<std::size_t>(o.share.size))
      mine.push_back(i);
  }
  std::ostream* log = o.sweep.log;
  if (log) {
    *log << fmt::format("ensemble: {} members in {}", members.size(), p.sweep->directory);
    if (!o.member && o.share.size > 1)
      *log << fmt::format("; {} rank {} of {} runs {} of them", o.share.launcher, o.share.rank,
                          o.share.size, mine.size());
    *log << "\n";
  }
  for (const std::size_t i : mine) {
    if (log) *log << fmt::format("member {} ({})\n", i, members[i].member_label);
    report.run.push_back(i);
    const SweepReport r = run_sweep(members[i], o.sweep);
    report.finished += r.finished;
    if (r.stopped) {
      report.stopped = true;
      break;
    }
  }
  return report;
}

}  // namespace dstmd
