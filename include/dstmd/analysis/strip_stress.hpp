// Local (strip) stress, flow and power: the paper's main analysis (SPEC.md section 5).
//
// Strips are rectangles spanning Lx, stacked along y, n = round(Ly / w_target) of equal
// width w = Ly / n. The contact stress of a strip is Irving–Kirkwood line splitting: contact
// c gives strip k the fraction l_k of its branch segment (x_j(image) to x_i) that lies in
// the strip, so sum_k l_k = 1 and sum_k A_k sigma^k = A sigma (the global contact stress).
// The kinetic part, the mean flow and the local shear rates come from particle centres.
//
// Usage at a sampling step:
//   StripStressHook strips(sim.box(), 1.4);
//   sim.step(strips);                      // or inside a CompositeHook
//   StripProfile profile = strips.finish(sim);
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <dstmd/core/contact_sample.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/tensor2.hpp>
#include <dstmd/core/particles.hpp>
#include <dstmd/engine/simulation.hpp>

namespace dstmd {

/// The paper's strip width 2R, R = 0.7 the large radius (SPEC.md section 5; also 4R).
inline constexpr double kPaperStripWidth = 1.4;

/// A y coordinate (and x velocity) carried into the primary cell by the Lees–Edwards rule:
/// across the y boundary y -/+ Ly and vx -/+ rate Ly (SPEC.md section 3). Uses the same
/// operations as wrap_into_primary_cell(), so a particle lands in the same place whether or
/// not the list was rebuilt since it crossed. The result satisfies 0 <= y < Ly.
struct PrimaryCellImage {
  double y, vx;
};
// Inline: called per particle in the sampled-step analyses.
inline PrimaryCellImage primary_cell_image(double y, double vx, double ly,
                                           double boundary_velocity) {
  // The operations of wrap_into_primary_cell (neighbour_search.cpp), y and vx only.
  while (y >= ly) {
    y -= ly;
    vx -= boundary_velocity;
  }
  while (y < 0.0) {
    y += ly;
    vx += boundary_velocity;
  }
  if (y >= ly) {
    // -tiny + Ly rounded to Ly: the point is y = 0 of this cell, crossing undone.
    y = 0.0;
    vx -= boundary_velocity;
  }
  return {y, vx};
}

/// One strip's share of a branch segment.
struct StripShare {
  int strip;
  double fraction;  ///< l_k: fraction of the segment's length inside the strip
};

/// The strip decomposition of the primary cell. Strip k is [k w, (k+1) w) in y, with the
/// boundaries evaluated as k * w throughout, so strip membership and segment splitting
/// agree exactly at boundaries.
class StripGrid {
 public:
  /// n = max(1, round(ly / target_width)) strips of width ly / n. Throws
  /// std::invalid_argument for a non-positive or non-finite width or box.
  StripGrid(double lx, double ly, double target_width);

  int count() const { return n_; }
  /// The actual strip width ly / n (differs from the target when ly / target is not an
  /// integer).
  double width() const { return w_; }
  double target_width() const { return target_; }
  /// A_k = Lx * w.
  double area() const { return lx_ * w_; }
  double lx() const { return lx_; }
  double ly() const { return ly_; }
  double y_centre(int k) const { return (k + 0.5) * w_; }

  /// Strip holding height y, for 0 <= y < Ly (clamped to [0, n-1] otherwise).
  int strip_of(double y) const {
    // Boundaries are k * w exactly as in split_segment().
    return std::min(n_ - 1, std::max(0, unwrapped_strip(y)));
  }

  /// Split the branch segment of a contact over the strips it crosses (Irving–Kirkwood).
  /// y_i: height of particle i (any real: mapped periodically into [0, Ly)); dy: y component
  /// of r_ij = x_i - x_j(image), so the segment runs from y_i - dy to y_i. Calls
  /// visit(strip, fraction) for every strip with a positive share (a segment crossing the
  /// y boundary gives shares to strips at both ends); the fractions sum to 1 to round-off.
  /// A horizontal segment (dy = 0) lies at one height and goes whole to strip_of(y_i).
  template <class Visit>
  void split_segment(double y_i, double dy, Visit&& visit) const;
  /// split_segment() collected into a vector (for tests and one-off use).
  std::vector<StripShare> segment_shares(double y_i, double dy) const;

 private:
  /// Index kk of the unwrapped strip [kk w, (kk+1) w) holding y, exact for the boundaries
  /// k * w: an estimate from y / w (as y times 1/w, without a libm floor; it is off by
  /// at most one) corrected against the boundaries themselves. |y / w| must fit an int.
  int unwrapped_strip(double y) const {
    const double q = y * inv_w_;
    int kk = static_cast<int>(q);
    if (kk > q) --kk;
    if (kk * w_ > y) --kk;
    if ((kk + 1) * w_ <= y) ++kk;
    return kk;
  }

  double lx_, ly_, target_, w_, inv_w_;
  int n_;
};

/// Per-strip profiles of one sample. Vectors are indexed by strip k = 0 .. strips-1 from
/// the bottom. Stresses follow SPEC.md section 4 (stress = -pressure tensor).
struct StripProfile {
  std::int64_t step = 0;
  double time = 0, strain = 0;
  double boundary_displacement = 0;  ///< the paper's gamma: true strain x Ly (SPEC.md 6)
  int strips = 0;
  double width = 0;       ///< actual strip width Ly / n
  double strip_area = 0;  ///< A_k = Lx * w
  std::vector<double> y_centre;

  // Contact part, Irving–Kirkwood: -(1/A_k) sum_c l^c_k r^c_a f^c_b.
  std::vector<Tensor2> stress_normal;           ///< symmetric
  std::vector<Tensor2> stress_tangential;       ///< xy and yx differ
  std::vector<double> couple_stress;            ///< delta sigma = sigma_xy,t - sigma_yx,t
  std::vector<double> contact_weight;           ///< sum_c l^c_k: adds up to the contact count
  std::vector<std::int64_t> contacts_touching;  ///< contacts with a positive share in k
  std::int64_t contacts = 0;                    ///< touching contacts of the sample
  std::int64_t boundary_crossing_contacts = 0;  ///< segments crossing y = 0 (= Ly)

  // Kinetic part from particles whose centres lie in the strip (Lees–Edwards mapped).
  std::vector<std::int64_t> particles;
  std::vector<double> mass;
  std::vector<double> mean_vx, mean_vy;  ///< U_k: mass-weighted; NaN for an empty strip
  std::vector<Tensor2> stress_kinetic;   ///< -(1/A_k) sum m u_a u_b, u = v - U_k

  // Local shear rate, both estimators of SPEC.md section 5:
  /// (a) mass-weighted least-squares slope of vx against y in the strip (NaN with fewer
  /// than two distinct heights).
  std::vector<double> shear_rate_least_squares;
  /// (b) (U_{k+1} - U_{k-1}) / (2w), periodic with the Lees–Edwards jump
  /// U_n = U_0 + rate Ly, U_{-1} = U_{n-1} - rate Ly.
  std::vector<double> shear_rate_central;

  // Local power p_k = sigma^k_xy,n gd_k + delta sigma^k gd_k (paper eq. power), both parts
  // kept, for each estimator of gd_k. Contact stress only (no kinetic part).
  std::vector<double> power_normal_least_squares, power_tangential_least_squares;
  std::vector<double> power_normal_central, power_tangential_central;
};

/// Fill the kinetic and flow fields of `out` (particles, mass, mean_vx, mean_vy,
/// stress_kinetic, both shear rates) from the particles: a pure function of the state, so
/// it can be used on any Particles (positions outside [0, Ly) allowed).
void measure_strip_flow(const Particles& p, const LeesEdwardsBox& box, const StripGrid& grid,
                        StripProfile& out);
/// The first part of measure_strip_flow: particles, mass, mean_vx, mean_vy of `out` (the
/// mean flow U(y) alone, as the global observables need it); returns the strips' mean
/// heights (NaN for empty strips).
std::vector<double> measure_strip_means(const Particles& p, const LeesEdwardsBox& box,
                                        const StripGrid& grid, StripProfile& out);

/// (U_{k+1} - U_{k-1}) / (2 w) with the Lees–Edwards jump at the ends (SPEC.md section 5).
std::vector<double> central_difference_shear_rate(const std::vector<double>& mean_vx, double width,
                                                  double boundary_velocity);

/// Analysis hook: Irving–Kirkwood strip stress of the step's contacts, plus the strip flow
/// of the state after the step.
class StripStressHook {
 public:
  static constexpr bool enabled = true;
  /// target_width: strip width wanted (2R = 1.4 or 4R = 2.8 in the paper); the grid uses
  /// n = round(Ly / target) strips and reports the actual width.
  explicit StripStressHook(const LeesEdwardsBox& box, double target_width = kPaperStripWidth);

  const StripGrid& grid() const { return grid_; }
  double width() const { return grid_.width(); }
  int strips() const { return grid_.count(); }

  void contact(const ContactSample& s) {
    // Heights are taken in finish(): the samples carry r_ij and forces, not positions.
    records_.push_back(ContactRecord{s.i, s.dx, s.dy, s.fnx, s.fny, s.ftx, s.fty});
  }
  void separation(const SeparationSample&) {}

  /// Call after the step (particle indices must be those of the step's force evaluation,
  /// which holds until the next step). Throws std::invalid_argument if the box differs from
  /// the one the hook was made for.
  StripProfile finish(const Simulation& sim) const;
  /// Forget the recorded contacts (reuse the hook for another sample).
  void clear() { records_.clear(); }

 private:
  struct ContactRecord {
    std::int32_t i;
    double dx, dy;    ///< r_ij
    double fnx, fny;  ///< normal force on i
    double ftx, fty;  ///< tangential force on i
  };
  StripGrid grid_;
  double boundary_velocity_;
  std::vector<ContactRecord> records_;
};

/// CSV of strip profiles: a header line, then one row per (sample, strip), 17 digits.
class StripProfileWriter {
 public:
  /// Refuses (InputError) to replace an existing file unless overwrite; append continues
  /// an existing file (header written only if the file is new). `preamble`: lines written
  /// before the column line of a new file (each starting with '#', ending with '\n').
  StripProfileWriter(const std::string& path, bool overwrite, bool append = false,
                     const std::string& preamble = "");
  ~StripProfileWriter();
  StripProfileWriter(const StripProfileWriter&) = delete;
  StripProfileWriter& operator=(const StripProfileWriter&) = delete;
  void write(const StripProfile& profile);
  void flush();
  /// Column names in write order.
  static const std::vector<std::string>& columns();
  /// The column line (names joined by ',', with its '\n').
  static std::string column_line();

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
};

// ---------------------------------------------------------------------------------------

template <class Visit>
void StripGrid::split_segment(double y_i, double dy, Visit&& visit) const {
  const double top = primary_cell_image(y_i, 0.0, ly_, 0.0).y;
  const double other = top - dy;  // j's image, possibly outside [0, Ly)
  const double lo = dy >= 0.0 ? other : top;
  const double hi = dy >= 0.0 ? top : other;
  const double length = hi - lo;
  if (!(length > 0.0)) {
    visit(strip_of(top), 1.0);
    return;
  }
  // Strips in the unwrapped coordinate: index kk covers [kk w, (kk+1) w) and is strip
  // kk mod n of the primary cell (a segment may reach below 0 or above Ly).
  const int first = unwrapped_strip(lo), last = unwrapped_strip(hi);
  for (int kk = first; kk <= last; ++kk) {
    const double a = std::max(lo, kk * w_);
    const double b = std::min(hi, (kk + 1) * w_);
    if (b > a) visit(((kk % n_) + n_) % n_, (b - a) / length);
  }
}

}  // namespace dstmd
