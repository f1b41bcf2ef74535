#include "observables.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "chunked_sum.hpp"
#include "input_error.hpp"
#include "strip_stress.hpp"

namespace dstmd {

const std::vector<std::string>& observable_columns() {
  static const std::vector<std::string> cols = {
      "step", "time", "strain", "offset",
      "sigma_n_xx", "sigma_n_xy", "sigma_n_yx", "sigma_n_yy",
      "sigma_t_xx", "sigma_t_xy", "sigma_t_yx", "sigma_t_yy",
      "sigma_k_xx", "sigma_k_xy", "sigma_k_yx", "sigma_k_yy",
      "pressure", "pressure_n", "pressure_t", "pressure_k",
      "contacts", "z", "z_no_rattlers", "rattlers",
      "kinetic_energy", "rotational_energy", "elastic_energy_n", "elastic_energy_t",
      "granular_temperature", "injected_power",
      "dissipation_n", "dissipation_t", "dissipation_sliding", "torque_mean"};
  return cols;
}

GlobalObservablesHook::GlobalObservablesHook(std::size_t n_particles, double boundary_velocity,
                                             double dt)
    : boundary_velocity_(boundary_velocity), dt_step_(dt), n_particles_(n_particles) {}

void GlobalObservablesHook::Sums::clear_keeping_storage() {
  std::vector<PowerRecord> keep = std::move(records);
  keep.clear();
  *this = Sums{};
  records = std::move(keep);
}

void GlobalObservablesHook::Sums::add_sums(const Sums& o) {
  for (auto [t, u] : {std::pair<Tensor2*, const Tensor2*>{&sn, &o.sn}, {&st, &o.st}}) {
    t->xx += u->xx;
    t->xy += u->xy;
    t->yx += u->yx;
    t->yy += u->yy;
  }
  injected += o.injected;
  en += o.en;
  et += o.et;
  spring_change += o.spring_change;
  discarded += o.discarded;
  contacts += o.contacts;
}

void GlobalObservablesHook::begin_chunks(std::size_t chunks) {
  if (chunks_.size() < chunks) chunks_.resize(chunks);
  for (std::size_t k = 0; k < chunks; ++k) chunks_[k].clear_keeping_storage();
  used_chunks_ = chunks;
}

void GlobalObservablesHook::end_chunks() {
  for (std::size_t k = 0; k < used_chunks_; ++k) total_.add_sums(chunks_[k]);
}

namespace {

Tensor2 scaled(const Tensor2& t, double f) { return {f * t.xx, f * t.xy, f * t.yx, f * t.yy}; }

/// Largest radius: the mean flow is measured in strips of width 2 R_max (SPEC.md section 5).
double max_radius(const Particles& p) {
  double rmax = 0;
  for (std::size_t a = 0; a < p.size(); ++a) rmax = std::max(rmax, p.radius[a]);
  return rmax;
}

}  // namespace

void GlobalObservablesHook::reset() {
  total_.clear_keeping_storage();
  for (std::size_t k = 0; k < used_chunks_; ++k) chunks_[k].clear_keeping_storage();
  used_chunks_ = 0;
}

GlobalObservables GlobalObservablesHook::finish(const Simulation& sim) const {
  const Particles& p = sim.particles();
  const LeesEdwardsBox& box = sim.box();
  const double inv_area = 1.0 / box.area();
  const std::size_t n = p.size();
  if (n != n_particles_)
    throw std::invalid_argument("GlobalObservablesHook made for " + std::to_string(n_particles_) +
                                " particles, the simulation has " + std::to_string(n));
  GlobalObservables g;
  g.step = sim.step_count();
  g.time = static_cast<double>(g.step) * box.dt();
  g.strain = box.strain(g.step);
  g.offset = box.offset(g.step);
  g.stress_normal = scaled(total_.sn, -inv_area);
  g.stress_tangential = scaled(total_.st, -inv_area);
  // The records in pair order: serial contacts first, then the chunks in order.
  std::vector<const std::vector<PowerRecord>*> records{&total_.records};
  for (std::size_t k = 0; k < used_chunks_; ++k) records.push_back(&chunks_[k].records);

  // Mean flow U(y): strip means (src/strip_stress.hpp), particles mapped into the primary
  // cell by the Lees–Edwards rule.
  const StripGrid grid(box.lx(), box.ly(), 2.0 * max_radius(p));
  StripProfile flow;
  measure_strip_means(p, box, grid, flow);  // U(y) only: the strip moments are not needed
  const double c = inertia_factor(sim.settings().inertia);
  struct ParticleSums {
    Tensor2 kin;
    double ke = 0, kr = 0, tg = 0, torque = 0;
    void add(const ParticleSums& o) {
      kin.xx += o.kin.xx;
      kin.xy += o.kin.xy;
      kin.yy += o.kin.yy;
      ke += o.ke;
      kr += o.kr;
      tg += o.tg;
      torque += o.torque;
    }
  };
  const double ly = box.ly(), vb = box.boundary_velocity();
  const ParticleSums ps = chunked_sum<ParticleSums>(
      n, [] { return ParticleSums{}; },
      [&](ParticleSums& s, std::size_t begin, std::size_t end) {
        for (std::size_t a = begin; a < end; ++a) {
          const double m = p.mass[a];
          s.ke += 0.5 * m * (p.vx[a] * p.vx[a] + p.vy[a] * p.vy[a]);
          s.kr += 0.5 * c * m * p.radius[a] * p.radius[a] * p.omega[a] * p.omega[a];
          const PrimaryCellImage img = primary_cell_image(p.y[a], p.vx[a], ly, vb);
          const std::size_t strip = static_cast<std::size_t>(grid.strip_of(img.y));
          const double ux = img.vx - flow.mean_vx[strip], uy = p.vy[a] - flow.mean_vy[strip];
          s.kin.xx += m * ux * ux;
          s.kin.xy += m * ux * uy;
          s.kin.yy += m * uy * uy;
          s.tg += m * (ux * ux + uy * uy);
          s.torque += p.torque[a];
        }
      });
  Tensor2 kin = ps.kin;
  const double ke = ps.ke, kr = ps.kr, tg = ps.tg, torque = ps.torque;
  kin.yx = kin.xy;
  g.stress_kinetic = scaled(kin, -inv_area);
  g.pressure_normal = -0.5 * (g.stress_normal.xx + g.stress_normal.yy);
  g.pressure_tangential = -0.5 * (g.stress_tangential.xx + g.stress_tangential.yy);
  g.pressure_kinetic = -0.5 * (g.stress_kinetic.xx + g.stress_kinetic.yy);
  g.pressure = g.pressure_normal + g.pressure_tangential + g.pressure_kinetic;

  g.contacts = total_.contacts;
  g.coordination =
      n > 0 ? 2.0 * static_cast<double>(total_.contacts) / static_cast<double>(n) : 0.0;
  // Contacts per particle, counted over the record lists in parallel (each list read by
  // the thread that filled it) into per-thread counters, then added per particle:
  // integer sums, the same for any thread count and order.
  const std::int64_t lists = static_cast<std::int64_t>(records.size());
  const int threads = omp_get_max_threads();
  std::vector<std::vector<std::int32_t>> counts(static_cast<std::size_t>(threads));
  std::int64_t carriers = 0, carrier_contacts = 0;
  const std::int64_t ni = static_cast<std::int64_t>(n);
#pragma omp parallel
  {
    std::vector<std::int32_t>& mine = counts[static_cast<std::size_t>(omp_get_thread_num())];
    mine.assign(n, 0);
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < lists; ++k) {
      for (const PowerRecord& r : *records[static_cast<std::size_t>(k)]) {
        ++mine[static_cast<std::size_t>(r.i)];
        ++mine[static_cast<std::size_t>(r.j)];
      }
    }
#pragma omp for schedule(static) reduction(+ : carriers, carrier_contacts)
    for (std::int64_t a = 0; a < ni; ++a) {
      std::int64_t z = 0;
      for (const auto& c : counts)
        if (!c.empty()) z += c[static_cast<std::size_t>(a)];
      if (z >= 2) {
        ++carriers;
        carrier_contacts += z;
      }
    }
  }
  g.rattlers = static_cast<std::int64_t>(n) - carriers;
  g.coordination_no_rattlers =
      carriers > 0 ? static_cast<double>(carrier_contacts) / static_cast<double>(carriers) : 0.0;

  g.kinetic_energy = ke;
  g.rotational_energy = kr;
  g.elastic_energy_normal = total_.en;
  g.elastic_energy_tangential = total_.et;
  g.granular_temperature = n > 0 ? tg / (2.0 * static_cast<double>(n)) : 0.0;
  g.injected_power = total_.injected;
  // Powers with the full-step velocities (see PowerRecord).
  // Per record list (the serial list, then one per chunk), in parallel, added in order.
  struct PowerSums {
    double dn = 0, dt = 0, wt = 0;
    void add(const PowerSums& o) {
      dn += o.dn;
      dt += o.dt;
      wt += o.wt;
    }
  };
  std::vector<PowerSums> power(records.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < lists; ++k) {
    PowerSums& s = power[static_cast<std::size_t>(k)];
    for (const PowerRecord& c : *records[static_cast<std::size_t>(k)]) {
      const double vrx = p.vx[c.i] - (p.vx[c.j] + c.ky * vb), vry = p.vy[c.i] - p.vy[c.j];
      const double vn = vrx * c.nx + vry * c.ny;
      const double rot = p.radius[c.i] * p.omega[c.i] + p.radius[c.j] * p.omega[c.j];
      // v_t = (v_r - v_n n) - (R_i w_i + R_j w_j) t, t = (-n_y, n_x) (SPEC.md section 1).
      const double vtx = vrx - vn * c.nx + rot * c.ny;
      const double vty = vry - vn * c.ny - rot * c.nx;
      s.dn += c.normal_damping * vn;
      s.dt += -(c.damp_tx * vtx + c.damp_ty * vty);
      s.wt += c.ftx * vtx + c.fty * vty;
    }
  }
  PowerSums total_power;
  for (const PowerSums& s : power) total_power.add(s);
  const double dn = total_power.dn, dt = total_power.dt, wt = total_power.wt;
  g.dissipation_normal = dn;
  g.dissipation_tangential = dt;
  g.dissipation_sliding = -wt - (total_.spring_change - total_.discarded) / dt_step_ - dt;
  g.tangential_spring_energy_change = total_.spring_change - total_.discarded;
  g.torque_mean = n > 0 ? torque / static_cast<double>(n) : 0.0;
  return g;
}

ObservablesWriter::ObservablesWriter(const std::string& path, bool overwrite, bool append) {
  const bool exists = std::filesystem::exists(path);
  if (exists && !overwrite && !append)
    throw InputError(path, 0, "", "output file exists; refusing to overwrite (use --overwrite)");
  f_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!f_) throw InputError(path, 0, "", "cannot open observables file for writing");
  if (!append || !exists) {
    const auto& cols = observable_columns();
    for (std::size_t k = 0; k < cols.size(); ++k)
      std::fprintf(f_, "%s%s", k ? "," : "", cols[k].c_str());
    std::fputc('\n', f_);
  }
}

ObservablesWriter::~ObservablesWriter() {
  if (f_) std::fclose(f_);
}

void ObservablesWriter::write(const GlobalObservables& g) {
  const double v[] = {g.time, g.strain, g.offset,
                      g.stress_normal.xx, g.stress_normal.xy, g.stress_normal.yx,
                      g.stress_normal.yy, g.stress_tangential.xx, g.stress_tangential.xy,
                      g.stress_tangential.yx, g.stress_tangential.yy, g.stress_kinetic.xx,
                      g.stress_kinetic.xy, g.stress_kinetic.yx, g.stress_kinetic.yy,
                      g.pressure, g.pressure_normal, g.pressure_tangential, g.pressure_kinetic};
  std::fprintf(f_, "%lld", static_cast<long long>(g.step));
  for (double x : v) std::fprintf(f_, ",%.17g", x);
  std::fprintf(f_, ",%lld,%.17g,%.17g,%lld", static_cast<long long>(g.contacts), g.coordination,
               g.coordination_no_rattlers, static_cast<long long>(g.rattlers));
  const double w[] = {g.kinetic_energy, g.rotational_energy, g.elastic_energy_normal,
                      g.elastic_energy_tangential, g.granular_temperature, g.injected_power,
                      g.dissipation_normal, g.dissipation_tangential, g.dissipation_sliding,
                      g.torque_mean};
  for (double x : w) std::fprintf(f_, ",%.17g", x);
  std::fputc('\n', f_);
}

void ObservablesWriter::flush() { std::fflush(f_); }

}  // namespace dstmd
