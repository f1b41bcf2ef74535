// The final data sink: the state of the last step as a LAMMPS data file.
#include <dstmd/app/sinks.hpp>
#include <dstmd/io/lammps_data.hpp>
#include <memory>

namespace dstmd {
namespace {

/// The final state as a LAMMPS data file.
class FinalDataSink final : public OutputSink {
 public:
  explicit FinalDataSink(const std::string& path)
      : OutputSink("output.data", path, OutputSchedule{0, false, true}) {}

  bool appends_on_resume() const override { return false; }
  void open(const Simulation&, OpenMode mode) override { replace_ = mode != OpenMode::create; }

 private:
  RecordCut scan(const Simulation&, std::int64_t, const InputErrorAt&) const override { return {}; }
  void write(const Simulation& sim, const StepSample&) override {
    const std::int64_t step = sim.step_count();
    write_lammps_data(path(), sim.particles(), sim.box(), sim.box().offset(step), step, replace_);
  }

  bool replace_ = false;
};

}  // namespace

std::unique_ptr<OutputSink> make_final_data_sink(const std::string& path) {
  return std::make_unique<FinalDataSink>(path);
}

}  // namespace dstmd
