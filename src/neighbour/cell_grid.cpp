#include <dstmd/neighbour/cell_grid.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <dstmd/core/aligned_vector.hpp>
#include "parallel_counting_sort.hpp"
#include <dstmd/core/shift_table.hpp>

namespace dstmd {

namespace {
int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
}  // namespace

bool CellGrid::fits(const LeesEdwardsBox& box, double max_cutoff) {
  return std::floor(box.lx() / max_cutoff) >= 4 && std::floor(box.ly() / max_cutoff) >= 3;
}

int CellGrid::cell_of(double x, double y) const {
  int cx = static_cast<int>(x / wx_);
  int cy = static_cast<int>(y / wy_);
  if (cx >= nx_) cx = nx_ - 1;  // x just below Lx can round up
  if (cy >= ny_) cy = ny_ - 1;
  return cy * nx_ + cx;
}

void CellGrid::bin(const double* x, const double* y, std::size_t n, const LeesEdwardsBox& box,
                   double max_cutoff) {
  if (!fits(box, max_cutoff))
    throw std::invalid_argument("box too small for a cell grid of width " +
                                std::to_string(max_cutoff));
  box_ = box;
  // Cells at least a cutoff wide find every pair. In a sparse box (a dilute gas, or a box
  // 1e150 wide in a corrupt input) cells a cutoff wide would outnumber the particles without
  // bound, and their count overflow an int: wider cells, at most ~4 per particle, find the
  // same pairs. Dense packings (~0.5 cells per particle at phi = 0.8) never reach the cap.
  double fx = std::floor(box.lx() / max_cutoff), fy = std::floor(box.ly() / max_cutoff);
  const double max_cells = 4.0 * static_cast<double>(n) + 64.0;
  while (fx * fy > max_cells && (fx >= 8.0 || fy >= 6.0)) {
    if (fx >= 8.0 && (fx >= fy || fy < 6.0))
      fx = std::floor(0.5 * fx);
    else
      fy = std::floor(0.5 * fy);
  }
  nx_ = static_cast<int>(fx);
  ny_ = static_cast<int>(fy);
  wx_ = box.lx() / nx_;
  wy_ = box.ly() / ny_;
  const std::size_t ncell = static_cast<std::size_t>(nx_) * ny_;
  std::vector<std::uint32_t>& cell = cell_;  // scratch kept: no fresh pages per rebuild
  cell.resize(n);
  const std::int64_t ni = static_cast<std::int64_t>(n);
  std::int64_t outside = ni;  // the first particle outside the primary cell, if any
#pragma omp parallel for schedule(static) reduction(min : outside)
  for (std::int64_t p = 0; p < ni; ++p) {
    if (!(x[p] >= 0.0 && x[p] < box.lx() && y[p] >= 0.0 && y[p] < box.ly())) {
      outside = std::min(outside, p);
      cell[p] = 0;
    } else {
      cell[p] = static_cast<std::uint32_t>(cell_of(x[p], y[p]));
    }
  }
  if (outside < ni)
    throw std::logic_error("CellGrid::bin: particle " + std::to_string(outside) +
                           " outside the primary cell");
  order_.resize(n);
  std::uint32_t* order = order_.data();
  parallel_counting_sort(
      n, ncell, [&](std::size_t p) { return cell[p]; },
      [&](std::size_t p, std::uint32_t slot) { order[slot] = static_cast<std::uint32_t>(p); },
      start_, counts_);
}

void CellGrid::candidate_pairs(const double* x, const double* y, const double* radius,
                               double offset, double skin, std::vector<CandidatePair>& out,
                               const std::int64_t* id) const {
  // Rows are scanned in fixed blocks over the threads, each block into its own buffer;
  // concatenated in block order the output is the serial order for any thread count.
  constexpr int kRowsPerBlock = 2;
  const int blocks = (ny_ + kRowsPerBlock - 1) / kRowsPerBlock;
  block_pairs_.resize(static_cast<std::size_t>(blocks));
  block_counts_.resize(static_cast<std::size_t>(blocks));
#pragma omp parallel for schedule(static)
  for (int b = 0; b < blocks; ++b) {
    const int last = (b + 1) * kRowsPerBlock < ny_ ? (b + 1) * kRowsPerBlock : ny_;
    block_counts_[static_cast<std::size_t>(b)] =
        scan_rows(x, y, radius, id, offset, skin, b * kRowsPerBlock, last,
                  block_pairs_[static_cast<std::size_t>(b)]);
  }
  std::size_t total = 0;
  for (std::size_t count : block_counts_) total += count;
  out.clear();
  reserve_with_headroom(out, total);
  for (std::size_t b = 0; b < block_pairs_.size(); ++b)
    out.insert(out.end(), block_pairs_[b].begin(),
               block_pairs_[b].begin() + static_cast<std::ptrdiff_t>(block_counts_[b]));
}

std::size_t CellGrid::scan_rows(const double* x, const double* y, const double* radius,
                                const std::int64_t* id, double offset, double skin,
                                int first_row, int end_row,
                                std::vector<CandidatePair>& out) const {
  const double lx = box_.lx(), ly = box_.ly();
  // Offset in units of columns: the image of bottom-row column c lies over columns
  // c + a (+ a fraction). See the header for the 4-column stencil.
  const int a = static_cast<int>(std::floor(offset / wx_));
  // The particles a cell's particles are tested against, in one flat list: the cell's own
  // particles first, then those of its stencil cells with their image shift applied once.
  // Particle k of the cell tests entries k + 1 onwards, i.e. later particles of its own
  // cell, then the stencil, in the order of the per-cell loops this replaces; one short
  // loop per particle instead of five (each mispredicted at its exit), and a branch-free
  // accept: every candidate is written, and the count advances only for a pair in range.
  // With ids, a pair is written in canonical orientation (by masks, no branch: which end has
  // the smaller id is a coin toss in cell order), and its shift is then that of the other
  // end's image, precomputed per entry.
  struct Entry {
    double x, y, radius;
    std::int64_t id;
    std::int32_t index;
    std::uint8_t shift, flipped_shift;
  };
  std::vector<Entry> flat;
  flat.reserve(64);
  auto add_cell = [&](int cell, int kx, int ky) {
    const double sx = kx * lx + ky * offset, sy = ky * ly;
    const std::uint8_t k = shift_index(kx, ky), k_flipped = shift_index(-kx, -ky);
    for (std::size_t q = start_[cell]; q < start_[cell + 1]; ++q) {
      const std::uint32_t pj = order_[q];
      flat.push_back({x[pj] + sx, y[pj] + sy, radius[pj], id ? id[pj] : 0,
                      static_cast<std::int32_t>(pj), k, k_flipped});
    }
  };
  // out keeps its size between rebuilds (a high-water mark, never cleared: growing it
  // zero-fills), and only its first `count` entries are pairs.
  std::size_t count = 0;
  for (int cy = first_row; cy < end_row; ++cy) {
    for (int cx = 0; cx < nx_; ++cx) {
      const int c = cy * nx_ + cx;
      const std::size_t own = start_[c + 1] - start_[c];
      if (own == 0) continue;
      flat.clear();
      add_cell(c, 0, 0);
      {  // right neighbour in the same row
        const int ux = cx + 1, kx = floor_div(ux, nx_);
        add_cell(cy * nx_ + (ux - kx * nx_), kx, 0);
      }
      if (cy + 1 < ny_) {
        for (int dxc = -1; dxc <= 1; ++dxc) {
          const int ux = cx + dxc, kx = floor_div(ux, nx_);
          add_cell((cy + 1) * nx_ + (ux - kx * nx_), kx, 0);
        }
      } else {
        // Top row: the row above is the bottom row's image, shifted by the offset.
        for (int ux = cx - a - 2; ux <= cx - a + 1; ++ux) {
          const int kx = floor_div(ux, nx_);
          add_cell(ux - kx * nx_, kx, 1);
        }
      }
      // Room for every candidate of this cell, written unconditionally.
      const std::size_t most = own * flat.size();
      if (out.size() < count + most) out.resize(2 * (count + most) + 64);
      CandidatePair* slot = out.data();
      const Entry* f = flat.data();
      const std::size_t nf = flat.size();
      for (std::size_t k = 0; k < own; ++k) {
        const double xi = f[k].x, yi = f[k].y, ri = f[k].radius;
        const std::int64_t idi = f[k].id;
        const std::int32_t pi = f[k].index;
        for (std::size_t q = k + 1; q < nf; ++q) {
          const double dx = xi - f[q].x, dy = yi - f[q].y;
          const double cut = ri + f[q].radius + skin;
          // The swap as masks: written as selects, GCC emits a branch on the coin toss.
          const std::int32_t flip = -static_cast<std::int32_t>(idi > f[q].id);
          const std::int32_t pj = f[q].index, swap = (pi ^ pj) & flip;
          const std::uint8_t k = f[q].shift, kf = f[q].flipped_shift;
          slot[count] = {pi ^ swap, pj ^ swap,
                         static_cast<std::uint8_t>(k ^ ((k ^ kf) & static_cast<std::uint8_t>(flip)))};
          count += dx * dx + dy * dy < cut * cut;
        }
      }
    }
  }
  return count;
}

void brute_force_pairs(const double* x, const double* y, const double* radius, std::size_t n,
                       const LeesEdwardsBox& box, double offset, double skin,
                       std::vector<CandidatePair>& out) {
  out.clear();
  const double lx = box.lx(), ly = box.ly();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double cut = radius[i] + radius[j] + skin;
      for (int ky = -1; ky <= 1; ++ky) {
        for (int kx = -2; kx <= 2; ++kx) {
          const double dx = x[i] - (x[j] + (kx * lx + ky * offset));
          const double dy = y[i] - (y[j] + ky * ly);
          if (dx * dx + dy * dy < cut * cut)
            out.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j),
                           shift_index(kx, ky)});
        }
      }
    }
  }
}

}  // namespace dstmd
