#include "stream_balance.hpp"

#include <algorithm>

#include "stream_schedule.hpp"

namespace dstmd {

void StreamBalancer::reset(int threads, std::size_t chunks) {
  busy_.assign(static_cast<std::size_t>(threads), Busy{});
  split_ = even_split(chunks, threads);
  steps_ = 0;
}

bool StreamBalancer::end_step() {
  if (++steps_ < kPeriod) return false;
  bool changed = false;
  std::vector<std::size_t> next = split_;
  // Each boundary b between threads l = b - 1 and r = b on this period's measurements: a
  // chunk costs its thread busy / chunks. A thread keeps at least one chunk, counted on
  // the split as already changed at the boundaries before (a thread between two moves
  // must not lose its last chunk twice).
  for (std::size_t b = 1; b + 1 < split_.size(); ++b) {
    const double left = busy_[b - 1].seconds, right = busy_[b].seconds;
    const std::size_t cl = split_[b] - split_[b - 1], cr = split_[b + 1] - split_[b];
    const double slower = std::max(left, right);
    if (!(slower > 0.0)) continue;
    if (right > left && cr > 1 && cl > 0) {
      const double after =
          std::max(left + left / static_cast<double>(cl), right - right / static_cast<double>(cr));
      if (after < slower * (1.0 - kHysteresis)) next[b] += 1, changed = true;
    } else if (left > right && next[b] - next[b - 1] > 1 && cr > 0) {
      const double after =
          std::max(right + right / static_cast<double>(cr), left - left / static_cast<double>(cl));
      if (after < slower * (1.0 - kHysteresis)) next[b] -= 1, changed = true;
    }
  }
  split_ = std::move(next);
  for (Busy& b : busy_) b.seconds = 0.0;
  steps_ = 0;
  return changed;
}

}  // namespace dstmd
