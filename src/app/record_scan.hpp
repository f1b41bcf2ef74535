// Scanning an output file that a resume appends to (output_sink.hpp, prepare_resume).
#pragma once

#include <cstdint>
#include <dstmd/app/output_sink.hpp>
#include <functional>
#include <optional>
#include <string>

namespace dstmd {

/// A decimal step number filling all of `s`.
std::optional<std::int64_t> parse_step(const std::string& s);

/// A text file made of a fixed header, then records of `lines` lines each.
struct LineRecordFormat {
  std::string what;    ///< "observables file", for messages
  std::string header;  ///< the exact text before the first record (may be empty)
  std::size_t lines = 1;
  /// The step of a record, from its first line; nullopt if the line cannot start one.
  std::function<std::optional<std::int64_t>(const std::string& line)> step_of;
  /// Whether a later line of a record belongs to the record of `step` (default: any).
  std::function<bool(const std::string& line, std::int64_t step)> belongs;
};

/// The cut of `path` at `checkpoint_step`: records after it, and a last record that is
/// incomplete or malformed (a crash while writing), are dropped. Throws the InputError of
/// `error` (about `key`) if the header differs or the steps are not increasing.
RecordCut scan_line_records(const std::string& path, const LineRecordFormat& format,
                            std::int64_t checkpoint_step, const std::string& key,
                            const InputErrorAt& error);

}  // namespace dstmd
