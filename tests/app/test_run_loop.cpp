// The run loop of output sinks (app/run_loop.hpp, app/sinks.hpp): due steps, the strip
// and per-particle files against the observables row of the same step (the identities of
// SPEC.md sections 5 and 6), sinks that change no other file, and resume byte identity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <dstmd/app/output_sink.hpp>
#include <dstmd/app/profile.hpp>
#include <dstmd/app/run_driver.hpp>
#include <dstmd/app/run_loop.hpp>
#include <dstmd/app/sinks.hpp>
#include <dstmd/core/input_error.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

using test::read_file;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

/// A CSV file (comment lines '#' skipped) as rows of named values.
struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::size_t col(const std::string& name) const {
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (columns[k] == name) return k;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
};
Csv read_csv(const std::string& path) {
  std::ifstream in(path);
  Csv csv;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (csv.columns.empty()) {
      csv.columns = split(line, ',');
      continue;
    }
    std::vector<double> row;
    for (const auto& v : split(line, ',')) row.push_back(std::stod(v));
    csv.rows.push_back(row);
  }
  return csv;
}

/// A per-particle snapshot frame: its step, box and rows.
struct Frame {
  std::int64_t step = 0;
  double lx = 0, ly = 0;
  std::vector<std::vector<double>> rows;
};
std::vector<Frame> read_particle_frames(const std::string& path) {
  std::ifstream in(path);
  std::vector<Frame> frames;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("# ITEM: TIMESTEP ", 0) == 0) {
      const std::vector<std::string> w = split(line, ' ');
      Frame f;
      f.step = std::stoll(w[3]);
      for (std::size_t k = 0; k + 2 < w.size(); ++k)
        if (w[k] == "box") {
          f.lx = std::stod(w[k + 1]);
          f.ly = std::stod(w[k + 2]);
        }
      frames.push_back(f);
    } else if (!line.empty() && line[0] != '#') {
      std::vector<double> row;
      for (const auto& v : split(line, ' ')) row.push_back(std::stod(v));
      frames.back().rows.push_back(row);
    }
  }
  return frames;
}

const std::string kScene = R"([system]
n = 400
phi = 0.8
seed = 3
[shear]
rate = 1e-3
[run]
steps = 300
[output.observables]
file = "obs.csv"
every = 25
[output.dump]
file = "traj.dump"
every = 100
[output.checkpoint]
file = "ckpt.bin"
every = 100
[output.data]
file = "final.data"
)";
const std::string kNewSinks = R"([output.strips]
file = "strips.csv"
every = 50
width = "4R"
[output.particles]
file = "particles.txt"
every = 75
)";

RunReport run_in(const std::string& dir, const std::string& text,
                 const std::vector<std::string>& sets = {}, bool resume = false) {
  const RunProfile p = parse_profile(text, dir + "/p.toml", dir, sets);
  RunOptions o;
  o.resume = resume;
  return run_profile(p, o);
}

TEST(OutputSchedule, DueAtMultiplesFromTheFirstStepOn) {
  const OutputSchedule dump{100, true, false};
  EXPECT_TRUE(dump.due(0, 0, 300));
  EXPECT_TRUE(dump.due(200, 0, 300));
  EXPECT_FALSE(dump.due(250, 0, 300));
  EXPECT_FALSE(dump.due(400, 0, 300));  // after the stage
  EXPECT_FALSE(dump.due(50, 50, 300));  // n0 itself only as a multiple
  EXPECT_TRUE(dump.due(100, 100, 300));
  EXPECT_EQ(dump.next(0, 300), 100);
  EXPECT_EQ(dump.next(250, 300), 300);
  EXPECT_EQ(dump.next(300, 300), std::nullopt);
  EXPECT_EQ(dump.next(-150, 300), -100);  // a data file's timestep may be negative
  EXPECT_EQ(dump.last_due(0, 250), 200);
  EXPECT_EQ(dump.last_due(0, 0), 0);
  EXPECT_EQ(dump.last_due(30, 90), std::nullopt);

  const OutputSchedule checkpoint{100, false, true};
  EXPECT_FALSE(checkpoint.due(0, 0, 250));  // not at the first step
  EXPECT_TRUE(checkpoint.due(100, 0, 250));
  EXPECT_TRUE(checkpoint.due(250, 0, 250));  // and at the last
  EXPECT_EQ(checkpoint.next(200, 250), 250);
  EXPECT_EQ(checkpoint.last_due(0, 0), std::nullopt);

  const OutputSchedule data{0, false, true};
  EXPECT_FALSE(data.due(100, 0, 250));
  EXPECT_TRUE(data.due(250, 0, 250));
  EXPECT_EQ(data.next(0, 250), 250);
}

class RunLoopFiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = test::make_temp_dir("run-loop");
    run_in(dir_, kScene + kNewSinks);
    plain_ = test::make_temp_dir("run-loop-plain");
    run_in(plain_, kScene);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    fs::remove_all(plain_);
  }
  static std::string dir_, plain_;
};
std::string RunLoopFiles::dir_, RunLoopFiles::plain_;

TEST_F(RunLoopFiles, StripsAddUpToTheGlobalContactStress) {
  const Csv obs = read_csv(dir_ + "/obs.csv");
  const Csv strips = read_csv(dir_ + "/strips.csv");
  std::map<long long, std::size_t> obs_row;
  for (std::size_t r = 0; r < obs.rows.size(); ++r) obs_row[std::llround(obs.rows[r][0])] = r;
  // sum_k A_k sigma^k = A sigma with A = n A_k: the strip mean is the global tensor.
  std::map<long long, std::vector<std::size_t>> by_step;
  for (std::size_t r = 0; r < strips.rows.size(); ++r)
    by_step[std::llround(strips.rows[r][0])].push_back(r);
  EXPECT_EQ(by_step.size(), 7u);  // steps 0, 50, ..., 300
  for (const auto& [step, rows] : by_step) {
    ASSERT_TRUE(obs_row.count(step)) << step;
    const std::vector<double>& g = obs.rows[obs_row[step]];
    for (const std::string part : {"sigma_n_", "sigma_t_"})
      for (const std::string c : {"xx", "xy", "yx", "yy"}) {
        double mean = 0;
        for (const std::size_t r : rows) mean += strips.rows[r][strips.col(part + c)];
        mean /= static_cast<double>(rows.size());
        const double global = g[obs.col(part + c)];
        const double scale =
            std::fabs(g[obs.col("sigma_n_xx")]) + std::fabs(g[obs.col("sigma_n_yy")]);
        EXPECT_NEAR(mean, global, 1e-12 * scale) << "step " << step << " " << part << c;
      }
  }
  // "4R": the header names the actual width and the strip count.
  const std::string text = read_file(dir_ + "/strips.csv");
  EXPECT_NE(text.find("(asked for 2.7999999999999998 = 4R, R = 0.69999999999999996"),
            std::string::npos);
  const double w = strips.rows[0][strips.col("width")];
  EXPECT_NE(text.find("strips of width w = Ly / " + std::to_string(by_step.begin()->second.size())),
            std::string::npos);
  EXPECT_NEAR(w, 2.8, 0.5);
}

TEST_F(RunLoopFiles, ParticleStressesAddUpToTheGlobalShearStress) {
  const Csv obs = read_csv(dir_ + "/obs.csv");
  std::map<long long, std::size_t> obs_row;
  for (std::size_t r = 0; r < obs.rows.size(); ++r) obs_row[std::llround(obs.rows[r][0])] = r;
  const std::vector<Frame> frames = read_particle_frames(dir_ + "/particles.txt");
  ASSERT_EQ(frames.size(), 5u);  // steps 0, 75, 150, 225, 300
  for (const Frame& f : frames) {
    ASSERT_EQ(f.rows.size(), 400u);
    ASSERT_TRUE(obs_row.count(f.step)) << f.step;
    // sum_i a_i s_i = A (sigma_xy,n + sigma_xy,t), a_i = pi R_i^2 (SPEC.md section 6).
    double sum = 0, scale = 0;
    for (std::size_t a = 0; a < f.rows.size(); ++a) {
      const std::vector<double>& row = f.rows[a];
      EXPECT_EQ(row[0], static_cast<double>(a + 1));  // id order
      sum += M_PI * row[2] * row[2] * row[9];
      scale += std::fabs(M_PI * row[2] * row[2] * row[9]);
    }
    const std::vector<double>& g = obs.rows[obs_row[f.step]];
    const double expected = f.lx * f.ly * (g[obs.col("sigma_n_xy")] + g[obs.col("sigma_t_xy")]);
    EXPECT_NEAR(sum, expected, 1e-12 * scale) << "step " << f.step;
  }
}

TEST_F(RunLoopFiles, StripAndParticleSinksChangeNoTrajectory) {
  // Hooks change no force: the dump and the final state are the bytes of a run without
  // them. (The checkpoints differ: each stores its profile.)
  for (const std::string f : {"traj.dump", "final.data"})
    EXPECT_EQ(read_file(dir_ + "/" + f), read_file(plain_ + "/" + f)) << f;
  // At the steps that also sample strips or particles the observables come from every
  // contact's sample instead of the kernel's own sums (sampler.hpp): the same values up to
  // rounding, elsewhere the same bytes.
  const Csv with = read_csv(dir_ + "/obs.csv"), without = read_csv(plain_ + "/obs.csv");
  ASSERT_EQ(with.columns, without.columns);
  ASSERT_EQ(with.rows.size(), without.rows.size());
  for (std::size_t c = 0; c < with.columns.size(); ++c) {
    // A stress component's rounding is that of the stress (pressure_t is zero to it).
    const bool stress = with.columns[c].rfind("sigma", 0) == 0 ||
                        with.columns[c].rfind("pressure", 0) == 0;
    double scale = 0;
    for (const auto& row : without.rows) {
      scale = std::max(scale, std::fabs(row[c]));
      if (stress) scale = std::max(scale, std::fabs(row[without.col("pressure")]));
    }
    for (std::size_t r = 0; r < with.rows.size(); ++r) {
      EXPECT_NEAR(with.rows[r][c], without.rows[r][c], 1e-12 * scale)
          << with.columns[c] << " at step " << without.rows[r][0];
    }
  }
  // The steps sampled by observables alone (25, 75, 125, ...) are the in-kernel bytes.
  const std::string plain_text = read_file(plain_ + "/obs.csv");
  const std::string text = read_file(dir_ + "/obs.csv");
  const auto row_of = [](const std::string& t, const std::string& step) {
    const std::size_t at = t.find("\n" + step + ",");
    return t.substr(at, t.find('\n', at + 1) - at);
  };
  EXPECT_EQ(row_of(text, "25"), row_of(plain_text, "25"));
  EXPECT_EQ(row_of(text, "125"), row_of(plain_text, "125"));
}

TEST_F(RunLoopFiles, ParticleFramesAgreeWithTheDumpFrames) {
  // Step 0 and 300 are in both: the same positions (the same state after the replayed step).
  const std::vector<Frame> frames = read_particle_frames(dir_ + "/particles.txt");
  const std::string dump = read_file(dir_ + "/traj.dump");
  std::ostringstream row;
  const std::vector<double>& last = frames.back().rows[0];
  row.precision(17);
  row << last[3] << " " << last[4];
  EXPECT_NE(dump.find(row.str()), std::string::npos) << row.str();
}

TEST(RunLoopResume, EveryFileContinuesByteForByte) {
  const std::string full = test::make_temp_dir("run-loop-full");
  run_in(full, kScene + kNewSinks);

  const std::string split_dir = test::make_temp_dir("run-loop-split");
  run_in(split_dir, kScene + kNewSinks, {"run.steps=150"});
  run_in(split_dir, kScene + kNewSinks, {}, true);
  for (const std::string f :
       {"obs.csv", "traj.dump", "ckpt.bin", "final.data", "strips.csv", "particles.txt"})
    EXPECT_EQ(read_file(split_dir + "/" + f), read_file(full + "/" + f)) << f;

  // Interrupted: the checkpoint of step 150 with files that reached step 250, the last
  // strip record and particle frame cut short.
  const std::string crash = test::make_temp_dir("run-loop-crash");
  run_in(crash, kScene + kNewSinks, {"run.steps=150"});
  fs::copy_file(crash + "/ckpt.bin", crash + "/ckpt-150.bin");
  run_in(crash, kScene + kNewSinks, {"run.steps=250"}, true);
  fs::copy_file(crash + "/ckpt-150.bin", crash + "/ckpt.bin", fs::copy_options::overwrite_existing);
  { std::ofstream(crash + "/strips.csv", std::ios::app) << "300,15,0.75,"; }
  {
    std::ofstream(crash + "/particles.txt", std::ios::app) << "# ITEM: TIMESTEP 300 time\n1 1 0.5";
  }
  run_in(crash, kScene + kNewSinks, {}, true);
  for (const std::string f : {"obs.csv", "traj.dump", "strips.csv", "particles.txt"})
    EXPECT_EQ(read_file(crash + "/" + f), read_file(full + "/" + f)) << f;

  // A strips file that lost its record of step 150 does not belong to the checkpoint.
  const std::string text = read_file(full + "/strips.csv");
  const std::size_t cut = text.find("\n150,");
  ASSERT_NE(cut, std::string::npos);
  std::ofstream(crash + "/strips.csv", std::ios::binary) << text.substr(0, cut + 1);
  fs::copy_file(crash + "/ckpt-150.bin", crash + "/ckpt.bin", fs::copy_options::overwrite_existing);
  const std::string before = read_file(crash + "/particles.txt");
  try {
    run_in(crash, kScene + kNewSinks, {}, true);
    ADD_FAILURE() << "resumed from a strips file that does not belong to the checkpoint";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "output.strips.file");
    EXPECT_NE(std::string(e.what()).find("step 100"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(crash + "/particles.txt"), before);  // nothing touched
  for (const auto& d : {full, split_dir, crash}) fs::remove_all(d);
}

TEST(RunLoopLibrary, AStageOfSinksOnASimulation) {
  // A library user's stage: no profile, the sinks made directly, one Simulation.
  const RunProfile p = parse_profile(kScene, "p.toml", ".");
  test::Scene scene = test::relaxed_scene(12, 12, 1.15, 0.0, 0.0, 5, 500);
  EngineSettings settings;
  Simulation sim(std::move(scene.particles), LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05),
                 settings);
  const std::string dir = test::make_temp_dir("run-loop-library");
  std::vector<std::unique_ptr<OutputSink>> sinks;
  sinks.push_back(make_observables_sink(OutputSeries{dir + "/obs.csv", 10, {}}));
  OutputStrips strips;
  strips.file = dir + "/strips.csv";
  strips.every = 20;
  sinks.push_back(make_strip_profile_sink(strips));
  Stage stage(0, 60, std::move(sinks));
  stage.check_locations(OpenMode::create, plain_input_error("library"));
  sim.setup();
  stage.open(sim, OpenMode::create);
  RunLoop loop(sim, stage);
  loop.record_initial_state();
  loop.run_to(35);
  EXPECT_EQ(sim.step_count(), 35);
  loop.run_to(1000);  // stops at the stage's last step
  loop.finish();
  EXPECT_EQ(sim.step_count(), 60);
  EXPECT_EQ(read_csv(dir + "/obs.csv").rows.size(), 7u);
  EXPECT_EQ(stage.sinks()[1]->last_record(), 60);
  // The same stage again refuses to overwrite.
  EXPECT_THROW(stage.check_locations(OpenMode::create, plain_input_error("library")), InputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dstmd
