#include <dstmd/engine/stream_balance.hpp>

#include <algorithm>

#include <dstmd/engine/stream_schedule.hpp>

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
  // chunk costs its thread busy / chunks. The boundary moves half-way to where both sides
  // would take equal times (at least one chunk, so that large N with many small chunks
  // converges in a few periods, not hundreds) if that shortens the slower side by more
  // than the hysteresis, else all the way if that does. A thread keeps at least one chunk, counted
  // on the split as already changed at the boundaries before (a thread between two moves must not
  // lose its last chunk twice).
  for (std::size_t b = 1; b + 1 < split_.size(); ++b) {
    const double left = busy_[b - 1].seconds, right = busy_[b].seconds;
    const std::size_t cl = split_[b] - split_[b - 1], cr = split_[b + 1] - split_[b];
    const double slower = std::max(left, right);
    if (!(slower > 0.0) || cl == 0 || cr == 0) continue;
    const double rate_l = left / static_cast<double>(cl), rate_r = right / static_cast<double>(cr);
    // Chunks for the left side at equal times: cl' rate_l = (cl + cr - cl') rate_r.
    const double even = static_cast<double>(cl + cr) * rate_r / (rate_l + rate_r);
    const auto left_now = static_cast<std::ptrdiff_t>(next[b] - next[b - 1]);
    // Half-way first (damps the response to noisy measurements), else all the way.
    for (const double fraction : {0.5, 1.0}) {
      const double want = fraction * (even - static_cast<double>(cl));
      auto chunks = static_cast<std::ptrdiff_t>(want);  // towards zero
      if (chunks == 0) chunks = want > 0.0 ? 1 : -1;
      chunks = std::min(chunks, static_cast<std::ptrdiff_t>(cr) - 1);  // a chunk stays on
      chunks = std::max(chunks, 1 - left_now);                         // each side
      if (chunks == 0) break;
      const double m = static_cast<double>(chunks);
      const double after = std::max(left + m * rate_l, right - m * rate_r);
      if (after < slower * (1.0 - kHysteresis)) {
        next[b] = static_cast<std::size_t>(static_cast<std::ptrdiff_t>(next[b]) + chunks);
        changed = true;
        break;
      }
    }
  }
  split_ = std::move(next);
  for (Busy& b : busy_) b.seconds = 0.0;
  steps_ = 0;
  return changed;
}

}  // namespace dstmd
