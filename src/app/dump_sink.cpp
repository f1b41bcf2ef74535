// The dump sink: LAMMPS text dump frames (io/lammps_dump.hpp).
#include <dstmd/app/sinks.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include <filesystem>
#include <fstream>
#include <memory>

#include "record_scan.hpp"

namespace dstmd {
namespace {

class DumpSink final : public OutputSink {
 public:
  explicit DumpSink(const OutputDump& spec)
      : OutputSink("output.dump", spec.file, OutputSchedule{spec.every, true, false}),
        columns_(spec.columns) {}

  void open(const Simulation&, OpenMode mode) override {
    if (mode == OpenMode::append) cut_file();
    writer_ = std::make_unique<DumpWriter>(path(), columns_, mode == OpenMode::overwrite,
                                           mode == OpenMode::append);
  }
  void flush() override {
    if (writer_) writer_->flush();
  }

 private:
  /// A frame starts at "ITEM: TIMESTEP"; one whose step line is missing, unterminated or
  /// after the checkpoint starts the cut.
  RecordCut scan(const Simulation&, std::int64_t checkpoint_step,
                 const InputErrorAt& error) const override {
    std::ifstream in(path(), std::ios::binary);
    if (!in) throw error(file_key(), "cannot read dump file '" + path() + "'");
    RecordCut cut;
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
      if (!complete || !n || *n > checkpoint_step) {
        cut.offset = line_start;
        return cut;
      }
      if (cut.last_kept && *n <= *cut.last_kept)
        throw error(file_key(), "dump file '" + path() + "' has frames out of order (step " +
                                    std::to_string(*n) + " after " +
                                    std::to_string(*cut.last_kept) +
                                    "); it was not written by this run");
      cut.last_kept = *n;
    }
    cut.offset = std::filesystem::file_size(path());
    return cut;
  }
  void write(const Simulation& sim, const StepSample&) override {
    const std::int64_t step = sim.step_count();
    writer_->write_frame(step, sim.particles(), sim.box(), sim.box().offset(step));
  }

  std::vector<std::string> columns_;
  std::unique_ptr<DumpWriter> writer_;
};

}  // namespace

std::unique_ptr<OutputSink> make_dump_sink(const OutputDump& spec) {
  return std::make_unique<DumpSink>(spec);
}

}  // namespace dstmd
