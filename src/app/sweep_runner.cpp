// The sweep runner (sweep.hpp for the guarantees).
//
// Decisions:
// - The ground truth of a resume is the checkpoints, never the manifest: the newest usable
//   checkpoint over all stages decides where to continue (a stage's final.ckpt: start the
//   next stage from it; a wall-time checkpoint: continue inside its stage).
// - A stage's final.ckpt is the last file it writes (after final.data and every flush), so
//   a stage with one is complete on disk; its wall-time checkpoints are removed after it.
// - A stage started again from the previous final state (no checkpoint of its own yet)
//   replaces the files an interrupted attempt left: they are this sweep's and are written
//   again bitwise.
// - The loop runs in pieces of about half a second (Simulation::run calls split anywhere
//   change no result): between pieces the stop request, the wall-time checkpoint and the
//   progress line are looked at.
// - The projection runs on a copy of the state (its records go to a scratch directory
//   that is removed): the real state and its outputs are untouched.
#include <fmt/format.h>
#include <omp.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <dstmd/app/checkpoint_pair.hpp>
#include <dstmd/app/piece_timer.hpp>
#include <dstmd/app/cpu_contention.hpp>
#include <dstmd/app/sinks.hpp>
#include <dstmd/app/sweep.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/core/numerical_instability.hpp>
#include <dstmd/engine/state_guard.hpp>
#include <dstmd/io/checkpoint.hpp>
#include <filesystem>
#include <fstream>

#include "directory_lock.hpp"
#include "run_start.hpp"
#include "sweep_progress.hpp"
#include "text_file.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// Keys that may change between a sweep's start and its resume: they change no result.
const std::vector<std::string> kResumableKeys = {"run.threads", "sweep.checkpoint_minutes"};

constexpr const char* kProfileFile = "profile.toml";
constexpr const char* kManifestFile = "sweep.json";
constexpr const char* kFinalCheckpoint = "final.ckpt";
/// Wall time of one piece of the loop between looks at stop requests and checkpoints.
constexpr double kPieceSeconds = 0.5;

/// What a killed process of this sweep can leave behind: a projection's scratch directory,
/// temporaries of the manifest and of profile.toml (checkpoints and data files use fixed
/// temporary names that the next write replaces).
void remove_leftovers(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> old;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".projection-", 0) == 0 || name.rfind("sweep.json.tmp.", 0) == 0 ||
        name.rfind("profile.toml.tmp.", 0) == 0)
      old.push_back(e.path());
  }
  for (const auto& p : old) fs::remove_all(p, ec);
}

/// Locks the sweep directory (directory_lock.hpp) or refuses, naming the holder.
DirectoryLock lock_directory(const RunProfile& p) {
  std::string holder;
  std::optional<DirectoryLock> lock = DirectoryLock::acquire(p.sweep->directory, holder);
  if (!lock)
    throw profile_error(p, "sweep.directory",
                        "'" + p.sweep->directory + "' is in use by another dstmd process (" +
                            holder + "); two processes on one sweep would mix their records: "
                            "wait for it or stop it ('dstmd status " + p.sweep->directory + "')");
  return std::move(*lock);
}

/// The directory is this sweep's (or free for it), and locked: checked before anything is
/// written. Sets whether it already held this sweep.
DirectoryLock claim_directory(const RunProfile& p, bool resume, std::ostream* log,
                              bool& existed) {
  existed = false;
  const fs::path dir(p.sweep->directory);
  std::error_code ec;
  const auto refuse = [&](const std::string& what) {
    return profile_error(p, "sweep.directory", what);
  };
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw refuse("'" + dir.string() + "' exists and is not a directory");
    const fs::path prof = dir / kProfileFile;
    if (!fs::exists(prof, ec)) {
      // Empty but for a lock (a sweep starting this moment, or one killed before its
      // profile was written): free, once the lock is ours.
      bool foreign = false;
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        foreign |= name != "lock" && name.rfind("profile.toml.tmp.", 0) != 0;
      }
      if (foreign)
        throw refuse("'" + dir.string() +
                     "' exists and holds files but no dstmd sweep (no profile.toml); it is "
                     "never written to: choose another [sweep] directory");
    } else {
      const std::vector<std::string> diff =
          profile_differences(read_text_file(prof.string()), prof.string(), p.text, p.source,
                              kResumableKeys);
      if (!diff.empty()) {
        std::string keys;
        for (const auto& k : diff) keys += (keys.empty() ? "" : ", ") + k;
        throw refuse("'" + dir.string() + "' holds a different sweep (keys that differ from " +
                     prof.string() + ": " + keys +
                     "); it is never overwritten: choose another [sweep] directory");
      }
      if (!resume)
        throw refuse("'" + dir.string() +
                     "' already holds this sweep: continue it with 'dstmd sweep --resume' (see "
                     "'dstmd status " + dir.string() + "'), or choose another directory");
      DirectoryLock lock = lock_directory(p);
      remove_leftovers(dir);
      existed = true;
      return lock;
    }
  } else if (resume && log) {
    *log << "nothing to resume in " << dir.string() << ": starting the sweep\n";
  }
  fs::create_directories(dir, ec);
  if (ec)
    throw refuse("cannot create the sweep directory '" + dir.string() + "': " + ec.message());
  DirectoryLock lock = lock_directory(p);
  replace_text_file((dir / kProfileFile).string(), p.text);
  return lock;
}

double free_bytes(const std::string& dir) {
  struct statvfs st {};
  if (statvfs(dir.c_str(), &st) != 0) return -1;
  return static_cast<double>(st.f_bavail) * static_cast<double>(st.f_frsize);
}

/// Where a sweep continues: a state and the stage it belongs to.
struct Continuation {
  std::optional<Simulation> sim;
  std::size_t stage = 0;
  bool inside = false;      ///< inside `stage` (a wall-time checkpoint), else at its start
  bool finished = false;    ///< every stage is done
  std::int64_t first_step = 0;  ///< first step of stage 0
  std::string description;
};

class SweepRun {
 public:
  SweepRun(const RunProfile& p, const SweepOptions& o) : p_(p), o_(o) {}

  SweepReport execute(bool existed);

 private:
  Continuation start_fresh();
  std::optional<Continuation> find_resume_point();
  void plan(std::int64_t first_step, const Simulation& sim);
  void load_manifest();
  void save_manifest();
  void prepare_stage(std::size_t k, const Continuation& c);
  void project(std::size_t k);
  /// Runs stage k to its end or to a stop request; true if it reached its end.
  bool run_stage(std::size_t k, bool inside);
  void checkpoint(std::size_t k, Stage& stage);
  [[noreturn]] void fail(std::size_t k, const std::string& what);

  const RunProfile& p_;
  const SweepOptions& o_;
  std::optional<Simulation> sim_;
  std::vector<StagePlan> stages_;
  std::vector<RunProfile> profiles_;
  SweepManifest manifest_;
  std::optional<SweepProgress> progress_;
  Clock::time_point last_checkpoint_ = Clock::now();
  bool stopped_ = false;
  ThreadAdapter threads_;  // fewer threads while other processes keep the CPUs busy
};

Continuation SweepRun::start_fresh() {
  RunProfile first = p_;
  first.rate = p_.sweep->rates.front();
  StartingPoint s = fresh_start(first, o_.log);
  Continuation c;
  c.sim = std::move(s.sim);
  c.first_step = s.first_step;
  c.description = s.description;
  return c;
}

void SweepRun::plan(std::int64_t first_step, const Simulation& sim) {
  stages_ = plan_stages(p_, first_step);
  profiles_.clear();
  for (const auto& s : stages_)
    profiles_.push_back(
        stage_profile(p_, s, sim.box().ly(), smallest_diameter(sim.particles())));
}

std::optional<Continuation> SweepRun::find_resume_point() {
  // Stage directories do not depend on where the sweep starts: plan with step 0 to name them.
  const std::vector<StagePlan> named = plan_stages(p_, 0);
  std::vector<std::string> messages;
  std::optional<Continuation> found;
  for (std::size_t k = named.size(); k-- > 0 && !found;) {
    const std::string& dir = named[k].directory;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    const CheckpointPair pair(dir);
    const std::string final_path = (fs::path(dir) / kFinalCheckpoint).string();
    // A checkpoint of stage k has its box origin at the stage's first step (set_shear_rate).
    std::int64_t first_step = 0;
    const auto belongs = [&](const CheckpointContent& c) {
      std::int64_t first = c.box.origin_step();
      for (std::size_t j = 0; j < k; ++j) first -= named[j].steps();
      const std::vector<StagePlan> plan = plan_stages(p_, first);
      const RunProfile expect = stage_profile(p_, plan[k], c.box.ly(),
                                              smallest_diameter(c.snapshot.particles));
      if (!profile_differences(c.profile_text, "checkpoint", expect.text, p_.source,
                               kResumableKeys)
               .empty())
        return false;
      first_step = first;
      return c.snapshot.step >= plan[k].first && c.snapshot.step <= plan[k].last;
    };
    std::optional<FoundCheckpoint> ckpt =
        newest_usable_checkpoint({final_path}, belongs, messages);
    bool at_end = false;
    if (ckpt) {
      at_end = ckpt->content.snapshot.step == plan_stages(p_, first_step)[k].last;
      if (!at_end) {
        messages.push_back("final checkpoint '" + final_path + "' is not at the stage's end");
        ckpt.reset();
      }
    }
    if (!ckpt) ckpt = newest_usable_checkpoint({pair.newest(), pair.previous()}, belongs, messages);
    if (!ckpt) continue;
    const std::int64_t first = first_step;
    Continuation c;
    c.first_step = first;
    c.description = fmt::format("checkpoint {} at step {}", ckpt->path, ckpt->content.snapshot.step);
    ckpt->content.settings.neighbours.near_skin = p_.near_skin;
    c.sim.emplace(restore_simulation(std::move(ckpt->content)));
    if (at_end) {
      c.finished = k + 1 == named.size();
      c.stage = k + 1;
      c.inside = false;
    } else {
      c.stage = k;
      c.inside = true;
    }
    found = std::move(c);
  }
  if (o_.log)
    for (const auto& m : messages) *o_.log << "resume: " << m << "\n";
  return found;
}

void SweepRun::load_manifest() {
  const std::string path = (fs::path(p_.sweep->directory) / kManifestFile).string();
  std::optional<SweepManifest> old;
  std::error_code ec;
  if (fs::exists(path, ec)) {
    try {
      old = read_manifest(path);
    } catch (const InputError& e) {
      if (o_.log) *o_.log << "the manifest is not readable (" << e.what() << "); writing it anew\n";
    }
  }
  manifest_ = SweepManifest{};
  manifest_.version = dstmd_version();
  manifest_.commit = dstmd_commit();
  manifest_.profile = p_.text;
  manifest_.profile_source = p_.source;
  manifest_.member_index = p_.member_index;
  manifest_.member_settings = p_.member_label;
  manifest_.particles = sim_->particles().size();
  manifest_.lx = sim_->box().lx();
  manifest_.ly = sim_->box().ly();
  manifest_.small_diameter = smallest_diameter(sim_->particles());
  for (std::size_t k = 0; k < stages_.size(); ++k) {
    StageRecord r;
    r.index = k + 1;
    r.directory = fs::path(stages_[k].directory).filename().string();
    r.rate = stages_[k].rate;
    r.strain = stages_[k].rate * p_.dt * static_cast<double>(stages_[k].steps());
    r.first_step = stages_[k].first;
    r.last_step = stages_[k].last;
    r.step = r.first_step;
    const RunProfile& sp = profiles_[k];
    if (sp.observables) r.outputs["output.observables"] = sp.observables->every;
    if (sp.strips) r.outputs["output.strips"] = sp.strips->every;
    if (sp.particles) r.outputs["output.particles"] = sp.particles->every;
    if (sp.dump) r.outputs["output.dump"] = sp.dump->every;
    // Earlier processes' wall time and state of the stage.
    if (old && k < old->stages.size() && old->stages[k].first_step == r.first_step) {
      r.wall_seconds = old->stages[k].wall_seconds;
      r.ns_per_particle_step = old->stages[k].ns_per_particle_step;
      r.status = old->stages[k].status == "done" ? "done" : "pending";
      r.step = old->stages[k].step;
    }
    manifest_.stages.push_back(r);
  }
}

void SweepRun::save_manifest() {
  write_manifest((fs::path(p_.sweep->directory) / kManifestFile).string(), manifest_);
}

void SweepRun::prepare_stage(std::size_t k, const Continuation& c) {
  Simulation& sim = *sim_;
  // The rate change between stages, exactly as the library loop does it; a fresh start
  // is already at stage 0's rate.
  if (k > 0 && !c.inside) sim.set_shear_rate(stages_[k].rate);
  if (!sim.forces_valid()) sim.setup();
}

void SweepRun::project(std::size_t k) {
  if (!o_.log && o_.force) return;
  // A copy of the state: its records measure the bytes per record, its steps the speed.
  Simulation probe = *sim_;
  const fs::path scratch =
      (o_.plan_only ? fs::temp_directory_path() : fs::path(p_.sweep->directory)) /
      fmt::format(".projection-{}", static_cast<long>(::getpid()));
  std::error_code ec;
  fs::remove_all(scratch, ec);
  fs::create_directories(scratch);
  StagePlan at = stages_[k];
  at.directory = scratch.string();
  at.first = at.last = probe.step_count();
  const RunProfile sp = stage_profile(p_, at, probe.box().ly(), smallest_diameter(probe.particles()));
  std::vector<std::unique_ptr<OutputSink>> sinks = profile_sinks(sp);
  const std::string ckpt = (scratch / kFinalCheckpoint).string();
  OutputCheckpoint spec;
  spec.file = ckpt;
  sinks.push_back(make_checkpoint_sink(spec, sp.text));
  std::map<std::string, double> bytes;  // per record, by section
  {
    Stage stage(at.first, at.last, std::move(sinks), RecordAlignment::stage_start);
    stage.open(probe, OpenMode::create);
    RunLoop loop(probe, stage);
    loop.record_initial_state();
    loop.finish();
    for (const auto& s : stage.sinks())
      bytes[s->section()] = static_cast<double>(fs::file_size(s->path(), ec));
  }
  fs::remove_all(scratch, ec);
  // Speed: steps of the copy for about half a second.
  const auto t0 = Clock::now();
  std::int64_t steps = 0;
  double seconds = 0;
  while (steps < 2000 && seconds < 0.5) {
    probe.run(10);
    steps += 10;
    seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  }
  const double per_step = seconds / static_cast<double>(steps);
  const double n = static_cast<double>(probe.particles().size());
  double total_time = 0, total_bytes = 0;
  std::string table;
  for (std::size_t j = k; j < stages_.size(); ++j) {
    const RunProfile& sj = profiles_[j];
    const std::int64_t left = stages_[j].last - (j == k ? sim_->step_count() : stages_[j].first);
    double disk = bytes["output.checkpoint"] + bytes["output.data"];
    const auto records = [&](std::int64_t every) {
      return static_cast<double>(left / every + 1);
    };
    if (sj.observables) disk += records(sj.observables->every) * bytes["output.observables"];
    if (sj.strips) disk += records(sj.strips->every) * bytes["output.strips"];
    if (sj.particles) disk += records(sj.particles->every) * bytes["output.particles"];
    if (sj.dump) disk += records(sj.dump->every) * bytes["output.dump"];
    const double t = per_step * static_cast<double>(left);
    total_time += t;
    total_bytes += disk;
    table += fmt::format("  {:>5}  {:>10.4g}  {:>12}  {:>12}  {:>10}\n", j + 1, stages_[j].rate, left,
                         format_seconds(t), format_bytes(disk));
  }
  // The wall-time checkpoints of the running stage: two at most at a time.
  total_bytes += 2 * bytes["output.checkpoint"];
  std::string where = p_.sweep->directory;
  while (!fs::exists(where, ec) && fs::path(where).has_parent_path() &&
         fs::path(where).parent_path() != fs::path(where))
    where = fs::path(where).parent_path().string();  // the disk the sweep will be on
  const double free = free_bytes(where);
  if (o_.log) {
    *o_.log << fmt::format(
        "projection ({} steps of a copy of the state: {:.3g} ns per particle-step, outputs "
        "excluded; disk from one record of each output):\n  stage        rate         steps"
        "     wall time        disk\n{}  total{:>40}  {:>10}  (free: {})\n",
        steps, 1e9 * per_step / n, table, format_seconds(total_time), format_bytes(total_bytes),
        free >= 0 ? format_bytes(free) : std::string("unknown"));
    o_.log->flush();
  }
  if (free >= 0 && total_bytes > free && !o_.force && !o_.plan_only)
    throw profile_error(p_, "sweep.directory",
                        fmt::format("the sweep's outputs need about {} but only {} are free in "
                                    "'{}': free space, write fewer records (every / "
                                    "every_strain), or start with --force",
                                    format_bytes(total_bytes), format_bytes(free),
                                    p_.sweep->directory));
}

void SweepRun::checkpoint(std::size_t k, Stage& stage) {
  // A checkpoint is a state to continue from: never one of a blown-up integration.
  const Particles& p = sim_->particles();
  if (const std::size_t a = first_non_finite(p); a < p.size())
    throw NumericalInstability(sim_->step_count(),
                               fmt::format("particle id {} has a non-finite position or velocity", p.id[a]));
  if (const std::optional<std::string> wrong = state_out_of_bounds(*sim_))
    throw NumericalInstability(sim_->step_count(), *wrong);
  stage.flush();
  CheckpointPair(stages_[k].directory).write(*sim_, profiles_[k].text);
  last_checkpoint_ = Clock::now();
  manifest_.stages[k].step = sim_->step_count();
}

void SweepRun::fail(std::size_t k, const std::string& what) {
  manifest_.status = "failed";
  manifest_.message = what;
  manifest_.stages[k].status = "failed";
  try {
    save_manifest();
  } catch (const std::exception&) {
    // the failure itself is what the user must see
  }
  throw std::runtime_error(what);
}

bool SweepRun::run_stage(std::size_t k, bool inside) {
  Simulation& sim = *sim_;
  const StagePlan& plan = stages_[k];
  const RunProfile& sp = profiles_[k];
  fs::create_directories(plan.directory);
  const CheckpointPair pair(plan.directory);
  std::vector<std::unique_ptr<OutputSink>> sinks = profile_sinks(sp);
  OutputCheckpoint final_spec;
  final_spec.file = (fs::path(plan.directory) / kFinalCheckpoint).string();
  sinks.push_back(make_checkpoint_sink(final_spec, sp.text));  // last: the stage's commit point
  Stage stage(plan.first, plan.last, std::move(sinks), RecordAlignment::stage_start);
  const InputErrorAt error = [&sp](const std::string& key, const std::string& what) {
    return profile_error(sp, key, what);
  };
  OpenMode mode = OpenMode::overwrite;
  if (inside) {
    stage.prepare_resume(sim, sim.step_count(), error);
    mode = OpenMode::append;
  } else {
    pair.remove();  // an earlier attempt's, if any: none was usable
  }
  const ContactStability one = lightest_contact_stability(sim.particles(), sp.law, sp.inertia, 0.0);
  require_stable_network_dt(sp, network_stability(sim), one);

  manifest_.status = "running";
  manifest_.stages[k].status = "running";
  const double wall_before = manifest_.stages[k].wall_seconds;
  progress_->begin_stage(k, sim.step_count());
  stage.open(sim, mode);
  RunLoop loop(sim, stage);
  save_manifest();
  const double interval = 60.0 * p_.sweep->checkpoint_minutes;
  PieceTimer pieces(kPieceSeconds, 8);
  const auto t_start = Clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - t_start).count(); };
  auto last_manifest = Clock::now();
  const auto account = [&] {
    const std::int64_t run = progress_->stage_steps_run();
    manifest_.stages[k].wall_seconds = wall_before + progress_->stage_seconds();
    if (run > 0)
      manifest_.stages[k].ns_per_particle_step =
          1e9 * progress_->stage_seconds() /
          (static_cast<double>(run) * static_cast<double>(sim.particles().size()));
  };
  try {
    if (!inside) loop.record_initial_state();
    while (sim.step_count() < plan.last) {
      loop.run_to(std::min(plan.last, pieces.next_stop(sim.step_count(), seconds())));
      progress_->update(sim.step_count());
      if (const auto line = threads_.poll(); line && o_.log) {
        progress_->interrupt();
        *o_.log << *line << std::endl;
      }
      if (sim.step_count() >= plan.last) break;
      const bool stop = o_.stop_requested && o_.stop_requested();
      const double since = std::chrono::duration<double>(Clock::now() - last_checkpoint_).count();
      if (stop || since >= interval) {
        checkpoint(k, stage);
        account();
        save_manifest();
        last_manifest = Clock::now();
      } else if (std::chrono::duration<double>(Clock::now() - last_manifest).count() >= 30.0) {
        account();
        save_manifest();  // a heartbeat for `dstmd status`
        last_manifest = Clock::now();
      }
      if (stop) {
        stopped_ = true;
        progress_->interrupt();
        manifest_.status = "stopped";
        manifest_.stages[k].status = "stopped";
        manifest_.message = fmt::format("stopped on request at step {}", sim.step_count());
        save_manifest();
        return false;
      }
    }
    loop.finish();
  } catch (const NumericalInstability& e) {
    stage.flush();
    fail(k, fmt::format("{}.\n  The sweep stopped in stage {} (rate {:g}); its outputs up to "
                        "this step are kept, and 'dstmd sweep --resume' continues from the last "
                        "checkpoint. Reduce integrate.dt or check the contact parameters",
                        e.what(), k + 1, plan.rate));
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    fail(k, fmt::format("{}\n  The sweep stopped at step {} in stage {}; 'dstmd sweep --resume' "
                        "continues from the last checkpoint",
                        e.what(), sim.step_count(), k + 1));
  }
  pair.remove();
  account();
  manifest_.stages[k].status = "done";
  manifest_.stages[k].step = plan.last;
  progress_->end_stage(k);
  save_manifest();
  last_checkpoint_ = Clock::now();  // the final checkpoint is one
  return true;
}

SweepReport SweepRun::execute(bool existed) {
  if (const auto line = threads_.start(); line && o_.log) *o_.log << *line << std::endl;
  if (o_.plan_only) {
    std::optional<Continuation> c = existed ? find_resume_point() : std::nullopt;
    if (!c) c = start_fresh();
    sim_ = std::move(c->sim);
    plan(c->first_step, *sim_);
    SweepReport report;
    report.stages = stages_.size();
    if (c->finished) return report;
    prepare_stage(c->stage, *c);
    project(c->stage);
    return report;
  }
  std::optional<Continuation> c;
  if (existed) {
    c = find_resume_point();
    if (!c && o_.log) *o_.log << "resume: no usable checkpoint: starting from the initial state\n";
  }
  if (!c) c = start_fresh();
  sim_ = std::move(c->sim);
  plan(c->first_step, *sim_);
  load_manifest();
  SweepReport report;
  report.stages = stages_.size();
  if (o_.log)
    *o_.log << fmt::format("sweep: {} stages, rates {:g} .. {:g}, true strain {:g} each, "
                           "directory {}\nstate: {}\n",
                           stages_.size(), stages_.front().rate, stages_.back().rate,
                           p_.sweep->strain, p_.sweep->directory, c->description);
  for (std::size_t k = 0; k < std::min(c->stage, stages_.size()); ++k) {
    manifest_.stages[k].status = "done";
    manifest_.stages[k].step = stages_[k].last;
  }
  const auto t0 = Clock::now();
  if (!c->finished) {
    progress_.emplace(o_.log, o_.live_progress, o_.log_seconds, sim_->particles().size(), p_.dt,
                      stages_);
    prepare_stage(c->stage, *c);
    project(c->stage);
    for (std::size_t k = c->stage; k < stages_.size(); ++k) {
      if (k > c->stage) prepare_stage(k, Continuation{});
      if (!run_stage(k, k == c->stage && c->inside)) break;
    }
  }
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  report.step = sim_->step_count();
  for (const auto& s : manifest_.stages) report.stages_done += s.status == "done";
  report.finished = report.stages_done == stages_.size();
  report.stopped = stopped_;
  if (report.finished) {
    manifest_.status = "done";
    manifest_.message.clear();
    save_manifest();
    if (o_.log)
      *o_.log << fmt::format("sweep done: {} stages, in {} ({}), step {}\n", stages_.size(),
                             p_.sweep->directory, format_seconds(report.wall_seconds),
                             report.step);
  } else if (stopped_ && o_.log) {
    *o_.log << fmt::format("sweep stopped at step {} with a checkpoint; continue with 'dstmd "
                           "sweep --resume'\n",
                           report.step);
  }
  return report;
}

}  // namespace

SweepReport run_sweep(const RunProfile& p, const SweepOptions& o) {
  if (!p.sweep)
    throw profile_error(p, "sweep", "no [sweep] table: this profile is a run ('dstmd run')");
  if (p.ensemble)
    throw profile_error(p, "ensemble", "a profile with [ensemble] runs through run_ensemble");
  std::error_code ec;
  bool existed = false;
  std::optional<DirectoryLock> lock;  // held until the sweep returns
  if (o.plan_only)
    existed = fs::exists(fs::path(p.sweep->directory) / kProfileFile, ec);
  else
    lock.emplace(claim_directory(p, o.resume, o.log, existed));
  if (p.threads > 0) omp_set_num_threads(p.threads);
  SweepRun run(p, o);
  return run.execute(existed);
}

}  // namespace dstmd
