// The wall-time checkpoints of a stage in progress: the newest and the one before it, so
// that a newest one found corrupt (a disk error, a crash inside the file system) still
// leaves a state to continue from. Each write replaces the older one:
//   rename newest -> previous, then write newest (io/checkpoint.hpp: temp file + fsync +
//   rename)
// so at every moment at least one complete checkpoint exists once one was written.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/engine/simulation.hpp>
#include <dstmd/io/checkpoint.hpp>

namespace dstmd {

/// A checkpoint read back, with the file it came from.
struct FoundCheckpoint {
  std::string path;
  CheckpointContent content;
};

/// The newest usable checkpoint among `paths`: readable (io/checkpoint.hpp checks it whole)
/// and `belongs` to the stage (its profile); the highest step wins. Every file that exists and is
/// not usable gets a line in `messages` saying why.
std::optional<FoundCheckpoint> newest_usable_checkpoint(
    const std::vector<std::string>& paths,
    const std::function<bool(const CheckpointContent&)>& belongs,
    std::vector<std::string>& messages);

class CheckpointPair {
 public:
  /// `<directory>/checkpoint.ckpt` and `<directory>/checkpoint.prev.ckpt`.
  explicit CheckpointPair(const std::string& directory);

  const std::string& newest() const { return newest_; }
  const std::string& previous() const { return previous_; }
  /// Keep the newest as the previous one, then write the state as the newest.
  void write(const Simulation& sim, const std::string& profile_text) const;
  /// Both files (and a temporary left by a crash): after the stage's final checkpoint.
  void remove() const;

 private:
  std::string newest_, previous_;
};

}  // namespace dstmd
