// Deep overlaps by a spatial hash (see deep_overlap.hpp).
#include "deep_overlap.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace dstmd {

std::optional<std::pair<std::size_t, std::size_t>> find_deep_overlap(const Particles& p,
                                                                     double lx, double ly,
                                                                     double tilt,
                                                                     double fraction) {
  const std::size_t n = p.size();
  if (n < 2) return std::nullopt;
  double r_max = 0.0;
  for (std::size_t k = 0; k < n; ++k) r_max = std::max(r_max, p.radius[k]);
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = p.x[k] - lx * std::floor(p.x[k] / lx);
    if (!(x[k] >= 0.0 && x[k] < lx)) x[k] = 0.0;
  }
  const auto too_close = [&](std::size_t i, std::size_t j) {
    double dy = p.y[i] - p.y[j];
    const double ky = std::round(dy / ly);
    dy -= ky * ly;
    double dx = x[i] - x[j] - ky * tilt;
    dx -= lx * std::round(dx / lx);
    const double limit = fraction * (p.radius[i] + p.radius[j]);
    return dx * dx + dy * dy < limit * limit;
  };
  // Cells at least the largest distance searched wide, and no more cells than particles.
  const double side = std::max(2.0 * fraction * r_max, std::sqrt(lx * ly / static_cast<double>(n)));
  const double fx = std::floor(lx / side), fy = std::floor(ly / side);
  if (!(fx >= 3 && fy >= 3)) {
    // A box a few cells wide: few particles, unless the file is garbage anyway.
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j)
        if (too_close(i, j)) return std::make_pair(i, j);
    return std::nullopt;
  }
  const std::int64_t nx = static_cast<std::int64_t>(fx), ny = static_cast<std::int64_t>(fy);
  const double wx = lx / static_cast<double>(nx), wy = ly / static_cast<double>(ny);
  const auto column = [&](double xv) {
    const std::int64_t c = static_cast<std::int64_t>(std::floor(xv / wx));
    return ((c % nx) + nx) % nx;
  };
  const auto row = [&](double yv) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(yv / wy)), 0, ny - 1);
  };
  // Counting sort of the particles by cell.
  std::vector<std::int64_t> cell(n);
  std::vector<std::size_t> start(static_cast<std::size_t>(nx * ny) + 1, 0), order(n);
  for (std::size_t k = 0; k < n; ++k) {
    cell[k] = row(p.y[k]) * nx + column(x[k]);
    ++start[static_cast<std::size_t>(cell[k]) + 1];
  }
  for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < n; ++k) order[fill[static_cast<std::size_t>(cell[k])]++] = k;
  }
  std::optional<std::pair<std::size_t, std::size_t>> found;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t cy = row(p.y[i]);
    for (std::int64_t dr = -1; dr <= 1; ++dr) {
      std::int64_t r = cy + dr;
      double xq = x[i];
      // The row across the y boundary holds images shifted by the tilt.
      if (r < 0) {
        r += ny;
        xq += tilt;
      } else if (r >= ny) {
        r -= ny;
        xq -= tilt;
      }
      const std::int64_t cq = column(xq - lx * std::floor(xq / lx));
      for (std::int64_t dc = -1; dc <= 1; ++dc) {
        const std::int64_t c = r * nx + ((cq + dc) % nx + nx) % nx;
        for (std::size_t q = start[static_cast<std::size_t>(c)];
             q < start[static_cast<std::size_t>(c) + 1]; ++q) {
          const std::size_t j = order[q];
          if (j <= i || !too_close(i, j)) continue;
          if (!found || std::make_pair(i, j) < *found) found = std::make_pair(i, j);
        }
      }
    }
    if (found) return found;
  }
  return found;
}

}  // namespace dstmd
