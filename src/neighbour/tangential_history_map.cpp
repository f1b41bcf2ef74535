#include <dstmd/neighbour/tangential_history_map.hpp>

#include <stdexcept>
#include <string>

namespace dstmd {

std::uint64_t TangentialHistoryMap::key(std::int64_t id_a, std::int64_t id_b) {
  const std::int64_t lo = id_a < id_b ? id_a : id_b;
  const std::int64_t hi = id_a < id_b ? id_b : id_a;
  if (lo < 0 || hi > kMaxId)
    throw std::out_of_range("particle id outside [0, 2^32-1) cannot key the history map");
  return (static_cast<std::uint64_t>(lo) << 32) | static_cast<std::uint64_t>(hi);
}

void TangentialHistoryMap::clear_and_reserve(std::size_t expected) {
  std::size_t cap = 16;
  unsigned bits = 4;
  while (cap < 2 * expected + 1) {
    cap *= 2;
    ++bits;
  }
  shift_ = 64 - bits;
  slots_.assign(cap, Slot{kEmpty, 0.0, 0.0});
  count_ = 0;
}

std::size_t TangentialHistoryMap::slot_of(std::uint64_t key) const {
  // Fibonacci hashing: multiplicative hash, top bits index the table.
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
}

void TangentialHistoryMap::insert(std::int64_t id_a, std::int64_t id_b, HistoryVector xi_ab) {
  if (2 * (count_ + 1) > slots_.size())
    throw std::logic_error("TangentialHistoryMap::insert beyond reserved capacity");
  const std::uint64_t k = key(id_a, id_b);
  const double sign = orientation(id_a, id_b);
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t s = slot_of(k);; s = (s + 1) & mask) {
    if (slots_[s].key == kEmpty) {
      slots_[s] = Slot{k, sign * xi_ab.x, sign * xi_ab.y};
      ++count_;
      return;
    }
    if (slots_[s].key == k)
      throw std::invalid_argument(
          "particles " + std::to_string(id_a) + " and " + std::to_string(id_b) +
          " touch through two periodic images at once: the box is smaller than twice their "
          "contact distance, which the id-keyed tangential history cannot represent; use a "
          "larger box (more particles)");
  }
}

HistoryVector TangentialHistoryMap::find(std::int64_t id_a, std::int64_t id_b) const {
  if (slots_.empty()) return {};
  const std::uint64_t k = key(id_a, id_b);
  const double sign = orientation(id_a, id_b);
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t s = slot_of(k);; s = (s + 1) & mask) {
    if (slots_[s].key == kEmpty) return {};
    if (slots_[s].key == k) return {sign * slots_[s].x, sign * slots_[s].y};
  }
}

}  // namespace dstmd
