// The observables sink: one CSV row of global observables per sampled step.
#include <dstmd/app/sinks.hpp>
#include <memory>

#include "record_scan.hpp"

namespace dstmd {
namespace {

class ObservablesSink final : public OutputSink {
 public:
  explicit ObservablesSink(const OutputSeries& spec)
      : OutputSink("output.observables", spec.file, OutputSchedule{spec.every, true, false}) {}

  Measurements needs(const Simulation&) const override {
    Measurements m;
    m.observables = true;
    return m;
  }
  void open(const Simulation&, OpenMode mode) override {
    if (mode == OpenMode::append) cut_file();
    writer_ = std::make_unique<ObservablesWriter>(path(), mode == OpenMode::overwrite,
                                                  mode == OpenMode::append);
  }
  void flush() override {
    if (writer_) writer_->flush();
  }

 private:
  RecordCut scan(const Simulation&, std::int64_t checkpoint_step,
                 const InputErrorAt& error) const override {
    LineRecordFormat f;
    f.what = "observables file";
    for (const auto& c : observable_columns()) f.header += (f.header.empty() ? "" : ",") + c;
    f.header += "\n";
    f.step_of = [](const std::string& line) { return parse_step(line.substr(0, line.find(','))); };
    return scan_line_records(path(), f, checkpoint_step, file_key(), error);
  }
  void write(const Simulation&, const StepSample& sample) override {
    writer_->write(*sample.observables);
  }

  std::unique_ptr<ObservablesWriter> writer_;
};

}  // namespace

std::unique_ptr<OutputSink> make_observables_sink(const OutputSeries& spec) {
  return std::make_unique<ObservablesSink>(spec);
}

}  // namespace dstmd
