// The checkpoint sink: the whole state, at multiples of `every` after n0 and at the end.
#include <dstmd/app/sinks.hpp>
#include <dstmd/io/checkpoint.hpp>
#include <memory>

namespace dstmd {
namespace {

class CheckpointSink final : public OutputSink {
 public:
  CheckpointSink(const OutputCheckpoint& spec, std::string profile_text)
      : OutputSink("output.checkpoint", spec.file, OutputSchedule{spec.every, false, true}),
        profile_text_(std::move(profile_text)) {}

  bool is_resume_point() const override { return true; }
  bool appends_on_resume() const override { return false; }
  void open(const Simulation&, OpenMode) override {}  // each checkpoint replaces the last

 private:
  RecordCut scan(const Simulation&, std::int64_t, const InputErrorAt&) const override { return {}; }
  void write(const Simulation& sim, const StepSample&) override {
    write_checkpoint(path(), sim, profile_text_);
  }

  std::string profile_text_;
};

}  // namespace

std::unique_ptr<OutputSink> make_checkpoint_sink(const OutputCheckpoint& spec,
                                                 std::string profile_text) {
  return std::make_unique<CheckpointSink>(spec, std::move(profile_text));
}
}  // namespace dstmd
