// The strip profile sink: per-strip stress, flow and power of sampled steps (SPEC.md 5).
#include <fmt/format.h>

#include <algorithm>
#include <dstmd/app/sinks.hpp>
#include <memory>

#include "record_scan.hpp"

namespace dstmd {
namespace {

double largest_radius(const Particles& p) {
  double r = 0;
  for (std::size_t a = 0; a < p.size(); ++a) r = std::max(r, p.radius[a]);
  return r;
}

class StripProfileSink final : public OutputSink {
 public:
  explicit StripProfileSink(const OutputStrips& spec)
      : OutputSink("output.strips", spec.file, OutputSchedule{spec.every, true, false}),
        spec_(spec) {}

  Measurements needs(const Simulation& sim) const override {
    Measurements m;
    m.strips = true;
    m.strip_width = target_width(sim);
    return m;
  }
  void open(const Simulation& sim, OpenMode mode) override {
    if (mode == OpenMode::append) cut_file();
    writer_ = std::make_unique<StripProfileWriter>(path(), mode == OpenMode::overwrite,
                                                   mode == OpenMode::append, preamble(sim));
  }
  void flush() override {
    if (writer_) writer_->flush();
  }

 private:
  double target_width(const Simulation& sim) const {
    return spec_.target_width(largest_radius(sim.particles()));
  }
  /// The strips as the hook will make them, with the actual width (SPEC.md section 5).
  std::string preamble(const Simulation& sim) const {
    const LeesEdwardsBox& box = sim.box();
    const double target = target_width(sim);
    const StripGrid grid(box.lx(), box.ly(), target);
    const std::string asked =
        spec_.width_in_radii ? fmt::format("{:.17g} = {:g}R, R = {:.17g} the largest radius",
                                           target, spec_.width, largest_radius(sim.particles()))
                             : fmt::format("{:.17g}", target);
    return fmt::format(
        "# dstmd strip profiles (SPEC.md section 5): {} strips of width w = Ly / {} = {:.17g} "
        "(asked for {}), Lx = {:.17g}, Ly = {:.17g}, strip area A_k = Lx w = {:.17g}\n"
        "# one row per (step, strip k from the bottom). Stress = -pressure tensor. sigma_n, "
        "sigma_t: contact stress, Irving-Kirkwood line splitting (sum_k A_k sigma^k = A "
        "sigma); sigma_k: kinetic about the strip mean flow; couple_stress = sigma_t_xy - "
        "sigma_t_yx; shear_rate_lsq: mass-weighted least-squares slope of vx(y) in the strip, "
        "shear_rate_central: (U_k+1 - U_k-1) / 2w; power_n = sigma_n_xy gd, power_t = "
        "couple_stress gd, for each estimator of gd\n",
        grid.count(), grid.count(), grid.width(), asked, box.lx(), box.ly(), grid.area());
  }
  RecordCut scan(const Simulation& sim, std::int64_t checkpoint_step,
                 const InputErrorAt& error) const override {
    const LeesEdwardsBox& box = sim.box();
    LineRecordFormat f;
    f.what = "strip profile file";
    f.header = preamble(sim) + StripProfileWriter::column_line();
    f.lines = static_cast<std::size_t>(StripGrid(box.lx(), box.ly(), target_width(sim)).count());
    const auto step_of = [](const std::string& line) {
      return parse_step(line.substr(0, line.find(',')));
    };
    f.step_of = step_of;
    f.belongs = [step_of](const std::string& line, std::int64_t step) {
      return step_of(line) == step;
    };
    return scan_line_records(path(), f, checkpoint_step, file_key(), error);
  }
  void write(const Simulation&, const StepSample& sample) override {
    writer_->write(*sample.strips);
  }

  OutputStrips spec_;
  std::unique_ptr<StripProfileWriter> writer_;
};

}  // namespace

std::unique_ptr<OutputSink> make_strip_profile_sink(const OutputStrips& spec) {
  return std::make_unique<StripProfileSink>(spec);
}

}  // namespace dstmd
