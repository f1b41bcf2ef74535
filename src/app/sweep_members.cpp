#include "sweep_members.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <dstmd/app/ensemble.hpp>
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

std::optional<MemberRecord> read_member(const SweepMember& member) {
  const std::string manifest = (fs::path(member.directory) / "sweep.json").string();
  std::error_code ec;
  if (!fs::exists(manifest, ec)) return std::nullopt;
  MemberRecord r;
  r.manifest = read_manifest(manifest);
  r.profile = parse_profile(r.manifest.profile, manifest, member.directory);
  return r;
}

const std::vector<double>& csv_column(const std::map<std::string, std::vector<double>>& table,
                                      const std::string& name, const std::string& path) {
  const auto it = table.find(name);
  if (it == table.end()) throw InputError(path, 0, name, "the file has no column '" + name + "'");
  return it->second;
}

}  // namespace dstmd
