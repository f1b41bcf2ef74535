#include <dstmd/app/checkpoint_pair.hpp>

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <dstmd/core/input_error.hpp>

namespace dstmd {

namespace fs = std::filesystem;

std::optional<FoundCheckpoint> newest_usable_checkpoint(
    const std::vector<std::string>& paths,
    const std::function<bool(const CheckpointContent&)>& belongs,
    std::vector<std::string>& messages) {
  std::optional<FoundCheckpoint> best;
  for (const auto& path : paths) {
    std::error_code ec;
    if (!fs::exists(path, ec)) continue;
    try {
      CheckpointContent c = read_checkpoint(path);
      if (!belongs(c)) {
        messages.push_back(fmt::format(
            "checkpoint '{}' was written by another profile than this stage's; not used", path));
        continue;
      }
      if (!best || c.snapshot.step > best->content.snapshot.step)
        best = FoundCheckpoint{path, std::move(c)};
    } catch (const InputError& e) {
      messages.push_back(fmt::format("checkpoint '{}' is not usable: {}", path, e.what()));
    }
  }
  return best;
}

CheckpointPair::CheckpointPair(const std::string& directory)
    : newest_((fs::path(directory) / "checkpoint.ckpt").string()),
      previous_((fs::path(directory) / "checkpoint.prev.ckpt").string()) {}

void CheckpointPair::write(const Simulation& sim, const std::string& profile_text) const {
  std::error_code ec;
  if (fs::exists(newest_, ec) && std::rename(newest_.c_str(), previous_.c_str()) != 0)
    throw std::runtime_error(fmt::format("cannot rename checkpoint '{}' to '{}': {}", newest_,
                                         previous_, std::strerror(errno)));
  write_checkpoint(newest_, sim, profile_text);
}

void CheckpointPair::remove() const {
  std::error_code ec;
  fs::remove(newest_, ec);
  fs::remove(previous_, ec);
  fs::remove(newest_ + ".tmp", ec);
}

}  // namespace dstmd
