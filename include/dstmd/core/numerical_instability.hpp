// The error a step throws when it finds a blown-up integration.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace dstmd {

/// The integration has left any physical trajectory: a position became non-finite or a
/// particle moved more than half a box side between two steps' list checks. Thrown from the
/// step that finds it; the engine's state is then garbage (outputs written before are not).
class NumericalInstability : public std::runtime_error {
 public:
  NumericalInstability(std::int64_t step, const std::string& what)
      : std::runtime_error("numerical instability at step " + std::to_string(step) + ": " + what),
        step_(step),
        detail_(what) {}
  /// The step whose state was found broken.
  std::int64_t step() const { return step_; }
  /// what() without the "numerical instability at step N: " prefix.
  const std::string& detail() const { return detail_; }

 private:
  std::int64_t step_;
  std::string detail_;
};

}  // namespace dstmd
