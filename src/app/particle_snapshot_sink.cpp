// The per-particle snapshot sink (SPEC.md section 6, particle_snapshot_writer.hpp).
#include <dstmd/app/particle_snapshot_writer.hpp>
#include <dstmd/app/sinks.hpp>
#include <memory>

#include "record_scan.hpp"

namespace dstmd {
namespace {

class ParticleSnapshotSink final : public OutputSink {
 public:
  explicit ParticleSnapshotSink(const OutputParticles& spec)
      : OutputSink("output.particles", spec.file, OutputSchedule{spec.every, true, false}) {}

  Measurements needs(const Simulation&) const override {
    Measurements m;
    m.particles = true;
    return m;
  }
  void open(const Simulation& sim, OpenMode mode) override {
    if (mode == OpenMode::append) cut_file();
    writer_ = std::make_unique<ParticleSnapshotWriter>(
        path(), sim.particles().size(), mode == OpenMode::overwrite, mode == OpenMode::append);
  }
  void flush() override {
    if (writer_) writer_->flush();
  }

 private:
  RecordCut scan(const Simulation& sim, std::int64_t checkpoint_step,
                 const InputErrorAt& error) const override {
    LineRecordFormat f;
    f.what = "particle snapshot file";
    const std::size_t n = sim.particles().size();
    f.header = ParticleSnapshotWriter::header(n);
    f.lines = n + 1;
    f.step_of = [](const std::string& line) -> std::optional<std::int64_t> {
      const std::string prefix = ParticleSnapshotWriter::kFramePrefix;
      if (line.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
      const std::string rest = line.substr(prefix.size());
      return parse_step(rest.substr(0, rest.find(' ')));
    };
    f.belongs = [](const std::string& line, std::int64_t) {
      return !line.empty() && line[0] != '#';
    };
    return scan_line_records(path(), f, checkpoint_step, file_key(), error);
  }
  void write(const Simulation& sim, const StepSample& sample) override {
    writer_->write(sim.particles(), sim.box(), *sample.particles);
  }

  std::unique_ptr<ParticleSnapshotWriter> writer_;
};

}  // namespace

std::unique_ptr<OutputSink> make_particle_snapshot_sink(const OutputParticles& spec) {
  return std::make_unique<ParticleSnapshotSink>(spec);
}

}  // namespace dstmd
