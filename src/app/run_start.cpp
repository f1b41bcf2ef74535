// The start of a run or a sweep (run_start.hpp).
#include "run_start.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <dstmd/app/packing.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/io/lammps_data.hpp>

namespace dstmd {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string format_seconds(double s) {
  if (s < 1.0) return fmt::format("{:.3f} s", s);
  if (s < 120.0) return fmt::format("{:.1f} s", s);
  if (s < 7200.0) return fmt::format("{:.1f} min", s / 60.0);
  return fmt::format("{:.2f} h", s / 3600.0);
}

double area_fraction(const Particles& p, double area) {
  double a = 0;
  for (std::size_t k = 0; k < p.size(); ++k) a += M_PI * p.radius[k] * p.radius[k];
  return a / area;
}

std::string format_bytes(double bytes) {
  if (bytes < 1e3) return fmt::format("{:.0f} B", bytes);
  if (bytes < 1e6) return fmt::format("{:.1f} kB", bytes / 1e3);
  if (bytes < 1e9) return fmt::format("{:.1f} MB", bytes / 1e6);
  if (bytes < 1e12) return fmt::format("{:.2f} GB", bytes / 1e9);
  return fmt::format("{:.3g} TB", bytes / 1e12);
}

namespace {

/// integrate.dt must be below the stability limit of one contact (time_step_stability.hpp);
/// `stage` names the part of the run that needs it when that is not the shear itself.
void require_stable_dt(const RunProfile& p, const ContactStability& s,
                       const std::string& stage = "") {
  if (!(p.dt < s.dt_limit()))
    throw profile_error(p, "integrate.dt", stage + unstable_time_step_message(s, p.dt));
}

/// The memory of a generated packing, refused before it is allocated: about 1.06 kB per
/// particle measured (maximum resident set at N = 4000 and 32000: particles, pair lists,
/// history map, cell grid, packing preparation), rounded up.
constexpr double kBytesPerParticle = 1200.0;

void require_memory_for(const RunProfile& p, std::int64_t n) {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return;  // unknown: let the allocation decide
  const double physical = static_cast<double>(pages) * static_cast<double>(page);
  const double estimate = kBytesPerParticle * static_cast<double>(n);
  if (estimate > physical)
    throw profile_error(p, "system.n",
                        fmt::format("a packing of {} disks needs about {:.1f} GB (about {:g} "
                                    "bytes per disk), more than the {:.1f} GB of physical memory "
                                    "of this machine",
                                    n, estimate / 1e9, kBytesPerParticle, physical / 1e9));
}

/// The data file's box must be wider than the largest neighbour cutoff 2 R_max + skin in
/// both directions: the neighbour search sees no self-images (cell_grid.hpp), the
/// generated packing requires the same (packing.cpp).
void require_box_wider_than_cutoff(const RunProfile& p, const LammpsData& d) {
  double r_max = 0.0;
  for (std::size_t k = 0; k < d.particles.size(); ++k)
    r_max = std::max(r_max, d.particles.radius[k]);
  const double cutoff = 2.0 * r_max + p.skin;
  if (!(std::min(d.lx, d.ly) > cutoff))
    throw profile_error(p, "system.lammps_data",
                        fmt::format("data file '{}': box {:g} x {:g} is not wider than the "
                                    "largest neighbour cutoff 2 R_max + neighbour.skin = {:g} "
                                    "(R_max = {:g}, skin = {:g}); a disk would meet its own "
                                    "image: give a larger box",
                                    *p.lammps_data, d.lx, d.ly, cutoff, r_max, p.skin));
}

/// The state a fresh run starts from.
struct InitialState {
  Particles particles;
  LeesEdwardsBox box;
  std::int64_t step = 0;
  std::string description;
};

InitialState initial_state(const RunProfile& p, std::ostream* log) {
  InitialState s;
  if (p.lammps_data) {
    const std::string& path = *p.lammps_data;
    std::error_code ec;
    if (!fs::exists(path, ec))
      throw profile_error(p, "system.lammps_data", "data file '" + path + "' does not exist");
    if (!fs::is_regular_file(path, ec))
      throw profile_error(p, "system.lammps_data", "'" + path + "' is not a regular file");
    LammpsData d;
    try {
      d = read_lammps_data(path);
      refuse_deep_overlaps(d, path);
    } catch (const InputError& e) {
      throw profile_error(p, "system.lammps_data", std::string("bad data file: ") + e.what());
    }
    if (d.particles.size() < 2)
      throw profile_error(p, "system.lammps_data",
                          "data file '" + path + "' has fewer than 2 atoms");
    require_box_wider_than_cutoff(p, d);
    checked_last_step(p, d.timestep, "the data file's timestep");
    require_stable_dt(p, lightest_contact_stability(d.particles, p.law, p.inertia, 0.0));
    s.box = LeesEdwardsBox(d.lx, d.ly, p.rate, p.dt, d.tilt, d.timestep);
    s.step = d.timestep;
    s.particles = std::move(d.particles);
    s.description = fmt::format("LAMMPS data {} (timestep {}, tilt {})", path, d.timestep, d.tilt);
    return s;
  }
  const PackingSpec& spec = *p.packing;
  require_memory_for(p, spec.n);
  // The lightest disks are the small ones. The preparation's drag adds to the normal
  // mode's damping: checked too, so that the preparation cannot blow up where the run
  // would not.
  const double small_mass = M_PI * spec.small_radius * spec.small_radius;
  require_stable_dt(p, contact_stability(p.law, p.inertia, 0.0, small_mass, small_mass));
  const double drag = PackingProtocol{}.viscous_damping;
  require_stable_dt(p, contact_stability(p.law, p.inertia, drag, small_mass, small_mass),
                    fmt::format("in the packing preparation (with its drag, LAMMPS fix viscous "
                                "{:g}): ",
                                drag));
  if (log) {
    *log << fmt::format("preparing packing: N = {}, phi = {}, seed = {} ...", spec.n, spec.phi,
                        spec.seed)
         << std::endl;
  }
  const auto t0 = Clock::now();
  Packing pk;
  try {
    pk = prepare_packing(spec, p.law, p.dt, p.inertia);
  } catch (const std::invalid_argument& e) {
    // A packing that cannot be made from these keys (too few disks for the cutoff).
    throw profile_error(p, "system", e.what());
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  for (std::size_t a = 0; a < pk.particles.size(); ++a)
    pk.particles.vx[a] += p.rate * pk.particles.y[a];
  s.box = LeesEdwardsBox(pk.lx, pk.ly, p.rate, p.dt, 0.0, 0);
  s.step = 0;
  s.particles = std::move(pk.particles);
  s.description = fmt::format("generated packing (seed {}, prepared in {}), vx = rate * y",
                              spec.seed, format_seconds(seconds));
  return s;
}

}  // namespace

/// integrate.dt must be below kNetworkDtMargin x the limit of the stiffest mode of the
/// initial contact network (network_stability.hpp).
void require_stable_network_dt(const RunProfile& p, const NetworkStability& net,
                               const ContactStability& one) {
  const double limit = kNetworkDtMargin * net.dt_limit();
  if (p.dt < limit) return;
  throw profile_error(
      p, "integrate.dt",
      fmt::format("dt = {:g} is not below {:.4g} = {:g} x {:.4g}, the velocity-Verlet stability "
                  "limit of the stiffest mode of the initial contact network ({} contacts; "
                  "w^2 = {:.4g}, damping rate {:.4g}; with a {:g} % safety factor on the power "
                  "iteration's estimate), although below {:.4g}, the limit of one contact "
                  "between the two lightest particles: a particle pressed by several neighbours "
                  "oscillates faster than one contact, and the run would boil or blow up. The "
                  "contact lasts t_c = {:.4g} (dt = t_c / {:.3g}); reduce integrate.dt",
                  p.dt, limit, kNetworkDtMargin, net.dt_limit(), net.contacts,
                  net.limiting.omega_squared, net.limiting.damping_rate,
                  100.0 * (NetworkStability::kEstimateSafety - 1.0), one.dt_limit(),
                  one.normal.contact_time(), one.normal.contact_time() / p.dt));
}

/// The run's last step must stay within +-kMaxStep (lees_edwards_box.hpp), and first +
/// steps must not overflow.
std::int64_t checked_last_step(const RunProfile& p, std::int64_t first, const std::string& from) {
  if (first < -kMaxStep || first > kMaxStep || p.steps > kMaxStep - first)
    throw profile_error(p, "run.steps",
                        fmt::format("the run would end at step {} + {} (first step from {}), "
                                    "beyond the step range +-2^53 = {} of checkpoints",
                                    first, p.steps, from, kMaxStep));
  return first + p.steps;
}

EngineSettings engine_settings(const RunProfile& p) {
  EngineSettings s;
  s.law = p.law;
  s.inertia = p.inertia;
  s.neighbours.skin = p.skin;
  s.neighbours.near_skin = p.near_skin;
  s.neighbours.sort_every = p.sort_every;
  s.viscous_damping = 0.0;
  s.kernel = p.kernel;
  return s;
}

StartingPoint fresh_start(const RunProfile& p, std::ostream* log) {
  InitialState s = initial_state(p, log);
  StartingPoint start;
  start.first_step = s.step;
  start.description = s.description;
  start.sim.emplace(std::move(s.particles), s.box, engine_settings(p), s.step);
  return start;
}

void log_scene(std::ostream& log, const RunProfile& p, const Simulation& sim, const Stage& stage,
               const std::string& description, const NetworkStability& net) {
  const LeesEdwardsBox& box = sim.box();
  log << fmt::format("initial state: {}\n", description);
  log << fmt::format(
      "N = {} disks, box {:.10g} x {:.10g}, phi = {:.5f}, shear rate {:g} (boundary "
      "velocity {:g}), dt = {:g}\n",
      sim.particles().size(), box.lx(), box.ly(), area_fraction(sim.particles(), box.area()),
      box.shear_rate(), box.boundary_velocity(), box.dt());
  log << fmt::format(
      "steps {} .. {} ({} steps, true strain {:g}), {} OpenMP thread(s), {} contact kernel\n",
      sim.step_count(), stage.last(), stage.last() - sim.step_count(),
      box.shear_rate() * box.dt() * static_cast<double>(p.steps), omp_get_max_threads(),
      isa_name(resolve_isa(sim.settings().kernel)));
  const ContactStability stab = lightest_contact_stability(sim.particles(), p.law, p.inertia, 0.0);
  log << fmt::format(
      "contact time t_c = {:.4g} (dt = t_c / {:.3g}); velocity-Verlet limit of one contact "
      "dt < {:.4g} ({} mode)\n",
      stab.normal.contact_time(), stab.normal.contact_time() / box.dt(), stab.dt_limit(),
      stab.limiting_mode());
  log << fmt::format(
      "contact network: {} contacts, stiffest mode w^2 = {:.4g} (one contact {:.4g}), "
      "velocity-Verlet limit dt < {:.4g} (power iteration, {} iterations{}); refused at "
      "dt >= {:.4g}\n",
      net.contacts, net.stiffest.omega_squared,
      std::fmax(stab.normal.omega_squared, stab.tangential.omega_squared), net.dt_limit(),
      net.iterations, net.converged ? "" : ", not converged", kNetworkDtMargin * net.dt_limit());
  for (const auto& s : stage.sinks())
    log << fmt::format("output {}: {}\n", s->file_key(), s->path());
  log.flush();
}

}  // namespace dstmd
