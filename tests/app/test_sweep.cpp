// Rate sweeps (include/dstmd/app/sweep.hpp, sweep_spec.hpp, ensemble.hpp): the rates of a
// [sweep], the members of an [ensemble], the profile errors of both, strain spacings, and
// the sweep itself: bitwise the library loop of set_shear_rate + run, the offset continuous
// across stages, a stop and a resume bitwise an uninterrupted sweep, a directory holding
// something else never written to. (Kill -9 cycles: tests/cli/sweep_kill_resume.sh.)
#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstring>
#include <map>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <dstmd/app/ensemble.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/run_driver.hpp>
#include <dstmd/app/sweep.hpp>
#include <dstmd/app/sweep_manifest.hpp>
#include <dstmd/app/sweep_status.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/io/checkpoint.hpp>

#include "app/directory_lock.hpp"
#include "app/run_start.hpp"
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;
using test::read_file;

// ---------------------------------------------------------------------------------------
// Rates, members, spacings

TEST(SweepRates, LogSpacedIncludesBothEndsEquallySpacedInLogRate) {
  const std::vector<double> down = log_spaced_rates(1e-4, 1e-6, 4);
  ASSERT_EQ(down.size(), 9u);
  EXPECT_EQ(down.front(), 1e-4);
  EXPECT_EQ(down.back(), 1e-6);
  for (std::size_t k = 1; k < down.size(); ++k)
    EXPECT_NEAR(std::log10(down[k - 1] / down[k]), 0.25, 1e-13) << k;
  const std::vector<double> up = log_spaced_rates(1e-6, 1e-5, 20);
  ASSERT_EQ(up.size(), 21u);
  EXPECT_NEAR(up[7], std::pow(10.0, -6 + 7.0 / 20), 1e-20);  // 10^-5.65
  EXPECT_EQ(log_spaced_rates(1e-5, 1e-5, 3), std::vector<double>{1e-5});
}

TEST(SweepRates, AFractionalNumberOfStepsIsRefusedWithTheNearestEnds) {
  try {
    log_spaced_rates(1e-4, 3e-6, 4);  // 6.09 quarter decades
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("3.16228e-06"), std::string::npos) << what;  // 6 quarter decades
    EXPECT_NE(what.find("1.77828e-06"), std::string::npos) << what;  // 7
  }
}

TEST(Ensemble, ProductVariesTheLastAxisFastestAndListPairsTheAxes) {
  EnsembleSpec e;
  e.axes = {{"system.phi", {"0.8", "0.81"}}, {"system.seed", {"1", "2", "3"}}};
  ASSERT_EQ(e.members(), 6u);
  EXPECT_EQ(e.member(0), (std::vector<std::pair<std::string, std::string>>{
                             {"system.phi", "0.8"}, {"system.seed", "1"}}));
  EXPECT_EQ(e.member(4), (std::vector<std::pair<std::string, std::string>>{
                             {"system.phi", "0.81"}, {"system.seed", "2"}}));
  e.product = false;
  e.axes[1].values.pop_back();
  ASSERT_EQ(e.members(), 2u);
  EXPECT_EQ(e.member(1), (std::vector<std::pair<std::string, std::string>>{
                             {"system.phi", "0.81"}, {"system.seed", "2"}}));
}

TEST(StrainSpacing, StepsAreTheRoundedTrueStrainOverRateTimesDt) {
  StrainSpacing s;
  s.strain = 0.01;
  EXPECT_EQ(s.steps(1e-3, 0.05, 30, 1.0), 200);
  EXPECT_EQ(s.steps(3e-3, 0.05, 30, 1.0), 67);   // 66.67 rounds up
  EXPECT_EQ(s.steps(1e-1, 0.05, 30, 1.0), 2);
  EXPECT_EQ(s.steps(10.0, 0.05, 30, 1.0), 1);    // never 0
  EXPECT_EQ(s.steps(0.0, 0.05, 30, 1.0), 0);     // no shear: the caller refuses
  StrainSpacing g;
  g.gamma = 1;  // the paper's delta_gamma = 1: a boundary displacement of d_small
  EXPECT_EQ(g.steps(1e-5, 0.05, 128.0, 1.0), 15625);  // 1 / (1e-5 * 128 * 0.05)
}

// ---------------------------------------------------------------------------------------
// Sweep profiles

const std::string kSweep =
    "[system]\nn = 64\nphi = 0.8\n[sweep]\nrates = [1e-3, 5e-4]\nstrain = 0.02\n"
    "[output.observables]\nevery = 10\n";

TEST(SweepProfile, DefaultsAndRates) {
  const RunProfile p = parse_profile(kSweep, "/runs/paper.toml", "/runs");
  ASSERT_TRUE(p.sweep);
  EXPECT_EQ(p.sweep->rates, (std::vector<double>{1e-3, 5e-4}));
  EXPECT_EQ(p.sweep->strain, 0.02);
  EXPECT_EQ(p.sweep->directory, "/runs/paper");  // the profile's name without .toml
  EXPECT_EQ(p.sweep->checkpoint_minutes, 10.0);
  EXPECT_EQ(p.observables->file, "observables.csv");  // a name inside each stage
  const RunProfile q = parse_profile(
      "[system]\nn = 64\n[sweep]\nfrom = 1e-4\nto = 1e-6\nper_decade = 4\ndirectory = \"s\"\n",
      "/runs/q.toml", "/runs");
  EXPECT_EQ(q.sweep->rates.size(), 9u);
  EXPECT_EQ(q.sweep->directory, "/runs/s");
  EXPECT_EQ(q.sweep->strain, 20.0);  // the paper's true strain per stage
}

TEST(SweepProfile, StageProfilesAreRunsWithTheStagesRateStepsAndFiles) {
  const RunProfile p = parse_profile(kSweep + "[output.dump]\nevery_gamma = 1\n[output.data]\n",
                                     "/runs/paper.toml", "/runs");
  const std::vector<StagePlan> plan = plan_stages(p, 100);
  ASSERT_EQ(plan.size(), 2u);
  EXPECT_EQ(plan[0].first, 100);
  EXPECT_EQ(plan[0].last, 100 + 400);  // 0.02 / (1e-3 * 0.05)
  EXPECT_EQ(plan[1].first, 500);
  EXPECT_EQ(plan[1].last, 500 + 800);
  EXPECT_EQ(plan[1].directory, "/runs/paper/stage-02");
  const RunProfile s = stage_profile(p, plan[1], 10.0, 1.0);
  EXPECT_FALSE(s.sweep);
  EXPECT_EQ(s.rate, 5e-4);
  EXPECT_EQ(s.steps, 800);
  EXPECT_EQ(s.observables->file, "/runs/paper/stage-02/observables.csv");
  EXPECT_EQ(s.observables->every, 10);
  EXPECT_EQ(s.dump->every, 4000);  // gamma 1 = strain 1 / 10 at 5e-4 * 0.05 per step
  EXPECT_EQ(*s.final_data, "/runs/paper/stage-02/final.data");
  // Stored in checkpoints: paths relative to the profile, not where the sweep ran.
  EXPECT_NE(s.text.find("\"paper/stage-02/observables.csv\""), std::string::npos) << s.text;
}

TEST(SweepProfile, ErrorsNameTheKey) {
  struct Case {
    std::string text, key, words;
  };
  const std::string sys = "[system]\nn = 64\n";
  const std::vector<Case> cases = {
      {sys + "[shear]\nrate = 1e-4\n[sweep]\nrates = [1e-4]\n", "shear.rate", "set by [sweep]"},
      {sys + "[run]\nsteps = 10\n[sweep]\nrates = [1e-4]\n", "run.steps", "sweep.strain"},
      {sys + "[sweep]\nrates = [1e-4]\n[output.checkpoint]\nevery = 5\n", "output.checkpoint",
       "its own checkpoints"},
      {sys + "[sweep]\nrates = [1e-4]\n[output.dump]\nfile = \"a/b.dump\"\nevery = 5\n",
       "output.dump.file", "bare file name"},
      {sys + "[sweep]\nrates = [1e-4]\nfrom = 1e-3\n", "sweep.from", "either rates"},
      {sys + "[sweep]\nfrom = 1e-3\nper_decade = 2\n", "sweep.to", "missing key"},
      {sys + "[sweep]\nfrom = 1e-3\nto = 3e-5\nper_decade = 2\n", "sweep.to", "not a whole"},
      {sys + "[sweep]\nrates = [1e-4, 0]\n", "sweep.rates", "rates > 0"},
      {sys + "[sweep]\nrates = []\n", "sweep.rates", "non-empty"},
      {sys + "[sweep]\nrates = [1e-4]\nstrain = -1\n", "sweep.strain", "> 0"},
      {sys + "[sweep]\nrates = [1e-4]\n[output.observables]\nevery = 5\nevery_strain = 0.1\n",
       "output.observables.every_strain", "not both"},
      {sys + "[sweep]\nrates = [1e-4]\n[output.observables]\n", "output.observables.every",
       "every_strain"},
      {sys + "[ensemble]\n\"system.seed\" = [1, 2]\n", "ensemble", "add a [sweep]"},
      {sys + "[sweep]\nrates = [1e-4]\n[ensemble]\n\"system.sed\" = [1, 2]\n",
       "ensemble.system.sed", "not one"},
      {sys + "[sweep]\nrates = [1e-4]\n[ensemble]\n\"system.seed\" = 3\n", "ensemble.system.seed",
       "array"},
      {sys + "[sweep]\nrates = [1e-4]\n[ensemble]\ncombine = \"list\"\n\"system.seed\" = [1, 2]\n"
             "\"system.phi\" = [0.8]\n",
       "ensemble.system.seed", "one value per member"},
      {sys + "[sweep]\nrates = [1e-4]\n[ensemble]\n\"sweep.directory\" = [\"a\", \"b\"]\n",
       "ensemble.sweep.directory", "own directory"},
      {sys + "[sweep]\nrates = [1e-4]\n[ensemble]\n\"system.phi\" = [0.8, 0.95]\n",
       "ensemble.system.phi", "member 1 (system.phi = 0.95)"},
  };
  for (const Case& c : cases) {
    try {
      parse_profile(c.text, "p.toml", "/runs");
      ADD_FAILURE() << "no error for\n" << c.text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.key(), c.key) << c.text << "\n" << e.what();
      EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << c.text << "\n"
                                                                        << e.what();
    }
  }
}

TEST(SweepProfile, EnsembleMembersAreSweepsInTheirOwnDirectories) {
  const RunProfile p = parse_profile(
      kSweep + "[ensemble]\nsystem.seed = [4, 5]\n\"system.phi\" = [0.79, 0.8]\n", "/runs/e.toml",
      "/runs");
  const std::vector<RunProfile> m = ensemble_members(p);
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[1].packing->phi, 0.79);
  EXPECT_EQ(m[1].packing->seed, 5u);
  EXPECT_EQ(m[2].packing->phi, 0.8);
  EXPECT_EQ(m[2].packing->seed, 4u);
  EXPECT_EQ(m[3].sweep->directory, "/runs/e/member-0003");
  EXPECT_EQ(m[3].member_label, "system.phi = 0.8, system.seed = 5");
  EXPECT_FALSE(m[0].ensemble);
  // The canonical text of the ensemble holds its axes; a member's does not.
  EXPECT_NE(p.text.find("\"system.seed\" = [4, 5]"), std::string::npos) << p.text;
  EXPECT_EQ(m[0].text.find("[ensemble]"), std::string::npos);
}

TEST(SweepProfile, SpacingInStrainForARunAndRefusedWithoutShear) {
  RunProfile p = parse_profile(
      "[system]\nn = 64\n[shear]\nrate = 1e-3\n[run]\nsteps = 10\n[output.observables]\n"
      "file = \"o.csv\"\nevery_strain = 0.01\n",
      "p.toml", "/runs");
  resolve_spacing(p, p.rate, 20.0, 1.0);
  EXPECT_EQ(p.observables->every, 200);
  RunProfile still = p;
  try {
    resolve_spacing(still, 0.0, 20.0, 1.0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "output.observables.every_strain");
  }
}

// ---------------------------------------------------------------------------------------
// Sweeps

/// A small sweep profile in `dir` (N = 256, three stages), written as dir/sweep.toml.
RunProfile small_sweep(const std::string& dir, const std::string& extra = "") {
  const std::string text =
      "[system]\nn = 256\nphi = 0.8\nseed = 2\n[sweep]\nrates = [1e-3, 4e-4, 1.6e-4]\n"
      "strain = 0.03\n[output.observables]\nevery = 50\n[output.dump]\nevery_strain = 0.01\n"
      "[output.data]\n" +
      extra;
  std::ofstream(dir + "/sweep.toml") << text;
  return load_profile(dir + "/sweep.toml");
}

/// The numbers of a CSV column by header name.
std::vector<double> csv_column(const std::string& path, const std::string& name) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream h(line);
  for (std::string c; std::getline(h, c, ',');) header.push_back(c);
  const auto col = std::find(header.begin(), header.end(), name) - header.begin();
  std::vector<double> values;
  while (std::getline(in, line)) {
    std::stringstream r(line);
    std::string c;
    for (long k = 0; k <= col; ++k) std::getline(r, c, ',');
    values.push_back(std::stod(c));
  }
  return values;
}

void expect_same_arrays(const Particles& a, const Particles& b) {
  ASSERT_EQ(a.size(), b.size());
  const auto same = [&](const aligned_vector<double>& x, const aligned_vector<double>& y,
                        const char* what) {
    EXPECT_EQ(std::memcmp(x.data(), y.data(), a.size() * sizeof(double)), 0) << what;
  };
  same(a.x, b.x, "x");
  same(a.y, b.y, "y");
  same(a.vx, b.vx, "vx");
  same(a.vy, b.vy, "vy");
  same(a.omega, b.omega, "omega");
  same(a.fx, b.fx, "fx");
  same(a.fy, b.fy, "fy");
  same(a.torque, b.torque, "torque");
}

TEST(Sweep, ThreeStagesAreBitwiseTheLibraryLoopOfSetShearRateAndRun) {
  const std::string dir = test::make_temp_dir("sweep_library");
  const RunProfile p = small_sweep(dir);
  const SweepReport r = run_sweep(p, SweepOptions{});
  ASSERT_TRUE(r.finished);
  EXPECT_EQ(r.stages_done, 3u);

  // The library: the same initial state, then set_shear_rate + run per stage.
  RunProfile first = p;
  first.rate = p.sweep->rates[0];
  StartingPoint start = fresh_start(first, nullptr);
  Simulation& sim = *start.sim;
  const std::vector<StagePlan> plan = plan_stages(p, 0);
  for (std::size_t k = 0; k < plan.size(); ++k) {
    if (k > 0) sim.set_shear_rate(plan[k].rate);
    sim.run(plan[k].steps());
  }
  const CheckpointContent end = read_checkpoint(p.sweep->directory + "/stage-03/final.ckpt");
  EXPECT_EQ(end.snapshot.step, sim.step_count());
  EXPECT_EQ(end.snapshot.crossings, sim.boundary_crossings());
  expect_same_arrays(end.snapshot.particles, sim.particles());
  EXPECT_EQ(end.box.shear_rate(), 1.6e-4);
  EXPECT_EQ(end.box.origin_step(), plan[2].first);
}

TEST(Sweep, TheOffsetIsContinuousAcrossStagesAndAFunctionOfTheStepCount) {
  const std::string dir = test::make_temp_dir("sweep_offset");
  const RunProfile p = small_sweep(dir);
  run_sweep(p, SweepOptions{});
  const std::vector<StagePlan> plan = plan_stages(p, 0);
  const CheckpointContent c = read_checkpoint(p.sweep->directory + "/stage-01/final.ckpt");
  const double lx = c.box.lx(), ly = c.box.ly();
  double previous_last = std::nan("");
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const std::string csv = p.sweep->directory + "/stage-0" + std::to_string(k + 1) +
                            "/observables.csv";
    const std::vector<double> step = csv_column(csv, "step"), offset = csv_column(csv, "offset");
    ASSERT_FALSE(step.empty());
    EXPECT_EQ(step.front(), static_cast<double>(plan[k].first));  // records from the start
    EXPECT_EQ(step.back(), static_cast<double>(plan[k].last));
    if (k > 0) {
      EXPECT_EQ(offset.front(), previous_last) << "stage " << k + 1;
    }
    for (std::size_t i = 0; i < step.size(); ++i) {
      // offset(n) = offset(first) + rate Ly dt (n - first) mod Lx
      double expect = offset.front() + plan[k].rate * ly * p.dt * (step[i] - step.front());
      expect = std::fmod(expect, lx);
      EXPECT_NEAR(std::remainder(offset[i] - expect, lx), 0.0, 1e-12) << k << " " << i;
    }
    previous_last = offset.back();
  }
}

/// Every file below `dir` but the manifest and the lock (they say how the run went), by
/// relative path.
std::map<std::string, std::string> sweep_files(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "sweep.json" &&
        e.path().filename() != "lock")
      files[fs::relative(e.path(), dir).string()] = read_file(e.path().string());
  return files;
}

TEST(Sweep, AStopAndAResumeGiveTheUninterruptedSweepBitwise) {
  const std::string a = test::make_temp_dir("sweep_whole"), b = test::make_temp_dir("sweep_stop");
  run_sweep(small_sweep(a), SweepOptions{});
  const RunProfile p = small_sweep(b, "");
  // Stop inside stage 2: the request is seen between pieces.
  SweepOptions stop;
  int polls = 0;
  stop.stop_requested = [&] { return ++polls > 3 && fs::exists(p.sweep->directory + "/stage-02"); };
  const SweepReport r = run_sweep(p, stop);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(r.finished);
  EXPECT_EQ(r.stages_done, 1u);
  const SweepManifest m = read_manifest(p.sweep->directory + "/sweep.json");
  EXPECT_EQ(m.status, "stopped");
  EXPECT_EQ(m.stages[1].status, "stopped");
  EXPECT_TRUE(fs::exists(p.sweep->directory + "/stage-02/checkpoint.ckpt"));
  std::ostringstream status;
  EXPECT_EQ(print_status(p.sweep->directory, status), 3);
  EXPECT_NE(status.str().find("stopped"), std::string::npos) << status.str();

  // Without --resume the directory is refused; with it the sweep ends as if never stopped.
  EXPECT_THROW(run_sweep(p, SweepOptions{}), InputError);
  SweepOptions resume;
  resume.resume = true;
  const SweepReport done = run_sweep(p, resume);
  EXPECT_TRUE(done.finished);
  EXPECT_FALSE(fs::exists(p.sweep->directory + "/stage-02/checkpoint.ckpt"));  // removed
  const auto whole = sweep_files(a + "/sweep"), resumed = sweep_files(b + "/sweep");
  ASSERT_EQ(whole.size(), resumed.size());
  for (const auto& [name, bytes] : whole) {
    ASSERT_TRUE(resumed.count(name)) << name;
    EXPECT_TRUE(resumed.at(name) == bytes) << name << " differs";
  }
  std::ostringstream finished;
  EXPECT_EQ(print_status(p.sweep->directory, finished), 0);
  EXPECT_NE(finished.str().find("3 of 3 stages done"), std::string::npos) << finished.str();
  // A finished sweep resumed again runs nothing.
  EXPECT_TRUE(run_sweep(p, resume).finished);
  EXPECT_TRUE(sweep_files(b + "/sweep") == resumed);
}

TEST(Sweep, ADirectoryHoldingSomethingElseIsNeverWrittenTo) {
  const std::string dir = test::make_temp_dir("sweep_claim");
  run_sweep(small_sweep(dir), SweepOptions{});
  const auto before = sweep_files(dir + "/sweep");
  // Another sweep (another seed) with the same directory.
  std::ofstream(dir + "/other.toml")
      << "[system]\nn = 256\nphi = 0.8\nseed = 3\n[sweep]\nrates = [1e-3, 4e-4, 1.6e-4]\n"
         "strain = 0.03\ndirectory = \"sweep\"\n[output.observables]\nevery = 50\n";
  const RunProfile other = load_profile(dir + "/other.toml");
  SweepOptions resume;
  resume.resume = true;
  try {
    run_sweep(other, resume);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "sweep.directory");
    EXPECT_NE(std::string(e.what()).find("holds a different sweep"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("system.seed"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(sweep_files(dir + "/sweep") == before);
  // A directory with files that are no sweep's.
  fs::create_directories(dir + "/busy");
  std::ofstream(dir + "/busy/notes.txt") << "mine\n";
  const RunProfile busy = load_profile(dir + "/sweep.toml", {"sweep.directory=busy"});
  EXPECT_THROW(run_sweep(busy, SweepOptions{}), InputError);
  EXPECT_EQ(read_file(dir + "/busy/notes.txt"), "mine\n");
}

TEST(Sweep, ASecondProcessOnTheSameSweepIsRefused) {
  const std::string dir = test::make_temp_dir("sweep_lock");
  const RunProfile p = small_sweep(dir);
  fs::create_directories(p.sweep->directory);
  std::string holder;
  // Another open file description of the lock: as another process holding it.
  std::optional<DirectoryLock> other = DirectoryLock::acquire(p.sweep->directory, holder);
  ASSERT_TRUE(other);
  try {
    run_sweep(p, SweepOptions{});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another dstmd process (pid "),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(p.sweep->directory + "/profile.toml"));
  other.reset();  // released: the sweep runs
  EXPECT_TRUE(run_sweep(p, SweepOptions{}).finished);
}

TEST(Sweep, EnsembleMembersRunOneAfterAnotherOrOneByIndex) {
  const std::string dir = test::make_temp_dir("sweep_ensemble");
  std::ofstream(dir + "/e.toml")
      << "[system]\nn = 128\nphi = 0.8\n[sweep]\nrates = [1e-3, 5e-4]\nstrain = 0.01\n"
         "[output.observables]\nevery = 50\n[ensemble]\n\"system.seed\" = [1, 2, 3]\n";
  const RunProfile p = load_profile(dir + "/e.toml");
  EnsembleOptions one;
  one.member = 1;
  EXPECT_EQ(run_ensemble(p, one).finished, 1u);
  EXPECT_TRUE(fs::exists(dir + "/e/member-0001/sweep.json"));
  EXPECT_FALSE(fs::exists(dir + "/e/member-0000"));
  std::ostringstream partial;
  EXPECT_EQ(print_status(dir + "/e", partial), 3);
  EXPECT_NE(partial.str().find("1 of 3 members done"), std::string::npos) << partial.str();
  // Rank 0 of 2 takes members 0 and 2.
  EnsembleOptions rank0;
  rank0.share.size = 2;
  const EnsembleReport r = run_ensemble(p, rank0);
  EXPECT_EQ(r.run, (std::vector<std::size_t>{0, 2}));
  std::ostringstream all;
  EXPECT_EQ(print_status(dir + "/e", all), 0);
  // Members differ in their seed only: their states differ.
  const CheckpointContent a = read_checkpoint(dir + "/e/member-0000/stage-02/final.ckpt");
  const CheckpointContent b = read_checkpoint(dir + "/e/member-0002/stage-02/final.ckpt");
  EXPECT_NE(a.snapshot.particles.x[0], b.snapshot.particles.x[0]);
  EnsembleOptions beyond;
  beyond.member = 3;
  EXPECT_THROW(run_ensemble(p, beyond), InputError);
}

TEST(Sweep, RunRefusesASweepProfile) {
  const std::string dir = test::make_temp_dir("sweep_run");
  EXPECT_THROW(run_profile(small_sweep(dir), RunOptions{}), InputError);
}

}  // namespace
}  // namespace dstmd
