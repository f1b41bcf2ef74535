#include "sweep_members.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <dstmd/app/ensemble.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>

namespace dstmd {

namespace fs = std::filesystem;

/// A CSV with a header line (comment lines '#' skipped) as columns by name.
std::map<std::string, std::vector<double>> read_csv_columns(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "", "cannot open the observables file");
  std::string line;
  std::vector<std::string> names;
  std::map<std::string, std::vector<double>> columns;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::stringstream s(line);
    std::string cell;
    if (names.empty()) {
      while (std::getline(s, cell, ',')) names.push_back(cell);
      continue;
    }
    std::size_t k = 0;
    while (std::getline(s, cell, ',')) {
      char* end = nullptr;
      const double v = std::strtod(cell.c_str(), &end);
      if (k >= names.size() || end == cell.c_str())
        throw InputError(path, number, "", "not a row of numbers under the header");
      columns[names[k++]].push_back(v);
    }
    if (k != names.size()) throw InputError(path, number, "", "a row cut short");
  }
  return columns;
}

std::vector<SweepMember> sweep_members(const std::string& dir) {
  std::error_code ec;
  if (const auto listing = read_ensemble_listing(dir)) {
    std::vector<SweepMember> out;
    for (const auto& m : *listing) {
      // The replicas of one curve differ in their seed only.
      std::string label;
      std::stringstream s(m.settings);
      for (std::string item; std::getline(s, item, ',');) {
        while (!item.empty() && item.front() == ' ') item.erase(0, 1);
        if (item.rfind("system.seed", 0) == 0) continue;
        label += (label.empty() ? "" : ", ") + item;
      }
      out.push_back({m.directory, label});
    }
    return out;
  }
  if (fs::exists(fs::path(dir) / "sweep.json", ec)) return {{dir, ""}};
  throw InputError(dir, 0, "", "not a dstmd sweep or ensemble directory (no sweep.json or ensemble.json)");
}

std::vector<StageFile> finished_stage_files(
    const SweepMember& member,
    const std::function<std::optional<std::string>(const RunProfile&)>& file_of,
    const std::string& missing, bool note_not_started, std::vector<std::string>& notes) {
  const std::string path = (fs::path(member.directory) / "sweep.json").string();
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    if (note_not_started) notes.push_back(member.directory + ": not started");
    return {};
  }
  const SweepManifest manifest = read_manifest(path);
  const RunProfile profile = parse_profile(manifest.profile, path, member.directory);
  const std::optional<std::string> file = file_of(profile);
  if (!file) {
    notes.push_back(member.directory + ": " + missing);
    return {};
  }
  const double gamma_per_strain = manifest.ly > 0 && manifest.small_diameter > 0
                                      ? manifest.ly / manifest.small_diameter
                                      : 0.0;
  std::vector<StageFile> stages;
  for (const auto& s : manifest.stages)
    if (s.status == "done")
      stages.push_back({s.rate, (fs::path(member.directory) / s.directory / *file).string(),
                        gamma_per_strain});
  return stages;
}

std::string plus_minus(const Estimate& e) {
  return fmt::format("{:.4g} ± {:.2g}", e.value, e.error);
}

const std::vector<double>& csv_column(const std::map<std::string, std::vector<double>>& table,
                                      const std::string& name, const std::string& path) {
  const auto it = table.find(name);
  if (it == table.end()) throw InputError(path, 0, name, "the file has no column '" + name + "'");
  return it->second;
}

}  // namespace dstmd
