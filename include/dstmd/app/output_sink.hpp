// Output sinks: the files a run writes, each one object that the run loop (stage.hpp) asks
// what it needs and when.
//
//   sink.schedule()      when it writes: multiples of `every`, the stage's first / last step
//   sink.needs()         which measurement of a sampled step its records come from
//   sink.check_location  before anything is written: directory, not a directory, no
//                        existing file unless it may be replaced
//   sink.prepare_resume  scan the existing file, check that its last record up to the
//                        checkpoint step is the one this run wrote there, note the cut
//   sink.open            create, replace, or cut and continue the file
//   sink.record          write one record (the loop has checked that the state is finite)
//   sink.flush
// A sink changes nothing on disk before open(): every check of every sink runs first.
#pragma once

#include <cstdint>
#include <dstmd/analysis/observables.hpp>
#include <dstmd/analysis/particle_stress.hpp>
#include <dstmd/analysis/strip_stress.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/engine/simulation.hpp>
#include <functional>
#include <optional>
#include <string>

namespace dstmd {

/// The measurements a sampled step can make (sampler.hpp makes the hook for a set of them).
struct Measurements {
  bool observables = false;  ///< GlobalObservablesHook (in the kernel when it is alone)
  bool strips = false;       ///< StripStressHook
  bool particles = false;    ///< ParticleStressHook
  double strip_width = 0;    ///< target width of the strips (StripStressHook), with strips
  bool any() const { return observables || strips || particles; }
  Measurements& operator|=(const Measurements& o) {
    observables |= o.observables;
    strips |= o.strips;
    particles |= o.particles;
    if (o.strips) strip_width = o.strip_width;
    return *this;
  }
};

/// What the step at hand measured; null for what it did not measure.
struct StepSample {
  const GlobalObservables* observables = nullptr;
  const StripProfile* strips = nullptr;
  const ParticleStress* particles = nullptr;
};

/// When a sink writes, over a stage whose state runs from step `first` to step `last`:
/// every step origin + k every in (first, last], and also `first` itself with at_first (if
/// it is one of them), and `last` with at_last. origin 0 gives LAMMPS's multiples of
/// `every`; a sweep stage sets origin = first, so that every stage samples from its start.
struct OutputSchedule {
  std::int64_t every = 0;  ///< > 0; 0: no periodic records
  bool at_first = true;    ///< a record of the stage's initial state (dump, observables)
  bool at_last = false;    ///< a record of the stage's final state (checkpoint, final data)
  std::int64_t origin = 0;

  bool periodic(std::int64_t step) const { return every > 0 && (step - origin) % every == 0; }
  bool due(std::int64_t step, std::int64_t first, std::int64_t last) const {
    if (step == first) return at_first && periodic(step);
    return (periodic(step) && step <= last) || (at_last && step == last);
  }
  /// The first due step in (after, last], if any.
  std::optional<std::int64_t> next(std::int64_t after, std::int64_t last) const;
  /// The last step in [first, step] that a stage starting at `first` writes a record of
  /// before reaching step `step` (the record a resume from `step` must find last).
  std::optional<std::int64_t> last_due(std::int64_t first, std::int64_t step) const;
};

/// Makes the InputError for a problem with a profile key (profile_error for a profile run;
/// plain_input_error for library users without one).
using InputErrorAt = std::function<InputError(const std::string& key, const std::string& what)>;
InputErrorAt plain_input_error(const std::string& source);

/// Where a resumed file is cut: the byte offset of the first record after the checkpoint
/// step (or of a record cut short by a crash), and the step of the last record kept.
struct RecordCut {
  std::uintmax_t offset = 0;
  std::optional<std::int64_t> last_kept;
};

enum class OpenMode {
  create,     ///< the file must not exist (checked by check_location)
  overwrite,  ///< replace an existing file
  append,     ///< resume: cut at the offset prepare_resume found, then continue
};

class OutputSink {
 public:
  virtual ~OutputSink() = default;
  OutputSink(const OutputSink&) = delete;
  OutputSink& operator=(const OutputSink&) = delete;

  /// The profile section ("output.dump"); messages name its `file` key.
  const std::string& section() const { return section_; }
  std::string file_key() const { return section_ + ".file"; }
  const std::string& path() const { return path_; }
  const OutputSchedule& schedule() const { return schedule_; }
  /// Periodic records at origin + k every from now on (Stage: a sweep stage's first step).
  void align_schedule(std::int64_t origin) { schedule_.origin = origin; }
  /// Step of the last record written or found (resume), if any.
  std::optional<std::int64_t> last_record() const { return last_record_; }

  /// What the sink's records are made of (the same at every step of a stage).
  virtual Measurements needs(const Simulation& sim) const {
    (void)sim;
    return {};
  }
  /// True for a checkpoint: the loop flushes every other sink before writing it, so that a
  /// resume from it finds their records complete.
  virtual bool is_resume_point() const { return false; }
  /// Whether a resume appends to this file (and prepare_resume must find it).
  virtual bool appends_on_resume() const { return true; }

  /// The directory exists, the path is not a directory, and with OpenMode::create the
  /// file does not exist. Throws the InputError of `error`.
  void check_location(OpenMode mode, const InputErrorAt& error) const;
  /// Resume from the checkpoint of step `checkpoint_step` of a stage starting at `first`:
  /// the file exists, its records up to the checkpoint step end with the one due last
  /// before it; remember where the records after it start (cut there by open()).
  void prepare_resume(const Simulation& sim, std::int64_t first, std::int64_t checkpoint_step,
                      const InputErrorAt& error);
  /// Create / replace / cut and continue the file (after every sink's checks).
  virtual void open(const Simulation& sim, OpenMode mode) = 0;
  /// Write the record of the current step; `sample` holds what needs() asked for.
  void record(const Simulation& sim, const StepSample& sample) {
    write(sim, sample);
    last_record_ = sim.step_count();
  }
  virtual void flush() {}

 protected:
  OutputSink(std::string section, std::string path, OutputSchedule schedule)
      : section_(std::move(section)), path_(std::move(path)), schedule_(schedule) {}

  /// Scan the file for the cut at `checkpoint_step` (records after it, or one cut short by
  /// a crash, are dropped). Throws for a file this run did not write.
  virtual RecordCut scan(const Simulation& sim, std::int64_t checkpoint_step,
                         const InputErrorAt& error) const = 0;
  virtual void write(const Simulation& sim, const StepSample& sample) = 0;
  /// For open(OpenMode::append): truncate the file at the cut.
  void cut_file() const;

 private:
  std::string section_, path_;
  OutputSchedule schedule_;
  std::optional<std::int64_t> last_record_;
  std::uintmax_t cut_offset_ = 0;
};

}  // namespace dstmd
