// The run driver (see run_driver.hpp for the guarantees).
//
// Decisions:
// - Phases: (1) check every output location and existing file, (2) build the initial state
//   (read the data file, prepare the packing, or read the checkpoint and scan the files a
//   resume appends to), (3) only then create, truncate or open output files, (4) step.
// - Step n0 outputs: after sim.setup() (LAMMPS's run setup, forces without a history
//   update) the dump frame holds the setup forces as LAMMPS's step-0 dump does; the
//   observables row comes from a second history-free force pass with the hook, which
//   recomputes the same forces (same state, same history, no rebuild in between).
// - A generated packing starts with the affine profile vx = rate * y, as the reference
//   start.in (`velocity all ramp vx 0 rate*Ly y 0 Ly`) gives start.data.
// - The run's first step n0 is the box origin step (data-file timestep or 0); a checkpoint
//   stores the box, so a resume recovers n0 and the last step n0 + [run] steps from it.
// - Calibration: the first min(calibration_steps, steps) steps of the loop itself are timed
//   (outputs included) and extrapolated; no steps are run twice.
#include <dstmd/app/run_driver.hpp>

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/io/checkpoint.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/io/lammps_data.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include <dstmd/analysis/observables.hpp>
#include <dstmd/app/packing.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/time_step_stability.hpp>

namespace dstmd {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct OutputFile {
  std::string key;  ///< dotted profile key naming the file
  std::string path;
};

std::vector<OutputFile> output_files(const RunProfile& p) {
  std::vector<OutputFile> out;
  if (p.dump) out.push_back({"output.dump.file", p.dump->file});
  if (p.observables) out.push_back({"output.observables.file", p.observables->file});
  if (p.checkpoint) out.push_back({"output.checkpoint.file", p.checkpoint->file});
  if (p.final_data) out.push_back({"output.data.file", *p.final_data});
  return out;
}

bool is_multiple(std::int64_t step, std::int64_t every) { return step % every == 0; }

/// The last multiple of `every` in [first, step], if any.
std::optional<std::int64_t> last_multiple(std::int64_t first, std::int64_t step,
                                          std::int64_t every) {
  std::int64_t m = step / every * every;
  if (m > step) m -= every;  // negative steps round toward zero
  if (m < first) return std::nullopt;
  return m;
}

std::optional<std::int64_t> parse_step(const std::string& s) {
  if (s.empty()) return std::nullopt;
  std::size_t used = 0;
  try {
    const long long v = std::stoll(s, &used);
    if (used != s.size()) return std::nullopt;
    return static_cast<std::int64_t>(v);
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

/// Where a file written by an earlier part of this run must be cut so that it ends with the
/// record of step `step`: the byte offset of the first record after it (or of a record cut
/// short by a crash), and the step of the last record kept.
struct Cut {
  std::uintmax_t offset = 0;
  std::optional<std::int64_t> last_kept;
};

Cut scan_dump(const RunProfile& p, const std::string& path, std::int64_t step) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw profile_error(p, "output.dump.file", "cannot read dump file '" + path + "'");
  Cut cut;
  std::uintmax_t pos = 0;
  std::string line;
  while (true) {
    const std::uintmax_t line_start = pos;
    if (!std::getline(in, line)) break;
    pos += line.size() + 1;
    if (line != "ITEM: TIMESTEP") continue;
    std::string ts;
    const bool complete = static_cast<bool>(std::getline(in, ts)) && !in.eof();
    pos += ts.size() + 1;
    const std::optional<std::int64_t> n = parse_step(ts);
    if (!complete || !n || *n > step) {
      cut.offset = line_start;
      return cut;
    }
    if (cut.last_kept && *n <= *cut.last_kept)
      throw profile_error(p, "output.dump.file",
                          "dump file '" + path + "' has frames out of order (step " +
                              std::to_string(*n) + " after " + std::to_string(*cut.last_kept) +
                              "); it was not written by this run");
    cut.last_kept = *n;
  }
  cut.offset = fs::file_size(path);
  return cut;
}

Cut scan_observables(const RunProfile& p, const std::string& path, std::int64_t step) {
  std::ifstream in(path, std::ios::binary);
  const std::string key = "output.observables.file";
  if (!in) throw profile_error(p, key, "cannot read observables file '" + path + "'");
  std::string line;
  const auto& cols = observable_columns();
  std::string header;
  for (std::size_t k = 0; k < cols.size(); ++k) header += (k ? "," : "") + cols[k];
  if (!std::getline(in, line) || line != header)
    throw profile_error(p, key,
                        "'" + path +
                            "' does not start with the observables header line; it "
                            "was not written by this run");
  Cut cut;
  std::uintmax_t pos = line.size() + 1;
  while (true) {
    const std::uintmax_t line_start = pos;
    if (!std::getline(in, line)) break;
    const bool complete = !in.eof();
    pos += line.size() + 1;
    const std::optional<std::int64_t> n = parse_step(line.substr(0, line.find(',')));
    if (!complete || !n || *n > step) {
      cut.offset = line_start;
      return cut;
    }
    if (cut.last_kept && *n <= *cut.last_kept)
      throw profile_error(p, key,
                          "'" + path + "' has rows out of order (step " + std::to_string(*n) +
                              " after " + std::to_string(*cut.last_kept) +
                              "); it was not written by this run");
    cut.last_kept = *n;
  }
  cut.offset = fs::file_size(path);
  return cut;
}

/// The last record kept must be the last one this run wrote up to the checkpoint.
void check_cut(const RunProfile& p, const std::string& key, const std::string& path, const Cut& cut,
               std::optional<std::int64_t> expected, std::int64_t ckpt_step) {
  if (cut.last_kept == expected) return;
  const auto name = [](std::optional<std::int64_t> s) {
    return s ? "step " + std::to_string(*s) : std::string("no record");
  };
  throw profile_error(p, key,
                      "cannot resume: '" + path + "' has " + name(cut.last_kept) +
                          " as its last record up to the checkpoint step " +
                          std::to_string(ckpt_step) + ", expected " + name(expected) +
                          "; it does not belong to this checkpoint");
}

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
    } catch (const InputError& e) {
      throw profile_error(p, "system.lammps_data", std::string("bad data file: ") + e.what());
    }
    if (d.particles.size() < 2)
      throw profile_error(p, "system.lammps_data",
                          "data file '" + path + "' has fewer than 2 atoms");
    require_stable_dt(p, lightest_contact_stability(d.particles, p.law, p.inertia, 0.0));
    s.box = LeesEdwardsBox(d.lx, d.ly, p.rate, p.dt, d.tilt, d.timestep);
    s.step = d.timestep;
    s.particles = std::move(d.particles);
    s.description = fmt::format("LAMMPS data {} (timestep {}, tilt {})", path, d.timestep, d.tilt);
    return s;
  }
  const PackingSpec& spec = *p.packing;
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
  Packing pk = prepare_packing(spec, p.law, p.dt, p.inertia);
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

}  // namespace

RunReport run_profile(const RunProfile& p, const RunOptions& options) {
  std::ostream* log = options.log;
  if (options.overwrite && options.resume)
    throw InputError(p.source, 0, "", "--overwrite and --resume exclude each other");

  // ---- 1. Output locations and existing files ------------------------------------------
  const std::vector<OutputFile> outputs = output_files(p);
  for (const OutputFile& o : outputs) {
    std::error_code ec;
    const fs::path path(o.path);
    const fs::path dir = path.parent_path();
    if (!fs::is_directory(dir, ec))
      throw profile_error(
          p, o.key,
          "the directory '" + dir.string() + "' of output file '" + o.path + "' does not exist");
    if (fs::is_directory(path, ec))
      throw profile_error(p, o.key, "output file '" + o.path + "' is a directory");
  }
  if (!options.resume && !options.overwrite) {
    for (const OutputFile& o : outputs) {
      std::error_code ec;
      if (fs::exists(fs::symlink_status(o.path, ec)))
        throw profile_error(p, o.key,
                            "output file '" + o.path +
                                "' exists; refusing to overwrite it (use --overwrite to "
                                "replace it, or --resume to continue from the checkpoint)");
    }
  }

  if (p.threads > 0) omp_set_num_threads(p.threads);

  // ---- 2. The state to start from -------------------------------------------------------
  std::optional<Simulation> sim;
  std::int64_t first_step = 0;  // n0: the run ends at n0 + steps
  Cut dump_cut, obs_cut;
  std::string description;
  if (options.resume) {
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
    const std::vector<std::string> diff = profile_differences(
        content.profile_text, ckpt, p.text, p.source, {"run.steps", "run.threads"});
    if (!diff.empty()) {
      std::string list;
      for (const auto& k : diff) list += (list.empty() ? "" : ", ") + k;
      throw profile_error(p, diff.front(),
                          "cannot resume: the profile differs from the one checkpoint '" + ckpt +
                              "' was written with (keys that differ: " + list +
                              "); only run.steps and run.threads may change");
    }
    first_step = content.box.origin_step();
    const std::int64_t ckpt_step = content.snapshot.step;
    if (ckpt_step > first_step + p.steps)
      throw profile_error(p, "run.steps",
                          fmt::format("cannot resume: the checkpoint is at step {}, after the "
                                      "last step {} of this run (first step {} + steps {})",
                                      ckpt_step, first_step + p.steps, first_step, p.steps));
    if (p.dump) {
      if (!fs::exists(p.dump->file, ec))
        throw profile_error(p, "output.dump.file",
                            "cannot resume: dump file '" + p.dump->file + "' does not exist");
      dump_cut = scan_dump(p, p.dump->file, ckpt_step);
      check_cut(p, "output.dump.file", p.dump->file, dump_cut,
                last_multiple(first_step, ckpt_step, p.dump->every), ckpt_step);
    }
    if (p.observables) {
      if (!fs::exists(p.observables->file, ec))
        throw profile_error(
            p, "output.observables.file",
            "cannot resume: observables file '" + p.observables->file + "' does not exist");
      obs_cut = scan_observables(p, p.observables->file, ckpt_step);
      check_cut(p, "output.observables.file", p.observables->file, obs_cut,
                last_multiple(first_step, ckpt_step, p.observables->every), ckpt_step);
    }
    // The profile is the checkpoint's (checked above); a version 1 checkpoint lacks its
    // near_skin (the near list changes no result, only the speed).
    content.settings.neighbours.near_skin = p.near_skin;
    sim.emplace(restore_simulation(std::move(content)));
    description = fmt::format("checkpoint {} at step {}", ckpt, ckpt_step);
  } else {
    InitialState s = initial_state(p, log);
    first_step = s.step;
    description = s.description;
    sim.emplace(std::move(s.particles), s.box, engine_settings(p), s.step);
  }
  const std::int64_t last_step = first_step + p.steps;
  const std::size_t n = sim->particles().size();
  const LeesEdwardsBox& box = sim->box();

  if (log) {
    *log << fmt::format("initial state: {}\n", description);
    *log << fmt::format(
        "N = {} disks, box {:.10g} x {:.10g}, phi = {:.5f}, shear rate {:g} (boundary "
        "velocity {:g}), dt = {:g}\n",
        n, box.lx(), box.ly(), area_fraction(sim->particles(), box.area()), box.shear_rate(),
        box.boundary_velocity(), box.dt());
    *log << fmt::format(
        "steps {} .. {} ({} steps, true strain {:g}), {} OpenMP thread(s), {} contact kernel\n",
        sim->step_count(), last_step, last_step - sim->step_count(),
        box.shear_rate() * box.dt() * static_cast<double>(p.steps), omp_get_max_threads(),
        isa_name(resolve_isa(sim->settings().kernel)));
    const ContactStability stab =
        lightest_contact_stability(sim->particles(), p.law, p.inertia, 0.0);
    *log << fmt::format(
        "contact time t_c = {:.4g} (dt = t_c / {:.3g}); velocity-Verlet limit of one contact "
        "dt < {:.4g} ({} mode)\n",
        stab.normal.contact_time(), stab.normal.contact_time() / box.dt(), stab.dt_limit(),
        stab.limiting_mode());
    for (const OutputFile& o : outputs) *log << fmt::format("output {}: {}\n", o.key, o.path);
    log->flush();
  }

  // ---- 3. Output files (nothing before this point has written anything) ----------------
  std::unique_ptr<DumpWriter> dump;
  std::unique_ptr<ObservablesWriter> obs;
  if (options.resume) {
    if (p.dump) fs::resize_file(p.dump->file, dump_cut.offset);
    if (p.observables) fs::resize_file(p.observables->file, obs_cut.offset);
  }
  if (p.dump)
    dump = std::make_unique<DumpWriter>(p.dump->file, p.dump->columns, options.overwrite,
                                        options.resume);
  if (p.observables)
    obs =
        std::make_unique<ObservablesWriter>(p.observables->file, options.overwrite, options.resume);

  // ---- 4. Steps -------------------------------------------------------------------------
  // Nothing non-finite is written: no dump frame or observables row of a broken state, and
  // no checkpoint or final data replacing the last good one. The displacement check of
  // every step catches blow-ups and NaN positions; this O(N) scan per output is the last
  // line (a NaN velocity, say, that has not moved a particle yet). Once per step: a step
  // with a dump frame, an observables row and a checkpoint scans once.
  std::int64_t finite_step = std::numeric_limits<std::int64_t>::min();
  const auto require_finite_state = [&]() {
    if (finite_step == sim->step_count()) return;
    const std::size_t a = first_non_finite(sim->particles());
    if (a < sim->particles().size())
      throw NumericalInstability(sim->step_count(),
                                 fmt::format("particle id {} has a non-finite position or velocity",
                                             sim->particles().id[a]));
    finite_step = sim->step_count();
  };
  const auto write_dump = [&](std::int64_t step) {
    require_finite_state();
    dump->write_frame(step, sim->particles(), sim->box(), sim->box().offset(step));
  };
  std::int64_t last_checkpoint = options.resume ? sim->step_count() : first_step - 1;
  const auto checkpoint_now = [&]() {
    if (dump) dump->flush();
    if (obs) obs->flush();
    require_finite_state();
    write_checkpoint(p.checkpoint->file, *sim, p.text);
    last_checkpoint = sim->step_count();
  };

  // One observables hook for the whole run (reset per sample: no allocation per sample).
  GlobalObservablesHook observables_hook(n);
  if (!options.resume) {
    sim->setup();
    const std::int64_t s0 = sim->step_count();
    if (dump && is_multiple(s0, p.dump->every)) write_dump(s0);
    if (obs && is_multiple(s0, p.observables->every)) {
      sim->evaluate_forces_without_history_update(observables_hook);
      require_finite_state();
      obs->write(observables_hook.finish(*sim));
    }
  }

  const std::int64_t loop_first = sim->step_count();
  const std::int64_t total = last_step - loop_first;
  const std::int64_t calibration = std::min(options.calibration_steps, total);
  const std::int64_t progress_every = std::max<std::int64_t>(1, total / 10);
  const auto t0 = Clock::now();
  const auto elapsed = [&]() { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  const auto sampled = [&](std::int64_t step) {
    return obs && is_multiple(step, p.observables->every);
  };
  // Something to do after the step that leaves `done` steps completed.
  const auto calibration_due = [&](std::int64_t done) {
    return log && done == calibration && calibration < total;
  };
  const auto progress_due = [&](std::int64_t done) {
    return log && done % progress_every == 0 && done < total && done > calibration;
  };
  const auto stop_after = [&](std::int64_t step, std::int64_t done) {
    return (dump && is_multiple(step, p.dump->every)) ||
           (p.checkpoint && (is_multiple(step, p.checkpoint->every) || step == last_step)) ||
           calibration_due(done) || progress_due(done);
  };
  try {
    for (std::int64_t done = 0; done < total;) {
      // Steps up to the next one that is sampled or followed by an output, in one
      // Simulation::run call, which fuses each step's last pass into the next step's first;
      // a sampled step ends the call and is the hooked one.
      const std::int64_t next = sim->step_count() + 1;
      std::int64_t k = 1;
      while (!sampled(next + k - 1) && done + k < total && !stop_after(next + k - 1, done + k)) ++k;
      if (sampled(next + k - 1)) {
        observables_hook.reset();
        sim->run(k, observables_hook);
        require_finite_state();
        obs->write(observables_hook.finish(*sim));
      } else {
        sim->run(k);
      }
      done += k;
      const std::int64_t step = sim->step_count();
      if (dump && is_multiple(step, p.dump->every)) write_dump(step);
      if (p.checkpoint && (is_multiple(step, p.checkpoint->every) || step == last_step))
        checkpoint_now();

      if (calibration_due(done)) {
        const double t = elapsed();
        const double per_step = t / static_cast<double>(calibration);
        *log << fmt::format(
                    "calibration: {} steps in {}, {:.3g} ns per particle-step; projected wall "
                    "time {} for {} steps",
                    calibration, format_seconds(t), 1e9 * per_step / static_cast<double>(n),
                    format_seconds(per_step * static_cast<double>(total)), total)
             << std::endl;
      } else if (progress_due(done)) {
        const double t = elapsed();
        const double remaining = t / static_cast<double>(done) * static_cast<double>(total - done);
        *log << fmt::format(
                    "step {} ({:.0f}%), strain {:.6g}, elapsed {}, remaining ~{}, {} list builds",
                    step, 100.0 * static_cast<double>(done) / static_cast<double>(total),
                    sim->box().strain(step), format_seconds(t), format_seconds(remaining),
                    sim->neighbour_search().builds())
             << std::endl;
      }
    }
  } catch (const NumericalInstability& e) {
    // What was written stays valid: the dump and observables hold complete records of
    // steps before the blow-up, and the checkpoint (if any) is the last finite state.
    if (dump) dump->flush();
    if (obs) obs->flush();
    const ContactStability stab =
        lightest_contact_stability(sim->particles(), p.law, p.inertia, 0.0);
    std::string kept = p.checkpoint && last_checkpoint >= first_step
                           ? fmt::format("the last checkpoint, '{}', holds step {}",
                                         p.checkpoint->file, last_checkpoint)
                           : std::string("no checkpoint was written");
    throw std::runtime_error(
        fmt::format("{}.\n  The run stopped; outputs written before this step are kept and {}.\n  "
                    "dt = {:g} is below the stability limit {:.4g} of one contact, but a particle "
                    "pressed by several neighbours oscillates faster than one contact (twice the "
                    "frequency squared in a compressed chain): reduce integrate.dt (now t_c / "
                    "{:.3g}), or check the contact parameters and the initial overlaps",
                    e.what(), kept, p.dt, stab.dt_limit(), stab.normal.contact_time() / p.dt));
  }
  const double loop_seconds = elapsed();

  // ---- 5. End of the run ----------------------------------------------------------------
  if (dump) dump->flush();
  if (obs) obs->flush();
  if (p.final_data) {
    require_finite_state();
    const std::int64_t step = sim->step_count();
    write_lammps_data(*p.final_data, sim->particles(), sim->box(), sim->box().offset(step), step,
                      options.overwrite || options.resume);
  }
  if (p.checkpoint && last_checkpoint != sim->step_count()) checkpoint_now();

  RunReport report;
  report.particles = n;
  report.first_step = loop_first;
  report.last_step = sim->step_count();
  report.wall_seconds = loop_seconds;
  report.ns_per_particle_step =
      total > 0 ? 1e9 * loop_seconds / (static_cast<double>(total) * static_cast<double>(n)) : 0.0;
  report.neighbour_builds = sim->neighbour_search().builds();
  report.near_list_prunes = sim->near_list().prunes();
  if (log) {
    *log << fmt::format(
        "done: {} steps in {} ({:.3g} ns per particle-step), {} neighbour-list "
        "builds, {} near-list prunes",
        total, format_seconds(loop_seconds), report.ns_per_particle_step, report.neighbour_builds,
        report.near_list_prunes);
    const StreamBalancer& b = sim->stream_balancer();
    if (b.threads() > 1) {
      // Unequal shares mean unequal cores (a busy neighbour on a shared host).
      std::string shares;
      for (int t = 0; t < b.threads(); ++t)
        shares += fmt::format("{}{:.0f} %", t ? " / " : "",
                              100.0 * static_cast<double>(b.split()[t + 1] - b.split()[t]) /
                                  static_cast<double>(b.chunks()));
      *log << fmt::format("; threads' shares of the particles at the end: {}", shares);
    }
    *log << std::endl;
  }
  return report;
}

}  // namespace dstmd
