// Cross-check against the shipped LAMMPS reference run (reference/lammps-paper-params):
// start.data -> 1000 steps of gran/hooke/history + nve/sphere disc + deform xy erate 1e-4
// remap v, dumped every 250 steps. dstmd must follow it to 1e-8 relative in every column,
// with the reference contact kernel (LAMMPS's operation order) and with the vector kernel
// the CPU selects automatically (its rounding differs at the ulp level).
#include <gtest/gtest.h>

#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include <dstmd/io/lammps_data.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {

// Readable parameter in test listings (ctest names): found by argument-dependent lookup.
[[maybe_unused]] static void PrintTo(KernelIsa isa, std::ostream* os) { *os << isa_name(isa); }

namespace {

const std::vector<std::string> kCompared = {"x", "y", "vx", "vy", "omegaz", "fx", "fy", "tqz"};
constexpr double kTolerance = 1e-8;
/// The paper's time step (the box owns it).
constexpr double kDt = 0.05;

std::string reference_file(const std::string& name) {
  return test::shared_reference_dir() + "/lammps-paper-params/" + name;
}

/// run.in: pair_style gran/hooke/history 1.0 0.5 1.0 1.0 1.0 1, fix nve/sphere disc,
/// dt 0.05, neighbor 0.2.
EngineSettings paper_settings(KernelIsa kernel) {
  EngineSettings s;
  s.kernel = kernel;
  s.law.kn = 1.0;
  s.law.kt = 0.5;
  s.law.gamma_n = 1.0;
  s.law.gamma_t = 1.0;
  s.law.mu = 1.0;
  s.law.tangential_damping = true;
  s.law.mass_weighted_damping = true;
  s.inertia = InertiaShape::disc;
  s.neighbours.skin = 0.2;
  return s;
}

/// Compare the engine's state with a dump frame, particles matched by id. The deviation
/// of a value is |a - b| / max(|b|, column RMS of the reference frame): the RMS keeps
/// values near zero (rattlers have forces exactly 0 and vy ~ 1e-99) from dominating.
///
/// A particle that one program has wrapped across y and the other not yet (each wraps only
/// at its own list builds) is unfolded with k = round(dy / Ly): y - k Ly, vx - k rate Ly,
/// x - k s modulo Lx, where s is the offset of the *previous* step, s(n-1) = header tilt
/// - rate Ly dt. Why: a wrap at a list build during step m uses the geometry of that force
/// evaluation, s(m-1) (SPEC.md section 2; LAMMPS's pbc() at reneighbouring sees the tilt
/// set at the end of step m-1), giving x - s(m-1); drifting on with vx - rate Ly then
/// moves the image offset on to s(n-1) at step n. The experiment is in
/// test_lammps_live.cpp: unfolded with s(n-1) the positions agree to 1e-13, with the header
/// tilt s(n) they are off by rate Ly dt (2.5e-5 relative). This reference run has a single
/// crossing, which both programs wrapped before the next dumped step.
FrameDeviation compare(const Simulation& sim, const DumpFrame& frame, double unfold_offset) {
  const LeesEdwardsBox& box = sim.box();
  return compare_with_dump_frame(frame, sim.particles(), box.lx(), box.ly(), unfold_offset,
                                 box.boundary_velocity(), kCompared);
}

void report(const FrameDeviation& d, std::int64_t step) {
  std::printf("step %5lld  unfolded %3zu |", static_cast<long long>(step), d.unfolded);
  for (const std::string& c : kCompared) std::printf(" %s %.2e", c.c_str(), d.max_relative.at(c));
  std::printf("\n");
}

double worst(const FrameDeviation& d) {
  double w = 0.0;
  for (const auto& [c, v] : d.max_relative) w = std::max(w, v);
  return w;
}

/// Parameter: EngineSettings::kernel.
class LammpsReference : public ::testing::TestWithParam<KernelIsa> {
 protected:
  void SetUp() override {
    data_ = read_lammps_data(reference_file("start.data"));
    frames_ = read_lammps_dump(reference_file("traj.dump"));
    ASSERT_EQ(frames_.size(), 5u);
  }
  Simulation make_simulation() const {
    const EngineSettings s = paper_settings(GetParam());
    const LeesEdwardsBox box(data_.lx, data_.ly, 1e-4, kDt, data_.tilt, data_.timestep);
    return Simulation(data_.particles, box, s, data_.timestep);
  }
  /// Offset of the geometry the positions of the frame at step n belong to: s(n-1).
  static double previous_offset(const Simulation& sim, const DumpFrame& f) {
    return sim.box().offset(f.timestep - 1);
  }
  LammpsData data_;
  std::vector<DumpFrame> frames_;
};

TEST_P(LammpsReference, DumpHeaderTiltIsTheOffsetOfItsStep) {
  Simulation sim = make_simulation();
  for (const DumpFrame& f : frames_) {
    EXPECT_NEAR(sim.box().offset(f.timestep), f.xy, 1e-12) << "step " << f.timestep;
    EXPECT_DOUBLE_EQ(f.xhi - f.xlo, data_.lx);
  }
}

TEST_P(LammpsReference, FollowsLammpsForThousandSteps) {
  Simulation sim = make_simulation();
  sim.setup();  // LAMMPS's run setup: forces at step 0 without a history update
  double max_over_run = 0.0;
  std::size_t unfolded_seen = 0;
  std::map<std::string, double> max_per_column;
  for (const DumpFrame& f : frames_) {
    while (sim.step_count() < f.timestep) sim.step();
    const FrameDeviation d = compare(sim, f, previous_offset(sim, f));
    report(d, f.timestep);
    for (const std::string& c : kCompared) {
      EXPECT_LE(d.max_relative.at(c), kTolerance)
          << "column " << c << " at step " << f.timestep << ", worst id " << d.worst_id.at(c);
      max_per_column[c] = std::max(max_per_column[c], d.max_relative.at(c));
    }
    max_over_run = std::max(max_over_run, worst(d));
    unfolded_seen += d.unfolded;
  }
  for (const auto& [c, v] : max_per_column) RecordProperty("max_rel_" + c, std::to_string(v));
  std::printf(
      "max relative deviation over the run: %.3e; builds %lld, crossings %lld, "
      "unfolded particle-frames %zu\n",
      max_over_run, static_cast<long long>(sim.neighbour_search().builds()),
      static_cast<long long>(sim.boundary_crossings()), unfolded_seen);
}

TEST_P(LammpsReference, MatchDoesNotDependOnTheListBuildSchedule) {
  // Rebuilding (and so wrapping) at every step moves particles into other images at other
  // times than LAMMPS does; after unfolding the states must still agree.
  EngineSettings s = paper_settings(GetParam());
  s.neighbours.rebuild_every_step = true;
  const LeesEdwardsBox box(data_.lx, data_.ly, 1e-4, kDt, data_.tilt, data_.timestep);
  Simulation sim(data_.particles, box, s, data_.timestep);
  sim.setup();
  for (const DumpFrame& f : frames_) {
    while (sim.step_count() < f.timestep) sim.step();
    const FrameDeviation d = compare(sim, f, previous_offset(sim, f));
    report(d, f.timestep);
    EXPECT_LE(worst(d), kTolerance) << "step " << f.timestep;
  }
}

TEST_P(LammpsReference, ImageFlagsMustNotBeApplied) {
  // start.data carries image flags (23 atoms with iy != 0). Unwrapping them before the run
  // (x += ix Lx + iy xy, y += iy Ly) makes the engine's Lees–Edwards wrap shift their vx by
  // -iy rate Ly, a state LAMMPS never had: read_lammps_data keeps them as bookkeeping only.
  std::size_t with_iy = 0;
  for (std::size_t a = 0; a < data_.particles.size(); ++a) with_iy += data_.image_y[a] != 0;
  EXPECT_EQ(with_iy, 23u);
  LammpsData unwrapped = data_;
  Particles& p = unwrapped.particles;
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.x[a] += unwrapped.image_x[a] * unwrapped.lx + unwrapped.image_y[a] * unwrapped.tilt;
    p.y[a] += unwrapped.image_y[a] * unwrapped.ly;
  }
  const EngineSettings s = paper_settings(GetParam());
  const LeesEdwardsBox box(data_.lx, data_.ly, 1e-4, kDt, data_.tilt, data_.timestep);
  Simulation sim(p, box, s, data_.timestep);
  sim.setup();
  const FrameDeviation d = compare(sim, frames_[0], previous_offset(sim, frames_[0]));
  report(d, 0);
  // vx of an atom with iy = 1 is off by the boundary velocity 3.8e-3 (column RMS ~2e-3).
  EXPECT_GT(d.max_relative.at("vx"), 0.5);
}

TEST_P(LammpsReference, StepZeroForcesMatchWithoutHistoryUpdate) {
  Simulation sim = make_simulation();
  sim.setup();
  const FrameDeviation d = compare(sim, frames_[0], sim.box().offset(-1));
  report(d, 0);
  EXPECT_EQ(d.unfolded, 0u);
  EXPECT_LE(worst(d), 1e-12);  // one force evaluation: round-off only
}

INSTANTIATE_TEST_SUITE_P(Kernel, LammpsReference,
                         ::testing::Values(KernelIsa::reference, KernelIsa::automatic),
                         [](const ::testing::TestParamInfo<KernelIsa>& info) {
                           return std::string(isa_name(info.param));
                         });

}  // namespace
}  // namespace dstmd
