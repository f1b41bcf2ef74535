#include <dstmd/app/output_sink.hpp>
#include <filesystem>

namespace dstmd {
namespace {

namespace fs = std::filesystem;

/// floor(a / b) * b for b > 0 (steps may be negative: a data file's timestep).
std::int64_t multiple_at_or_below(std::int64_t a, std::int64_t b) {
  std::int64_t m = a / b * b;
  if (m > a) m -= b;
  return m;
}

}  // namespace

std::optional<std::int64_t> OutputSchedule::next(std::int64_t after, std::int64_t last) const {
  std::optional<std::int64_t> n;
  if (every > 0) {
    const std::int64_t m = multiple_at_or_below(after - origin, every) + every + origin;
    if (m <= last) n = m;
  }
  if (at_last && after < last && (!n || last < *n)) n = last;
  return n;
}

std::optional<std::int64_t> OutputSchedule::last_due(std::int64_t first, std::int64_t step) const {
  if (every <= 0) return std::nullopt;
  const std::int64_t m = multiple_at_or_below(step - origin, every) + origin;
  if (m < first || (m == first && !at_first)) return std::nullopt;
  return m;
}

InputErrorAt plain_input_error(const std::string& source) {
  return [source](const std::string& key, const std::string& what) {
    return InputError(source, 0, key, what);
  };
}

void OutputSink::check_location(OpenMode mode, const InputErrorAt& error) const {
  std::error_code ec;
  const fs::path path(path_);
  const fs::path dir = path.parent_path();
  if (!dir.empty() && !fs::is_directory(dir, ec))
    throw error(file_key(), "the directory '" + dir.string() + "' of output file '" + path_ +
                                "' does not exist");
  if (fs::is_directory(path, ec))
    throw error(file_key(), "output file '" + path_ + "' is a directory");
  if (mode == OpenMode::create && fs::exists(fs::symlink_status(path, ec)))
    throw error(file_key(), "output file '" + path_ +
                                "' exists; refusing to overwrite it (use --overwrite to replace "
                                "it, or --resume to continue from the checkpoint)");
}

void OutputSink::prepare_resume(const Simulation& sim, std::int64_t first,
                                std::int64_t checkpoint_step, const InputErrorAt& error) {
  if (!appends_on_resume()) {
    if (is_resume_point()) last_record_ = checkpoint_step;
    return;
  }
  std::error_code ec;
  if (!fs::exists(path_, ec))
    throw error(file_key(), "cannot resume: '" + path_ + "' does not exist");
  const RecordCut cut = scan(sim, checkpoint_step, error);
  // The last record kept must be the last one this run wrote up to the checkpoint.
  const std::optional<std::int64_t> expected = schedule_.last_due(first, checkpoint_step);
  if (cut.last_kept != expected) {
    const auto name = [](std::optional<std::int64_t> s) {
      return s ? "step " + std::to_string(*s) : std::string("no record");
    };
    throw error(file_key(), "cannot resume: '" + path_ + "' has " + name(cut.last_kept) +
                                " as its last record up to the checkpoint step " +
                                std::to_string(checkpoint_step) + ", expected " + name(expected) +
                                "; it does not belong to this checkpoint");
  }
  cut_offset_ = cut.offset;
  last_record_ = cut.last_kept;
}

void OutputSink::cut_file() const { fs::resize_file(path_, cut_offset_); }

}  // namespace dstmd
