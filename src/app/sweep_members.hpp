// What the analyses of a sweep directory share (private to src/app): its members (one for
// a sweep, each member of an ensemble) and the CSV tables the sinks write.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/app/profile.hpp>
#include <dstmd/app/sweep_manifest.hpp>

namespace dstmd {

struct SweepMember {
  std::string directory;
  /// The member's settings without system.seed: members with equal labels are replicas
  /// ("" for a plain sweep).
  std::string label;
};

/// The members of DIR; throws InputError naming DIR when it holds no sweep or ensemble.
std::vector<SweepMember> sweep_members(const std::string& dir);

/// A member's manifest and profile (its outputs' names), or nothing before it started.
struct MemberRecord {
  SweepManifest manifest;
  RunProfile profile;
};
std::optional<MemberRecord> read_member(const SweepMember& member);

/// A CSV with a header line (comment lines '#' skipped) as columns by name; throws
/// InputError naming the file and line of a malformed row.
std::map<std::string, std::vector<double>> read_csv_columns(const std::string& path);
/// The column `name` of a table read from `path`; InputError naming both if it is missing.
const std::vector<double>& csv_column(const std::map<std::string, std::vector<double>>& table,
                                      const std::string& name, const std::string& path);

}  // namespace dstmd
