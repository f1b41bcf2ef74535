#include "record_scan.hpp"

#include <filesystem>
#include <fstream>

namespace dstmd {

std::optional<std::int64_t> parse_step(const std::string& s) {
  if (s.empty()) return std::nullopt;
  std::size_t used = 0;
  try {
    const long long v = std::stoll(s, &used);
    if (used != s.size()) return std::nullopt;
    return static_cast<std::int64_t>(v);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

RecordCut scan_line_records(const std::string& path, const LineRecordFormat& format,
                            std::int64_t checkpoint_step, const std::string& key,
                            const InputErrorAt& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw error(key, "cannot read " + format.what + " '" + path + "'");
  std::string head(format.header.size(), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (static_cast<std::size_t>(in.gcount()) != head.size() || head != format.header)
    throw error(key, "'" + path +
                         "' does not start with the header this run writes; it was not "
                         "written by this run (or with other settings)");
  RecordCut cut;
  std::uintmax_t pos = head.size();
  std::string line;
  for (;;) {
    const std::uintmax_t record_start = pos;
    if (!std::getline(in, line)) break;
    bool complete = !in.eof();
    pos += line.size() + 1;
    const std::optional<std::int64_t> n = format.step_of(line);
    for (std::size_t k = 1; k < format.lines && complete && n; ++k) {
      if (!std::getline(in, line) || in.eof() || (format.belongs && !format.belongs(line, *n))) {
        complete = false;
        break;
      }
      pos += line.size() + 1;
    }
    if (!complete || !n || *n > checkpoint_step) {
      cut.offset = record_start;
      return cut;
    }
    if (cut.last_kept && *n <= *cut.last_kept)
      throw error(key, "'" + path + "' has records out of order (step " + std::to_string(*n) +
                           " after " + std::to_string(*cut.last_kept) +
                           "); it was not written by this run");
    cut.last_kept = *n;
  }
  cut.offset = std::filesystem::file_size(path);
  return cut;
}

}  // namespace dstmd
