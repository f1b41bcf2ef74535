// Small text files of sweep and ensemble directories (private to src/app): profile.toml,
// sweep.json, ensemble.json.
#pragma once

#include <string>

namespace dstmd {

/// The whole file ("" if it cannot be read).
std::string read_text_file(const std::string& path);

/// Replace `path` by `text` through `<path>.tmp.<pid>` and a rename: a reader sees the old
/// or the new file, never part of one, and several processes (ranks) may write the same file
/// at once. Throws std::runtime_error naming the file and the system's reason.
void replace_text_file(const std::string& path, const std::string& text);

}  // namespace dstmd
