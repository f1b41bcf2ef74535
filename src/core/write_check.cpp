#include <dstmd/core/write_check.hpp>

#include <filesystem>

#include <dstmd/core/input_error.hpp>

namespace dstmd {

RecordFile open_record_file(const std::string& path, const char* what, bool overwrite,
                            bool append) {
  const bool exists = std::filesystem::exists(path);
  if (exists && !overwrite && !append)
    throw InputError(path, 0, "", "output file exists; refusing to overwrite (use --overwrite)");
  RecordFile r;
  r.file = std::fopen(path.c_str(), append ? "a" : "w");
  if (!r.file)
    throw InputError(path, 0, "",
                     std::string("cannot open ") + what + " for writing: " + std::strerror(errno));
  r.needs_header = !append || !exists;
  return r;
}

}  // namespace dstmd
