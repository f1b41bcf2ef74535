// Cell grid with sheared images: candidate pairs within a cutoff (SPEC.md section 3).
//
// All particles must lie in the primary cell [0, Lx) x [0, Ly) when the grid is built.
// Cells are at least `max_cutoff` wide, so a half stencil of 4 neighbour cells finds every
// pair in the interior. The top row sees the bottom row through the Lees–Edwards image
// shifted by the offset s, which is in general not a multiple of the cell width: there the
// stencil spans 4 bottom-row columns instead of 3.
#pragma once

#include <cstdint>
#include <vector>

#include <dstmd/core/lees_edwards_box.hpp>

namespace dstmd {

struct CandidatePair {
  std::int32_t i, j;
  std::uint8_t shift;
};

class CellGrid {
 public:
  /// True if the box admits a grid (>= 4 columns and >= 3 rows of width >= max_cutoff).
  static bool fits(const LeesEdwardsBox& box, double max_cutoff);

  /// Bin n particles. Throws if a particle lies outside the primary cell.
  void bin(const double* x, const double* y, std::size_t n, const LeesEdwardsBox& box,
           double max_cutoff);
  /// Particle indices in cell-major order (a counting sort): the permutation used to sort
  /// particles for locality.
  const std::vector<std::uint32_t>& cell_order() const { return order_; }

  /// All pairs (i, j-image) with |r_ij| < radius_i + radius_j + skin, each once, for the
  /// offset `offset` (in [0, Lx)). Pairs are emitted cell by cell in a fixed order (the
  /// same for any thread count; rows are scanned in parallel). With `id`, each pair comes
  /// in canonical orientation, id[i] < id[j] (the shift is then that of j's image seen from
  /// i); without, i is the particle whose cell was scanned. Not reentrant.
  void candidate_pairs(const double* x, const double* y, const double* radius, double offset,
                       double skin, std::vector<CandidatePair>& out,
                       const std::int64_t* id = nullptr) const;

  int columns() const { return nx_; }
  int rows() const { return ny_; }

 private:
  int cell_of(double x, double y) const;
  /// Pairs found from the cells of rows [first_row, end_row), in scan order: the first
  /// `count` (returned) entries of `out`, which is grown as needed and never shrunk.
  std::size_t scan_rows(const double* x, const double* y, const double* radius, const std::int64_t* id,
                 double offset, double skin, int first_row, int end_row,
                 std::vector<CandidatePair>& out) const;
  LeesEdwardsBox box_;
  int nx_ = 0, ny_ = 0;
  double wx_ = 0, wy_ = 0;
  std::vector<std::uint32_t> start_;  // cell c holds order_[start_[c] .. start_[c+1])
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> cell_, counts_;  // scratch of bin, kept between rebuilds
  mutable std::vector<std::vector<CandidatePair>> block_pairs_;  // scratch of candidate_pairs
  mutable std::vector<std::size_t> block_counts_;
};

/// O(N^2) reference: every pair with its minimum image, |r_ij| < R_i + R_j + skin.
/// Requires Lx, Ly > 2 max cutoff (one image at most in range). Pairs are emitted with
/// i < j in index order.
void brute_force_pairs(const double* x, const double* y, const double* radius, std::size_t n,
                       const LeesEdwardsBox& box, double offset, double skin,
                       std::vector<CandidatePair>& out);

}  // namespace dstmd
