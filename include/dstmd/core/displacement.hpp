// Non-affine displacements since a list build and the skin check they feed (SPEC.md
// section 3): measured by the particle pass, read by the neighbour lists.
#pragma once

#include <cmath>
#include <cstddef>

namespace dstmd {

/// The two largest squared non-affine displacements since the last list build (the skin
/// criterion of NeighbourSearch needs the two particles that moved most).
struct DisplacementMaxima {
  double first = 0.0, second = 0.0;
  /// NaN-sticky: a NaN displacement (a blown-up integration) must reach the skin check,
  /// which then reports it (NumericalInstability); comparisons alone would drop it.
  void add(double u2) {
    if (first != first) return;
    if (u2 != u2) {
      first = second = u2;
      return;
    }
    if (u2 > second) {
      if (u2 > first) {
        second = first;
        first = u2;
      } else {
        second = u2;
      }
    }
  }
  void merge(const DisplacementMaxima& o) {
    add(o.first);
    add(o.second);
  }
};

/// The skin check of a list built with `skin` (SPEC.md section 3): true once two particles
/// may together have closed it, |u_1| + |u_2| + |gamma| (2 R_max + skin) >= skin, with u_1,
/// u_2 the two largest non-affine displacements since the build and gamma the strain since.
/// A NaN displacement counts as closed.
inline bool skin_used_up(const DisplacementMaxima& m, double gamma, double max_radius,
                         double skin) {
  return !(std::sqrt(m.first) + std::sqrt(m.second) +
               std::fabs(gamma) * (2.0 * max_radius + skin) <
           skin);
}

/// The affine reference of a skin measurement: positions at a list build (after its wrap)
/// and the strain accumulated since. Without positions (x0 null) nothing is measured. With
/// `weight` (0 or 1 per particle; the near list's), a particle of weight 0 counts for
/// nothing unless its displacement is not finite (0 x NaN is NaN).
struct DisplacementReference {
  const double* x0 = nullptr;
  const double* y0 = nullptr;
  double gamma = 0.0;
  const double* weight = nullptr;
};

/// |u|^2 of particle k against reference r: u = (x - x0 - gamma y0, y - y0).
inline double non_affine_displacement_sq(double x, double y, const DisplacementReference& r,
                                         std::size_t k) {
  const double ux = x - r.x0[k] - r.gamma * r.y0[k];
  const double uy = y - r.y0[k];
  return ux * ux + uy * uy;
}

/// One pass's measurements for the two lists the skin checks watch: the Verlet list and
/// its pruned near list (near_list.hpp).
struct SkinMaxima {
  DisplacementMaxima list, near;
  void merge(const SkinMaxima& o) {
    list.merge(o.list);
    near.merge(o.near);
  }
};

}  // namespace dstmd
