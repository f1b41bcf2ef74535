// The stages of a sweep and the plain run profile of each (sweep.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <dstmd/app/sweep.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <filesystem>

namespace dstmd {

namespace fs = std::filesystem;

std::int64_t stage_steps(double strain, double rate, double dt) {
  const double n = std::round(strain / (std::fabs(rate) * dt));
  return static_cast<std::int64_t>(std::clamp(n, 1.0, static_cast<double>(kMaxStep)));
}

std::vector<StagePlan> plan_stages(const RunProfile& p, std::int64_t first_step) {
  const SweepSpec& s = *p.sweep;
  const int width = std::max<int>(2, static_cast<int>(std::to_string(s.rates.size()).size()));
  std::vector<StagePlan> stages;
  std::int64_t first = first_step;
  for (std::size_t k = 0; k < s.rates.size(); ++k) {
    StagePlan st;
    st.index = k;
    st.rate = s.rates[k];
    st.first = first;
    const std::int64_t n = stage_steps(s.strain, st.rate, p.dt);
    if (first > kMaxStep || n > kMaxStep - first)
      throw profile_error(p, "sweep.strain",
                          fmt::format("stage {} (rate {:g}, {} steps) would end beyond step "
                                      "2^53 = {}, the step range of checkpoints",
                                      k + 1, st.rate, n, kMaxStep));
    st.last = first + n;
    st.directory =
        (fs::path(s.directory) / fmt::format("stage-{:0{}}", k + 1, width)).string();
    stages.push_back(st);
    first = st.last;
  }
  return stages;
}

RunProfile stage_profile(const RunProfile& sweep, const StagePlan& stage, double ly,
                         double small_diameter) {
  std::vector<std::string> removed = {"sweep", "ensemble"};
  std::vector<std::string> set = {fmt::format("shear.rate={:.17g}", stage.rate),
                                  fmt::format("run.steps={}", stage.steps())};
  // Each output: its file inside the stage directory (relative to the profile's directory,
  // so that the stage profile, stored in checkpoints, does not depend on where the sweep
  // was run), its spacing in steps.
  const auto place = [&](const std::string& section, const std::string& file,
                         std::int64_t every, const StrainSpacing& spacing, bool periodic) {
    const fs::path path = fs::path(stage.directory) / file;
    const fs::path relative = path.lexically_relative(sweep.base_dir);
    set.push_back(section + ".file=" +
                  toml_string(relative.empty() ? path.string() : relative.string()));
    if (!periodic) return;
    const std::int64_t n =
        spacing.given() ? spacing.steps(stage.rate, sweep.dt, ly, small_diameter) : every;
    removed.push_back(section + ".every_strain");
    removed.push_back(section + ".every_gamma");
    set.push_back(fmt::format("{}.every={}", section, n));
  };
  if (sweep.dump) place("output.dump", sweep.dump->file, sweep.dump->every, sweep.dump->spacing, true);
  if (sweep.observables)
    place("output.observables", sweep.observables->file, sweep.observables->every,
          sweep.observables->spacing, true);
  if (sweep.strips)
    place("output.strips", sweep.strips->file, sweep.strips->every, sweep.strips->spacing, true);
  if (sweep.particles)
    place("output.particles", sweep.particles->file, sweep.particles->every,
          sweep.particles->spacing, true);
  if (sweep.final_data) place("output.data", *sweep.final_data, 0, {}, false);
  return derive_profile(sweep, removed, set);
}

}  // namespace dstmd
