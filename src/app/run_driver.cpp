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
#include <dstmd/app/cpu_contention.hpp>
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

#include "run_start.hpp"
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
  if (p.sweep)
    throw profile_error(p, "sweep",
                        "this profile describes a rate sweep ([sweep]): run it with 'dstmd sweep'");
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
  ThreadAdapter threads;  // fewer threads while other processes keep the CPUs busy
  if (const auto line = threads.start(); line && options.log) *options.log << *line << std::endl;
  StartingPoint start = options.resume ? resume_point(p) : fresh_start(p, options.log);
  Simulation& sim = *start.sim;
  // Spacings given in strain become steps now that the box is known.
  RunProfile resolved = p;
  resolve_spacing(resolved, sim.box().shear_rate(), sim.box().ly(),
                  smallest_diameter(sim.particles()));
  Stage stage(start.first_step, checked_last_step(p, start.first_step, "the start"),
              profile_sinks(resolved));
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
  const std::int64_t loop_first = sim.step_count();
  ProgressLog progress(options.log, sim, options.calibration_steps);
  progress.start(stage.last());
  try {
    if (!options.resume) loop.record_initial_state();
    while (sim.step_count() < stage.last()) {
      loop.run_to(std::min(progress.next_stop(), threads.next_stop(sim.step_count())));
      progress.report();
      if (const auto line = threads.poll(); line && options.log) *options.log << *line << std::endl;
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
