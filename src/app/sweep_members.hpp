// What the analyses of a sweep directory share (private to src/app): its members (one for
// a sweep, each member of an ensemble) and the CSV tables the sinks write.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/analysis/estimate.hpp>
#include <dstmd/app/profile.hpp>

namespace dstmd {

struct SweepMember {
  std::string directory;
  /// The member's settings without system.seed: members with equal labels are replicas
  /// ("" for a plain sweep).
  std::string label;
};

/// The members of DIR; throws InputError naming DIR when it holds no sweep or ensemble.
std::vector<SweepMember> sweep_members(const std::string& dir);

/// One finished stage of a member and the path of one of its outputs.
struct StageFile {
  double rate = 0;
  std::string path;
  /// Ly / d_small from the manifest: the paper's gamma per unit of true strain (0 in a
  /// manifest that does not record the box).
  double gamma_per_strain = 0;
};

/// The finished stages of `member` with the path of the output `file_of` names in its
/// profile. A member that writes no such output gets the note "<dir>: <missing>"; one that
/// has not started gets "<dir>: not started" if note_not_started.
std::vector<StageFile> finished_stage_files(
    const SweepMember& member,
    const std::function<std::optional<std::string>(const RunProfile&)>& file_of,
    const std::string& missing, bool note_not_started, std::vector<std::string>& notes);

/// "value ± error" for reports.
std::string plus_minus(const Estimate& e);

/// A CSV with a header line (comment lines '#' skipped) as columns by name; throws
/// InputError naming the file and line of a malformed row.
std::map<std::string, std::vector<double>> read_csv_columns(const std::string& path);
/// The column `name` of a table read from `path`; InputError naming both if it is missing.
const std::vector<double>& csv_column(const std::map<std::string, std::vector<double>>& table,
                                      const std::string& name, const std::string& path);

}  // namespace dstmd
