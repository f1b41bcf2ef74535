// The run driver (see run_driver.hpp for the guarantees).
//
// Decisions:
// - Phases as functions: check every output location (the sinks, output_sink.hpp), build
//   the starting point (data file, packing, or checkpoint), check the files a resume
//   appends to, only then open the outputs, then the run loop (run_loop.hpp) of one stage.
// - Step n0 outputs: after sim.setup() (LAMMPS's run setup, forces without a history
//   update) the dump frame holds the setup forces as LAMMPS's step-0 dump does; the
//   observables, strips and particles at n0 come from a second history-free force pass
//   with their hooks (sampler.hpp), which recomputes the same forces (same state, same
//   history, no rebuild in between).
// - A generated packing starts with the affine profile vx = rate * y, as the reference
//   start.in (`velocity all ramp vx 0 rate*Ly y 0 Ly`) gives start.data.
// - The run's first step n0 is the box origin step (data-file timestep or 0); a checkpoint
//   stores the box, so a resume recovers n0 and the last step n0 + [run] steps from it.
// - Calibration: the first min(calibration_steps, steps) steps of the loop itself are timed
//   (outputs included) and extrapolated; no steps are run twice.
#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <dstmd/analysis/observables.hpp>
#include <dstmd/app/packing.hpp>
#include <dstmd/app/run_driver.hpp>
#include <dstmd/app/run_loop.hpp>
#include <dstmd/app/sinks.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/engine/network_stability.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/time_step_stability.hpp>
#include <dstmd/io/checkpoint.hpp>
#include <dstmd/io/lammps_data.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace dstmd {
namespace {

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

/// integrate.dt must be below the stability limit of one contact (time_step_stability.hpp);
/// `stage` names the part of the run that needs it when that is not the shear itself.
void require_stable_dt(const RunProfile& p, const ContactStability& s,
                       const std::string& stage = "") {
  if (!(p.dt < s.dt_limit()))
    throw profile_error(p, "integrate.dt", stage + unstable_time_step_message(s, p.dt));
}

/// integrate.dt is refused at or above this fraction of the contact network's limit
/// (network_stability.hpp): the estimate already carries a 5 % safety factor, and the
/// network changes under shear (contacts open and close), so the refusal keeps a margin for
/// a network stiffer than the initial one. The paper's dt = 0.05 is ~t_c / 60, far below.
constexpr double kNetworkDtMargin = 0.9;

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

/// The simulation a run steps, where its stage starts, and what it was made from.
struct StartingPoint {
  std::optional<Simulation> sim;
  std::int64_t first_step = 0;  ///< n0: the run ends at n0 + [run] steps
  std::string description;
};

StartingPoint fresh_start(const RunProfile& p, std::ostream* log) {
  InitialState s = initial_state(p, log);
  StartingPoint start;
  start.first_step = s.step;
  start.description = s.description;
  start.sim.emplace(std::move(s.particles), s.box, engine_settings(p), s.step);
  return start;
}

/// The checkpoint of [output.checkpoint], checked against the profile.
StartingPoint resume_point(const RunProfile& p) {
  if (!p.checkpoint)
    throw profile_error(p, "output.checkpoint",
                        "--resume needs an [output.checkpoint] section naming the checkpoint "
                        "to continue from");
  const std::string& ckpt = p.checkpoint->file;
  std::error_code ec;
  if (!fs::exists(ckpt, ec))
    throw profile_error(p, "output.checkpoint.file",
                        "cannot resume: checkpoint '" + ckpt + "' does not exist");
  CheckpointContent content = read_checkpoint(ckpt);
  const std::vector<std::string> diff = profile_differences(content.profile_text, ckpt, p.text,
                                                            p.source, {"run.steps", "run.threads"});
  if (!diff.empty()) {
    std::string list;
    for (const auto& k : diff) list += (list.empty() ? "" : ", ") + k;
    throw profile_error(p, diff.front(),
                        "cannot resume: the profile differs from the one checkpoint '" + ckpt +
                            "' was written with (keys that differ: " + list +
                            "); only run.steps and run.threads may change");
  }
  StartingPoint start;
  start.first_step = content.box.origin_step();
  const std::int64_t ckpt_step = content.snapshot.step;
  checked_last_step(p, start.first_step, "the checkpoint");
  if (ckpt_step > start.first_step + p.steps)
    throw profile_error(
        p, "run.steps",
        fmt::format("cannot resume: the checkpoint is at step {}, after the "
                    "last step {} of this run (first step {} + steps {})",
                    ckpt_step, start.first_step + p.steps, start.first_step, p.steps));
  // The profile is the checkpoint's (checked above); a version 1 checkpoint lacks its
  // near_skin (the near list changes no result, only the speed).
  content.settings.neighbours.near_skin = p.near_skin;
  start.sim.emplace(restore_simulation(std::move(content)));
  start.description = fmt::format("checkpoint {} at step {}", ckpt, ckpt_step);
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

/// The calibration line after the first steps and a progress line every tenth of the run
/// (they split Simulation::run calls, which changes no result).
class ProgressLog {
 public:
  ProgressLog(std::ostream* log, const Simulation& sim, std::int64_t calibration_steps)
      : log_(log),
        sim_(sim),
        first_(sim.step_count()),
        total_(0),
        calibration_(0),
        every_(1),
        t0_(Clock::now()),
        calibration_steps_(calibration_steps) {}

  void start(std::int64_t last_step) {
    total_ = last_step - first_;
    calibration_ = std::min(calibration_steps_, total_);
    every_ = std::max<std::int64_t>(1, total_ / 10);
    t0_ = Clock::now();
  }
  std::int64_t total() const { return total_; }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - t0_).count(); }
  /// The step at which the next line is due (the last step if none).
  std::int64_t next_stop() const {
    const std::int64_t done = sim_.step_count() - first_;
    if (!log_) return first_ + total_;
    if (done < calibration_ && calibration_ < total_) return first_ + calibration_;
    const std::int64_t next = (std::max(done, calibration_) / every_ + 1) * every_;
    return first_ + std::min(next, total_);
  }
  /// The line due at the current step, if any.
  void report() const {
    const std::int64_t done = sim_.step_count() - first_;
    const std::size_t n = sim_.particles().size();
    if (!log_) return;
    if (done == calibration_ && calibration_ < total_) {
      const double t = elapsed();
      const double per_step = t / static_cast<double>(calibration_);
      *log_ << fmt::format(
                   "calibration: {} steps in {}, {:.3g} ns per particle-step; projected wall "
                   "time {} for {} steps",
                   calibration_, format_seconds(t), 1e9 * per_step / static_cast<double>(n),
                   format_seconds(per_step * static_cast<double>(total_)), total_)
            << std::endl;
    } else if (done % every_ == 0 && done < total_ && done > calibration_) {
      const double t = elapsed();
      const double remaining = t / static_cast<double>(done) * static_cast<double>(total_ - done);
      *log_ << fmt::format(
                   "step {} ({:.0f}%), strain {:.6g}, elapsed {}, remaining ~{}, {} list builds",
                   sim_.step_count(),
                   100.0 * static_cast<double>(done) / static_cast<double>(total_),
                   sim_.box().strain(sim_.step_count()), format_seconds(t),
                   format_seconds(remaining), sim_.neighbour_search().builds())
            << std::endl;
    }
  }

 private:
  std::ostream* log_;
  const Simulation& sim_;
  std::int64_t first_, total_, calibration_, every_;
  Clock::time_point t0_;
  std::int64_t calibration_steps_;
};

/// A blow-up: what was written stays valid (complete records of the steps before it, the
/// checkpoint, if any, the last finite state); the message says how to avoid it.
[[noreturn]] void report_instability(const RunProfile& p, const Simulation& sim, Stage& stage,
                                     const NumericalInstability& e) {
  stage.flush();
  const ContactStability stab = lightest_contact_stability(sim.particles(), p.law, p.inertia, 0.0);
  const std::optional<std::int64_t> ckpt = stage.last_resume_point();
  const std::string kept =
      p.checkpoint && ckpt
          ? fmt::format("the last checkpoint, '{}', holds step {}", p.checkpoint->file, *ckpt)
          : std::string("no checkpoint was written");
  throw std::runtime_error(
      fmt::format("{}.\n  The run stopped; outputs written before this step are kept and {}.\n  "
                  "dt = {:g} is below the stability limit {:.4g} of one contact, but a particle "
                  "pressed by several neighbours oscillates faster than one contact (twice the "
                  "frequency squared in a compressed chain): reduce integrate.dt (now t_c / "
                  "{:.3g}), or check the contact parameters and the initial overlaps",
                  e.what(), kept, p.dt, stab.dt_limit(), stab.normal.contact_time() / p.dt));
}

RunReport run_report(const Simulation& sim, const ProgressLog& progress, double seconds,
                     std::int64_t loop_first) {
  const std::size_t n = sim.particles().size();
  const std::int64_t total = progress.total();
  RunReport report;
  report.particles = n;
  report.first_step = loop_first;
  report.last_step = sim.step_count();
  report.wall_seconds = seconds;
  report.ns_per_particle_step =
      total > 0 ? 1e9 * seconds / (static_cast<double>(total) * static_cast<double>(n)) : 0.0;
  report.neighbour_builds = sim.neighbour_search().builds();
  report.near_list_prunes = sim.near_list().prunes();
  return report;
}

void log_summary(std::ostream& log, const Simulation& sim, const RunReport& r, std::int64_t total) {
  log << fmt::format(
      "done: {} steps in {} ({:.3g} ns per particle-step), {} neighbour-list "
      "builds, {} near-list prunes",
      total, format_seconds(r.wall_seconds), r.ns_per_particle_step, r.neighbour_builds,
      r.near_list_prunes);
  const StreamBalancer& b = sim.stream_balancer();
  if (b.threads() > 1) {
    // Unequal shares mean unequal cores (a busy neighbour on a shared host).
    std::string shares;
    for (int t = 0; t < b.threads(); ++t)
      shares += fmt::format("{}{:.0f} %", t ? " / " : "",
                            100.0 * static_cast<double>(b.split()[t + 1] - b.split()[t]) /
                                static_cast<double>(b.chunks()));
    log << fmt::format("; threads' shares of the particles at the end: {}", shares);
  }
  log << std::endl;
}

}  // namespace

RunReport run_profile(const RunProfile& p, const RunOptions& options) {
  if (options.overwrite && options.resume)
    throw InputError(p.source, 0, "", "--overwrite and --resume exclude each other");
  const OpenMode mode = options.resume      ? OpenMode::append
                        : options.overwrite ? OpenMode::overwrite
                                            : OpenMode::create;
  const InputErrorAt error = [&p](const std::string& key, const std::string& what) {
    return profile_error(p, key, what);
  };

  std::vector<std::unique_ptr<OutputSink>> sinks = profile_sinks(p);
  check_output_locations(sinks, mode, error);
  if (p.threads > 0) omp_set_num_threads(p.threads);
  StartingPoint start = options.resume ? resume_point(p) : fresh_start(p, options.log);
  Simulation& sim = *start.sim;
  Stage stage(start.first_step, checked_last_step(p, start.first_step, "the start"),
              std::move(sinks));
  if (options.resume) stage.prepare_resume(sim, sim.step_count(), error);
  const ContactStability one = lightest_contact_stability(sim.particles(), p.law, p.inertia, 0.0);
  // LAMMPS's run setup (a fresh start; a checkpoint holds its forces): the list and forces
  // of the initial state, whose contacts give the network's limit. Writes nothing.
  if (!sim.forces_valid()) sim.setup();
  const NetworkStability net = network_stability(sim);
  require_stable_network_dt(p, net, one);
  if (options.log) log_scene(*options.log, p, sim, stage, start.description, net);

  // Nothing before this point has written anything.
  stage.open(sim, mode);
  RunLoop loop(sim, stage);
  if (!options.resume) loop.record_initial_state();
  const std::int64_t loop_first = sim.step_count();
  ProgressLog progress(options.log, sim, options.calibration_steps);
  progress.start(stage.last());
  try {
    while (sim.step_count() < stage.last()) {
      loop.run_to(progress.next_stop());
      progress.report();
    }
    loop.finish();
  } catch (const NumericalInstability& e) {
    report_instability(p, sim, stage, e);
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    // An output failed during the run (a full disk): a run failure, not bad input.
    const std::optional<std::int64_t> ckpt = stage.last_resume_point();
    throw std::runtime_error(fmt::format(
        "{}\n  The run stopped at step {}; {}", e.what(), sim.step_count(),
        p.checkpoint && ckpt ? fmt::format("the last checkpoint, '{}', holds step {} (continue "
                                           "with --resume)",
                                           p.checkpoint->file, *ckpt)
                             : std::string("no checkpoint was written")));
  }
  const RunReport report = run_report(sim, progress, progress.elapsed(), loop_first);
  if (options.log) log_summary(*options.log, sim, report, progress.total());
  return report;
}

}  // namespace dstmd
