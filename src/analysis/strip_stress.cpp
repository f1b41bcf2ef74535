#include <dstmd/analysis/strip_stress.hpp>

#include <cstring>
#include <limits>
#include <stdexcept>

#include <dstmd/core/chunked_sum.hpp>
#include <dstmd/core/write_check.hpp>

namespace dstmd {

StripGrid::StripGrid(double lx, double ly, double target_width)
    : lx_(lx), ly_(ly), target_(target_width) {
  if (!(std::isfinite(lx) && lx > 0.0 && std::isfinite(ly) && ly > 0.0))
    throw std::invalid_argument("StripGrid: box lengths must be positive and finite");
  if (!(std::isfinite(target_width) && target_width > 0.0))
    throw std::invalid_argument("StripGrid: strip width must be positive and finite");
  // SPEC.md section 5: n = round(Ly / w) equal strips, report the actual width.
  const double ratio = ly / target_width;
  if (ratio > 1e8) throw std::invalid_argument("StripGrid: strip width too small for the box");
  n_ = std::max(1, static_cast<int>(std::lround(ratio)));
  w_ = ly / n_;
  inv_w_ = 1.0 / w_;
}

std::vector<StripShare> StripGrid::segment_shares(double y_i, double dy) const {
  std::vector<StripShare> shares;
  split_segment(y_i, dy, [&](int k, double l) { shares.push_back({k, l}); });
  return shares;
}

std::vector<double> central_difference_shear_rate(const std::vector<double>& mean_vx, double width,
                                                  double boundary_velocity) {
  const int n = static_cast<int>(mean_vx.size());
  std::vector<double> rate(mean_vx.size());
  for (int k = 0; k < n; ++k) {
    // Periodic in y with the Lees–Edwards jump: U_n = U_0 + rate Ly, U_{-1} = U_{n-1} - rate Ly.
    const double above = k + 1 < n ? mean_vx[k + 1] : mean_vx[0] + boundary_velocity;
    const double below = k > 0 ? mean_vx[k - 1] : mean_vx[n - 1] - boundary_velocity;
    rate[k] = (above - below) / (2.0 * width);
  }
  return rate;
}

std::vector<double> measure_strip_means(const Particles& p, const LeesEdwardsBox& box,
                                        const StripGrid& grid, StripProfile& out) {
  const int n = grid.count();
  const double ly = box.ly(), vb = box.boundary_velocity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // First pass: strip masses and mass-weighted means (chunked_sum: parallel, and the same
  // result for any thread count).
  struct Means {
    std::vector<std::int64_t> particles;
    std::vector<double> mass, mvx, mvy, my;
    void add(const Means& o) {
      for (std::size_t k = 0; k < particles.size(); ++k) {
        particles[k] += o.particles[k];
        mass[k] += o.mass[k];
        mvx[k] += o.mvx[k];
        mvy[k] += o.mvy[k];
        my[k] += o.my[k];
      }
    }
  };
  const std::size_t strips = static_cast<std::size_t>(n);
  const Means sums = chunked_sum<Means>(
      p.size(),
      [&] {
        return Means{std::vector<std::int64_t>(strips, 0), std::vector<double>(strips, 0.0),
                     std::vector<double>(strips, 0.0), std::vector<double>(strips, 0.0),
                     std::vector<double>(strips, 0.0)};
      },
      [&](Means& part, std::size_t begin, std::size_t end) {
        for (std::size_t a = begin; a < end; ++a) {
          const PrimaryCellImage img = primary_cell_image(p.y[a], p.vx[a], ly, vb);
          const std::size_t k = static_cast<std::size_t>(grid.strip_of(img.y));
          const double m = p.mass[a];
          ++part.particles[k];
          part.mass[k] += m;
          part.mvx[k] += m * img.vx;
          part.mvy[k] += m * p.vy[a];
          part.my[k] += m * img.y;
        }
      });
  out.particles = sums.particles;
  out.mass = sums.mass;
  out.mean_vx.assign(n, nan);
  out.mean_vy.assign(n, nan);
  std::vector<double> mean_y(n, nan);
  for (int k = 0; k < n; ++k) {
    if (out.mass[k] > 0.0) {
      out.mean_vx[k] = sums.mvx[k] / out.mass[k];
      out.mean_vy[k] = sums.mvy[k] / out.mass[k];
      mean_y[k] = sums.my[k] / out.mass[k];
    }
  }
  return mean_y;
}

void measure_strip_flow(const Particles& p, const LeesEdwardsBox& box, const StripGrid& grid,
                        StripProfile& out) {
  const std::vector<double> mean_y = measure_strip_means(p, box, grid, out);
  const int n = grid.count();
  const std::size_t strips = static_cast<std::size_t>(n);
  const double ly = box.ly(), vb = box.boundary_velocity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Second pass about the strip means: kinetic stress and the least-squares slope
  // sum m (y - ybar)(vx - U) / sum m (y - ybar)^2 (SPEC.md section 5, estimator a).
  struct Moments {
    std::vector<Tensor2> kinetic;
    std::vector<double> cov, var;
    void add(const Moments& o) {
      for (std::size_t k = 0; k < kinetic.size(); ++k) {
        kinetic[k].xx += o.kinetic[k].xx;
        kinetic[k].xy += o.kinetic[k].xy;
        kinetic[k].yy += o.kinetic[k].yy;
        cov[k] += o.cov[k];
        var[k] += o.var[k];
      }
    }
  };
  const Moments moments = chunked_sum<Moments>(
      p.size(),
      [&] {
        return Moments{std::vector<Tensor2>(strips), std::vector<double>(strips, 0.0),
                       std::vector<double>(strips, 0.0)};
      },
      [&](Moments& part, std::size_t begin, std::size_t end) {
        for (std::size_t a = begin; a < end; ++a) {
          const PrimaryCellImage img = primary_cell_image(p.y[a], p.vx[a], ly, vb);
          const std::size_t k = static_cast<std::size_t>(grid.strip_of(img.y));
          const double m = p.mass[a];
          const double ux = img.vx - out.mean_vx[k], uy = p.vy[a] - out.mean_vy[k];
          const double dy = img.y - mean_y[k];
          part.kinetic[k].xx += m * ux * ux;
          part.kinetic[k].xy += m * ux * uy;
          part.kinetic[k].yy += m * uy * uy;
          part.cov[k] += m * dy * ux;
          part.var[k] += m * dy * dy;
        }
      });
  const std::vector<Tensor2>& kinetic = moments.kinetic;
  const std::vector<double>& cov = moments.cov;
  const std::vector<double>& var = moments.var;
  const double inv_area = 1.0 / grid.area();
  out.stress_kinetic.assign(n, Tensor2{});
  out.shear_rate_least_squares.assign(n, nan);
  for (int k = 0; k < n; ++k) {
    out.stress_kinetic[k] = {-inv_area * kinetic[k].xx, -inv_area * kinetic[k].xy,
                             -inv_area * kinetic[k].xy, -inv_area * kinetic[k].yy};
    if (var[k] > 0.0) out.shear_rate_least_squares[k] = cov[k] / var[k];
  }
  out.shear_rate_central = central_difference_shear_rate(out.mean_vx, grid.width(), vb);
}

StripStressHook::StripStressHook(const LeesEdwardsBox& box, double target_width)
    : grid_(box.lx(), box.ly(), target_width), boundary_velocity_(box.boundary_velocity()) {}

StripProfile StripStressHook::finish(const Simulation& sim) const {
  const LeesEdwardsBox& box = sim.box();
  if (box.lx() != grid_.lx() || box.ly() != grid_.ly() ||
      box.boundary_velocity() != boundary_velocity_)
    throw std::invalid_argument("StripStressHook::finish: the box differs from the hook's");
  const Particles& p = sim.particles();
  const int n = grid_.count();
  const double ly = box.ly();

  StripProfile out;
  out.step = sim.step_count();
  out.time = static_cast<double>(out.step) * box.dt();
  out.strain = box.strain(out.step);
  out.boundary_displacement = out.strain * ly;
  out.strips = n;
  out.width = grid_.width();
  out.strip_area = grid_.area();
  out.y_centre.resize(n);
  for (int k = 0; k < n; ++k) out.y_centre[k] = grid_.y_centre(k);

  // Irving–Kirkwood: strip k gets l_k r_a f_b of every contact (SPEC.md section 5).
  std::vector<Tensor2> sn(n), st(n);
  out.contact_weight.assign(n, 0.0);
  out.contacts_touching.assign(n, 0);
  for (const ContactRecord& c : records_) {
    const double yi = primary_cell_image(p.y[c.i], 0.0, ly, 0.0).y;
    const double yj = yi - c.dy;
    if (yj < 0.0 || yj > ly) ++out.boundary_crossing_contacts;
    grid_.split_segment(yi, c.dy, [&](int k, double l) {
      sn[k].xx += l * (c.dx * c.fnx);
      sn[k].xy += l * (c.dx * c.fny);
      sn[k].yx += l * (c.dy * c.fnx);
      sn[k].yy += l * (c.dy * c.fny);
      st[k].xx += l * (c.dx * c.ftx);
      st[k].xy += l * (c.dx * c.fty);
      st[k].yx += l * (c.dy * c.ftx);
      st[k].yy += l * (c.dy * c.fty);
      out.contact_weight[k] += l;
      ++out.contacts_touching[k];
    });
  }
  out.contacts = static_cast<std::int64_t>(records_.size());
  const double f = -1.0 / grid_.area();
  out.stress_normal.resize(n);
  out.stress_tangential.resize(n);
  out.couple_stress.resize(n);
  for (int k = 0; k < n; ++k) {
    out.stress_normal[k] = {f * sn[k].xx, f * sn[k].xy, f * sn[k].yx, f * sn[k].yy};
    out.stress_tangential[k] = {f * st[k].xx, f * st[k].xy, f * st[k].yx, f * st[k].yy};
    out.couple_stress[k] = out.stress_tangential[k].xy - out.stress_tangential[k].yx;
  }

  measure_strip_flow(p, box, grid_, out);

  // p_k = sigma^k_xy,n gd_k + delta sigma^k gd_k (SPEC.md section 5).
  out.power_normal_least_squares.resize(n);
  out.power_tangential_least_squares.resize(n);
  out.power_normal_central.resize(n);
  out.power_tangential_central.resize(n);
  for (int k = 0; k < n; ++k) {
    out.power_normal_least_squares[k] = out.stress_normal[k].xy * out.shear_rate_least_squares[k];
    out.power_tangential_least_squares[k] = out.couple_stress[k] * out.shear_rate_least_squares[k];
    out.power_normal_central[k] = out.stress_normal[k].xy * out.shear_rate_central[k];
    out.power_tangential_central[k] = out.couple_stress[k] * out.shear_rate_central[k];
  }
  return out;
}

const std::vector<std::string>& StripProfileWriter::columns() {
  // clang-format off
  static const std::vector<std::string> cols = {
      "step", "time", "strain", "boundary_displacement", "strip", "y_centre", "width",
      "sigma_n_xx", "sigma_n_xy", "sigma_n_yx", "sigma_n_yy",
      "sigma_t_xx", "sigma_t_xy", "sigma_t_yx", "sigma_t_yy",
      "couple_stress",
      "sigma_k_xx", "sigma_k_xy", "sigma_k_yx", "sigma_k_yy",
      "contact_weight", "contacts_touching", "particles", "mass", "mean_vx", "mean_vy",
      "shear_rate_lsq", "shear_rate_central",
      "power_n_lsq", "power_t_lsq", "power_n_central", "power_t_central"};
  // clang-format on
  return cols;
}

std::string StripProfileWriter::column_line() {
  std::string line;
  for (const auto& c : columns()) line += (line.empty() ? "" : ",") + c;
  return line + "\n";
}

StripProfileWriter::StripProfileWriter(const std::string& path, bool overwrite, bool append,
                                       const std::string& preamble) {
  const RecordFile r = open_record_file(path, "strip profile file", overwrite, append);
  f_ = r.file;
  path_ = path;
  if (r.needs_header) std::fputs((preamble + column_line()).c_str(), f_);
}

StripProfileWriter::~StripProfileWriter() {
  if (f_) std::fclose(f_);
}

void StripProfileWriter::write(const StripProfile& s) {
  // x + 0.0 is +0 for x = -0: no "-0" in the files (a sum of zeros can carry the sign).
  const auto z = [](double x) { return x + 0.0; };
  for (int k = 0; k < s.strips; ++k) {
    std::fprintf(f_, "%lld,%.17g,%.17g,%.17g,%d,%.17g,%.17g", static_cast<long long>(s.step),
                 z(s.time), z(s.strain), z(s.boundary_displacement), k, s.y_centre[k], s.width);
    const Tensor2* tensors[] = {&s.stress_normal[k], &s.stress_tangential[k]};
    for (const Tensor2* t : tensors)
      std::fprintf(f_, ",%.17g,%.17g,%.17g,%.17g", z(t->xx), z(t->xy), z(t->yx), z(t->yy));
    std::fprintf(f_, ",%.17g", z(s.couple_stress[k]));
    const Tensor2& kin = s.stress_kinetic[k];
    std::fprintf(f_, ",%.17g,%.17g,%.17g,%.17g", z(kin.xx), z(kin.xy), z(kin.yx), z(kin.yy));
    std::fprintf(f_, ",%.17g,%lld,%lld", z(s.contact_weight[k]),
                 static_cast<long long>(s.contacts_touching[k]),
                 static_cast<long long>(s.particles[k]));
    const double v[] = {s.mass[k],
                        s.mean_vx[k],
                        s.mean_vy[k],
                        s.shear_rate_least_squares[k],
                        s.shear_rate_central[k],
                        s.power_normal_least_squares[k],
                        s.power_tangential_least_squares[k],
                        s.power_normal_central[k],
                        s.power_tangential_central[k]};
    for (double x : v) std::fprintf(f_, ",%.17g", z(x));
    std::fputc('\n', f_);
  }
  require_written(f_, "strip profile file", path_);
}

void StripProfileWriter::flush() { flush_written(f_, "strip profile file", path_); }

}  // namespace dstmd
