#include <dstmd/analysis/observables.hpp>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <dstmd/core/chunked_sum.hpp>
#include <dstmd/core/write_check.hpp>
#include <dstmd/analysis/strip_stress.hpp>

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

GlobalObservablesHook::GlobalObservablesHook(std::size_t n_particles)
    : n_particles_(n_particles) {}

void GlobalObservablesHook::begin_evaluation(const LeesEdwardsBox& box) {
  box_ = EvaluationBox{box.boundary_velocity(), box.dt()};
}

void GlobalObservablesHook::contact(const ContactSample& s) {
  if (!box_)
    throw std::logic_error(
        "GlobalObservablesHook::contact: no begin_evaluation() before the first sample");
  serial_records_.reserve_more(1);
  const double image_vx = shift_ky(s.shift) * box_->boundary_velocity;  // ShiftTable::vx
  observe_contact(s, image_vx, total_, serial_records_);
}

void GlobalObservablesHook::ensure_fresh() const {
  if (used_chunks_ != 0 || serial_records_.size != 0 || total_.contacts != 0)
    throw std::logic_error(
        "GlobalObservablesHook: one force evaluation per sample; call reset() before the next");
}

void GlobalObservablesHook::begin_kernel_observation(std::size_t chunks, int threads) {
  ensure_fresh();
  if (chunk_sums_.size() < chunks) {
    chunk_sums_.resize(chunks);
    chunk_segments_.resize(chunks);
  }
  if (thread_records_.size() < static_cast<std::size_t>(threads))
    thread_records_.resize(static_cast<std::size_t>(threads));
  for (PowerRecords& r : thread_records_) r.clear();
  for (std::size_t k = 0; k < chunks; ++k) chunk_sums_[k] = ContactSums{};
  used_chunks_ = chunks;
}

ObservationTarget GlobalObservablesHook::open_chunk(std::size_t chunk, int thread,
                                                    std::size_t pairs) {
  PowerRecords& r = thread_records_[static_cast<std::size_t>(thread)];
  r.reserve_more(pairs);  // at most one record per pair
  chunk_segments_[chunk] = Segment{&r, r.size, r.size};
  return ObservationTarget{&chunk_sums_[chunk], &r};
}

void GlobalObservablesHook::close_chunk(std::size_t chunk) {
  Segment& s = chunk_segments_[chunk];
  s.end = s.records->size;
}

void GlobalObservablesHook::end_kernel_observation() {
  for (std::size_t k = 0; k < used_chunks_; ++k) total_.add(chunk_sums_[k]);
}

namespace {

Tensor2 scaled(const Tensor2& t, double f) { return {f * t.xx, f * t.xy, f * t.yx, f * t.yy}; }

/// Largest radius: the mean flow is measured in strips of width 2 R_max (SPEC.md section 5).
double max_radius(const Particles& p) {
  // Parallel and vectorised (a serial max is a chain of dependent maxsd: it showed up in
  // the profile of the sampled step, with the other thread spinning meanwhile).
  double rmax = 0;
  const double* radius = p.radius.data();
  const std::int64_t n = static_cast<std::int64_t>(p.size());
#pragma omp parallel for simd schedule(static) reduction(max : rmax)
  for (std::int64_t a = 0; a < n; ++a) rmax = std::max(rmax, radius[a]);
  return rmax;
}

}  // namespace

void GlobalObservablesHook::reset() {
  total_ = ContactSums{};
  serial_records_.clear();
  for (PowerRecords& r : thread_records_) r.clear();
  used_chunks_ = 0;
  box_.reset();
}

GlobalObservables GlobalObservablesHook::finish(const Simulation& sim) const {
  const Particles& p = sim.particles();
  const LeesEdwardsBox& box = sim.box();
  const double inv_area = 1.0 / box.area();
  const std::size_t n = p.size();
  if (n != n_particles_)
    throw std::invalid_argument("GlobalObservablesHook made for " + std::to_string(n_particles_) +
                                " particles, the simulation has " + std::to_string(n));
  if (!box_)
    throw std::logic_error("GlobalObservablesHook::finish: no force evaluation observed");
  GlobalObservables g;
  g.step = sim.step_count();
  g.time = static_cast<double>(g.step) * box.dt();
  g.strain = box.strain(g.step);
  g.offset = box.offset(g.step);
  const ContactSums& c = total_;
  g.stress_normal = scaled(Tensor2{c.sn_xx, c.sn_xy, c.sn_yx, c.sn_yy}, -inv_area);
  g.stress_tangential = scaled(Tensor2{c.st_xx, c.st_xy, c.st_yx, c.st_yy}, -inv_area);

  // Mean flow U(y): strip means (include/dstmd/analysis/strip_stress.hpp), particles mapped into the primary
  // cell by the Lees–Edwards rule.
  const StripGrid grid(box.lx(), box.ly(), 2.0 * max_radius(p));
  StripProfile flow;
  measure_strip_means(p, box, grid, flow);  // U(y) only: the strip moments are not needed
  const double inertia = inertia_factor(sim.settings().inertia);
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
  // The boundary velocity of the observed evaluation (equal to the box's unless the rate
  // was changed since).
  const double ly = box.ly(), vb = box_->boundary_velocity;
  const ParticleSums ps = chunked_sum<ParticleSums>(
      n, [] { return ParticleSums{}; },
      [&](ParticleSums& s, std::size_t begin, std::size_t end) {
        for (std::size_t a = begin; a < end; ++a) {
          const double m = p.mass[a];
          s.ke += 0.5 * m * (p.vx[a] * p.vx[a] + p.vy[a] * p.vy[a]);
          s.kr += 0.5 * inertia * m * p.radius[a] * p.radius[a] * p.omega[a] * p.omega[a];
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
  kin.yx = kin.xy;
  g.stress_kinetic = scaled(kin, -inv_area);
  g.pressure_normal = -0.5 * (g.stress_normal.xx + g.stress_normal.yy);
  g.pressure_tangential = -0.5 * (g.stress_tangential.xx + g.stress_tangential.yy);
  g.pressure_kinetic = -0.5 * (g.stress_kinetic.xx + g.stress_kinetic.yy);
  g.pressure = g.pressure_normal + g.pressure_tangential + g.pressure_kinetic;

  // The power records in pair order: the serial ones first, then the blocks in order, each
  // block's mostly read by the thread that ran its kernel (the static split of the blocks
  // is close to that of the evaluation).
  std::vector<Segment> segments;
  segments.reserve(1 + used_chunks_);
  if (serial_records_.size > 0)
    segments.push_back(Segment{&serial_records_, 0, serial_records_.size});
  segments.insert(segments.end(), chunk_segments_.begin(),
                  chunk_segments_.begin() + static_cast<std::ptrdiff_t>(used_chunks_));
  const VerletList& list = sim.verlet_list();
  const std::int32_t* pair_i = list.i.data();
  const std::int32_t* pair_j = list.j.data();
  const std::uint8_t* pair_shift = list.shift.data();
  const std::size_t list_size = list.size();
  // One pass over the records: powers with the full-step velocities, per segment (added in
  // order), and contacts per particle in per-thread integer counters (the same totals for
  // any thread count and order).
  struct PowerSums {
    double dn = 0, dt = 0, wt = 0;
    void add(const PowerSums& o) {
      dn += o.dn;
      dt += o.dt;
      wt += o.wt;
    }
  };
  std::vector<PowerSums> power(segments.size());
  const std::int64_t nseg = static_cast<std::int64_t>(segments.size());
  const int threads = omp_get_max_threads();
  if (counts_.size() < static_cast<std::size_t>(threads))
    counts_.resize(static_cast<std::size_t>(threads));
  std::int64_t carriers = 0, carrier_contacts = 0;
  const std::int64_t ni = static_cast<std::int64_t>(n);
  int team = 1;
  bool stale = false;  // a record names a pair the list no longer has
#pragma omp parallel
  {
#pragma omp single
    team = omp_get_num_threads();
    std::vector<std::int32_t>& mine = counts_[static_cast<std::size_t>(omp_get_thread_num())];
    mine.assign(n, 0);
#pragma omp for schedule(static) reduction(|| : stale)
    for (std::int64_t q = 0; q < nseg; ++q) {
      const Segment& seg = segments[static_cast<std::size_t>(q)];
      const PowerRecords& r = *seg.records;
      PowerSums s;
      for (std::size_t k = seg.begin; k < seg.end; ++k) {
        const std::size_t c = static_cast<std::size_t>(r.pair[k]);
        if (c >= list_size) {
          stale = true;
          continue;
        }
        const std::size_t i = static_cast<std::size_t>(pair_i[c]);
        const std::size_t j = static_cast<std::size_t>(pair_j[c]);
        ++mine[i];
        ++mine[j];
        const double ky = shift_ky(pair_shift[c]);
        const double nx = r.nx[k], ny = r.ny[k];
        const double vrx = p.vx[i] - (p.vx[j] + ky * vb), vry = p.vy[i] - p.vy[j];
        const double vn = vrx * nx + vry * ny;
        const double rot = p.radius[i] * p.omega[i] + p.radius[j] * p.omega[j];
        // v_t = (v_r - v_n n) - (R_i w_i + R_j w_j) t, t = (-n_y, n_x) (SPEC.md section 1).
        const double vtx = vrx - vn * nx + rot * ny;
        const double vty = vry - vn * ny - rot * nx;
        s.dn += r.normal_damping[k] * vn;
        s.dt += -(r.damp_tx[k] * vtx + r.damp_ty[k] * vty);
        s.wt += r.ftx[k] * vtx + r.fty[k] * vty;
      }
      power[static_cast<std::size_t>(q)] = s;
    }
#pragma omp for schedule(static) reduction(+ : carriers, carrier_contacts)
    for (std::int64_t a = 0; a < ni; ++a) {
      std::int64_t z = 0;
      for (int t = 0; t < team; ++t)
        z += counts_[static_cast<std::size_t>(t)][static_cast<std::size_t>(a)];
      if (z >= 2) {
        ++carriers;
        carrier_contacts += z;
      }
    }
  }
  if (stale)
    throw std::logic_error(
        "GlobalObservablesHook::finish: the Verlet list changed after the sampled step");
  g.contacts = c.contacts;
  g.coordination = n > 0 ? 2.0 * static_cast<double>(c.contacts) / static_cast<double>(n) : 0.0;
  g.rattlers = static_cast<std::int64_t>(n) - carriers;
  g.coordination_no_rattlers =
      carriers > 0 ? static_cast<double>(carrier_contacts) / static_cast<double>(carriers) : 0.0;

  g.kinetic_energy = ps.ke;
  g.rotational_energy = ps.kr;
  g.elastic_energy_normal = c.elastic_normal;
  g.elastic_energy_tangential = c.elastic_tangential;
  g.granular_temperature = n > 0 ? ps.tg / (2.0 * static_cast<double>(n)) : 0.0;
  g.injected_power = c.injected;
  PowerSums total_power;
  for (const PowerSums& s : power) total_power.add(s);
  g.dissipation_normal = total_power.dn;
  g.dissipation_tangential = total_power.dt;
  g.tangential_spring_energy_change = c.spring_change - c.discarded;
  g.dissipation_sliding =
      -total_power.wt - g.tangential_spring_energy_change / box_->dt - total_power.dt;
  g.torque_mean = n > 0 ? ps.torque / static_cast<double>(n) : 0.0;
  return g;
}

ObservablesWriter::ObservablesWriter(const std::string& path, bool overwrite, bool append) {
  const RecordFile r = open_record_file(path, "observables file", overwrite, append);
  f_ = r.file;
  path_ = path;
  if (r.needs_header) {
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
  require_written(f_, "observables file", path_);
}

void ObservablesWriter::flush() { flush_written(f_, "observables file", path_); }

}  // namespace dstmd
