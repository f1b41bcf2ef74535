// Compact tangential-history map keyed by particle-id pairs (SPEC.md section 1).
//
// The per-step loop never touches this map: it reads the history from dense arrays beside
// the Verlet list. At a list rebuild the old list's non-zero histories are stored here,
// keyed by (min id, max id) with the vector oriented from the max-id particle to the
// min-id particle (xi is odd under i <-> j), and the new list looks them up. So the history
// survives rebuilds, wrapping across the boundary and re-sorting of particles.
//
// Memory: open addressing with linear probing, one 24-byte slot (8-byte key, two doubles),
// capacity the smallest power of two >= 2 n + 1 for n stored contacts (load <= 1/2):
// between 48 and 96 bytes per stored contact (55 measured at phi = 0.81, N = 16384). The
// dense per-pair history beside the Verlet list costs 16 bytes per candidate pair.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dstmd {

struct HistoryVector {
  double x = 0.0, y = 0.0;
};

class TangentialHistoryMap {
 public:
  /// The largest particle id a key can hold (ids lie in [0, kMaxId]); the readers of data
  /// files and checkpoints refuse larger ones.
  static constexpr std::int64_t kMaxId = 0xFFFFFFFE;
  /// Key of the unordered pair; ids must lie in [0, kMaxId].
  static std::uint64_t key(std::int64_t id_a, std::int64_t id_b);
  /// +1 if the history of the ordered pair (a, b) equals the stored vector, -1 if opposite.
  static double orientation(std::int64_t id_a, std::int64_t id_b) { return id_a < id_b ? 1.0 : -1.0; }

  /// Remove all entries and make room for `expected` entries without rehashing.
  void clear_and_reserve(std::size_t expected);
  /// Store the history of the ordered pair (a, b). A pair may be stored only once.
  void insert(std::int64_t id_a, std::int64_t id_b, HistoryVector xi_ab);
  /// History of the ordered pair (a, b), or zero if absent.
  HistoryVector find(std::int64_t id_a, std::int64_t id_b) const;

  std::size_t size() const { return count_; }
  std::size_t capacity() const { return slots_.size(); }
  std::size_t bytes() const { return slots_.size() * sizeof(Slot); }

 private:
  struct Slot {
    std::uint64_t key;
    double x, y;
  };
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  std::size_t slot_of(std::uint64_t key) const;

  std::vector<Slot> slots_;
  std::size_t count_ = 0;
  unsigned shift_ = 64;
};

}  // namespace dstmd
