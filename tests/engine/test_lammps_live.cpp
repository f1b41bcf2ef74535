// Live cross-check against LAMMPS (Debian's `lmp`): each case writes a data file and a
// LAMMPS input into a temporary directory, runs LAMMPS, runs dstmd from the same data file
// and compares every dumped frame to 1e-8 relative (as test_lammps_reference.cpp).
//
// The data: reference packed.data (phi = 0.81) scaled to phi = 0.80, random velocities and
// spins of size 1e-3 from a fixed seed plus a uniform vy drift (so particles cross the y
// boundary within the run), optionally sheared affinely to a nonzero initial tilt.
// Parameters differ from the reference run: kt and gamma_t NULL (LAMMPS defaults 2/7 kn
// and gamma_n / 2), gamma_n = 0.5, mu = 0.3, dampflag 0 or 1, rate 3e-4, disc or sphere
// inertia.
//
// Run length: 1000 steps. The two programs sum forces in different orders, and this dense
// packing amplifies round-off by about a factor e every 170 steps. LAMMPS against itself
// (the same input with neighbor 0.35 instead of 0.2) drifts apart just as fast: 1e-9 at
// step 1000 and 1e-7 at step 2000 in the force columns. So 1e-8 is a meaningful bound up
// to about 1500 steps; 1000 leaves a margin of about ten.
//
// If lmp is not installed the test fails when the environment variable CI is set (the
// cross-check must not silently vanish there) and is skipped otherwise.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <dstmd/io/lammps_data.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include <dstmd/engine/simulation.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

const std::vector<std::string> kCompared = {"x", "y", "vx", "vy", "omegaz", "fx", "fy", "tqz"};
constexpr double kTolerance = 1e-8;

struct LiveCase {
  std::string name;
  bool dampflag = true;
  InertiaShape inertia = InertiaShape::disc;
  double initial_tilt = 0.0;  ///< affine pre-shear of the packing to this xy tilt
  /// Move a few atoms near y = 0 to their image above the box in the data file (LAMMPS's
  /// read_data maps them back without touching their velocity; so must we).
  bool atoms_outside_box = false;
  std::int64_t steps = 1000;
  double mu = 0.3, gamma_n = 0.5, kn = 1.0, rate = 3e-4, dt = 0.05, phi = 0.80;
  /// Uniform drift added to vy: relative velocities, and so the chaos, stay the same
  /// (Lees–Edwards is invariant under a y boost) but the particles near y = Ly cross,
  /// most of them at other steps than those at which the two programs wrap them.
  double vy_drift = 4e-3;
  std::int64_t dump_every = 25;
  /// A rate sweep instead of one run: (steps, rate) per stage, each a LAMMPS run with its own
  /// fix deform (the previous one unfixed), as Simulation::set_shear_rate between run()s.
  std::vector<std::pair<std::int64_t, double>> stages;
};

// gtest prints parameters of failing cases; the name is enough.
void PrintTo(const LiveCase& c, std::ostream* os) { *os << c.name; }

std::string lammps_binary() {
  std::FILE* p = ::popen("command -v lmp 2>/dev/null", "r");
  if (!p) return "";
  char buf[4096] = {0};
  std::string out = std::fgets(buf, sizeof buf, p) ? buf : "";
  ::pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

/// packed.data at phi 0.80 with random velocities; positions sheared to initial_tilt.
LammpsData make_initial_state(const LiveCase& c) {
  LammpsData d =
      read_lammps_data(test::shared_reference_dir() + "/lammps-paper-params/packed.data");
  const double factor = std::sqrt(0.81 / c.phi);  // packed.data is at phi = 0.81
  Particles& p = d.particles;
  std::mt19937_64 rng(20240611);
  std::normal_distribution<double> velocity(0.0, 1e-3);
  d.lx *= factor;
  d.ly *= factor;
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.y[a] *= factor;
    p.x[a] = p.x[a] * factor + c.initial_tilt * (p.y[a] / d.ly);
    p.vx[a] = velocity(rng);
    p.vy[a] = velocity(rng) + c.vy_drift;
    p.omega[a] = velocity(rng);
  }
  d.tilt = c.initial_tilt;
  return d;
}

/// Rewrite the Atoms lines of the atoms with the smallest y as their image one box up
/// (y + Ly, x + xy), with nonzero image flags (which LAMMPS ignores for the dynamics).
void move_atoms_above_box(const std::string& path, const LammpsData& d, int count) {
  std::vector<std::pair<double, std::int64_t>> lowest;
  for (std::size_t a = 0; a < d.particles.size(); ++a)
    lowest.emplace_back(d.particles.y[a], d.particles.id[a]);
  std::sort(lowest.begin(), lowest.end());
  std::map<std::int64_t, bool> move;
  for (int k = 0; k < count; ++k) move[lowest[static_cast<std::size_t>(k)].second] = true;

  std::ifstream in(path);
  std::stringstream out;
  bool in_atoms = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("Atoms", 0) == 0) in_atoms = true;
    if (line.rfind("Velocities", 0) == 0) in_atoms = false;
    std::istringstream f(line);
    std::vector<std::string> w;
    for (std::string t; f >> t;) w.push_back(t);
    if (in_atoms && w.size() == 10 && move.count(std::stoll(w[0]))) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", std::stod(w[4]) + d.tilt);
      w[4] = buf;
      std::snprintf(buf, sizeof buf, "%.17g", std::stod(w[5]) + d.ly);
      w[5] = buf;
      w[7] = "2";  // image flags: LAMMPS's bookkeeping, no effect on the dynamics
      w[8] = "-1";
      line.clear();
      for (const auto& t : w) line += (line.empty() ? "" : " ") + t;
    }
    out << line << '\n';
  }
  in.close();
  std::ofstream(path) << out.str();
}

/// A number as LAMMPS must read it back: the same double.
std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string lammps_input(const LiveCase& c) {
  std::ostringstream s;
  s << "units lj\ndimension 2\natom_style sphere\nboundary p p p\ncomm_modify vel yes\n"
    << "read_data start.data\n"
    << "pair_style gran/hooke/history " << exact(c.kn) << " NULL " << exact(c.gamma_n) << " NULL "
    << exact(c.mu) << (c.dampflag ? " 1" : " 0") << "\npair_coeff * *\n"
    << "neighbor 0.2 bin\nneigh_modify delay 0 every 1 check yes\n"
    << "timestep " << exact(c.dt) << "\n"
    << (c.inertia == InertiaShape::disc ? "fix 1 all nve/sphere disc\n" : "fix 1 all nve/sphere\n")
    << "fix 2 all enforce2d\n"
    << "dump d all custom " << c.dump_every
    << " traj.dump id type radius mass x y vx vy omegaz fx fy tqz\n"
    << "dump_modify d format float %.17g sort id\n"
    << "thermo " << c.steps << "\n";
  const auto stages =
      c.stages.empty() ? std::vector<std::pair<std::int64_t, double>>{{c.steps, c.rate}} : c.stages;
  for (std::size_t k = 0; k < stages.size(); ++k) {
    if (k > 0) s << "unfix 3\n";
    s << "fix 3 all deform 1 xy erate " << exact(stages[k].second) << " remap v\n"
      << "run " << stages[k].first << "\n";
  }
  return s.str();
}

EngineSettings engine_settings(const LiveCase& c) {
  EngineSettings s;
  s.law.kn = c.kn;
  s.law.kt = ContactLaw::lammps_default_kt(c.kn);
  s.law.gamma_n = c.gamma_n;
  s.law.gamma_t = ContactLaw::lammps_default_gamma_t(c.gamma_n);
  s.law.mu = c.mu;
  s.law.tangential_damping = c.dampflag;
  s.law.mass_weighted_damping = true;
  s.inertia = c.inertia;
  s.neighbours.skin = 0.2;
  return s;
}

class LammpsLive : public ::testing::TestWithParam<LiveCase> {};

TEST_P(LammpsLive, FollowsLammps) {
  const LiveCase& c = GetParam();
  const std::string lmp = lammps_binary();
  if (lmp.empty()) {
    if (std::getenv("CI")) FAIL() << "lmp (LAMMPS) not found, and CI is set";
    GTEST_SKIP() << "lmp (LAMMPS) not found";
  }
  const std::string dir = test::make_temp_dir("lammps-live-" + c.name);
  const std::string data_path = dir + "/start.data";
  {
    const LammpsData d = make_initial_state(c);
    const LeesEdwardsBox box(d.lx, d.ly, c.rate, c.dt, d.tilt, 0);
    write_lammps_data(data_path, d.particles, box, d.tilt, 0, false);
    if (c.atoms_outside_box) move_atoms_above_box(data_path, d, 5);
  }
  std::ofstream(dir + "/in.lmp") << lammps_input(c);
  const std::string cmd =
      "cd '" + dir + "' && '" + lmp + "' -in in.lmp -log log.lammps -screen none > lmp.out 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "LAMMPS failed, see " << dir << "/log.lammps";
  const std::vector<DumpFrame> frames = read_lammps_dump(dir + "/traj.dump");
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(c.steps / c.dump_every + 1));
  // The steps at which a stage ends and the next one's rate takes over.
  std::vector<std::pair<std::int64_t, double>> rate_changes;
  std::int64_t stage_end = 0;
  for (std::size_t k = 0; k + 1 < c.stages.size(); ++k) {
    stage_end += c.stages[k].first;
    rate_changes.emplace_back(stage_end, c.stages[k + 1].second);
  }

  // dstmd from the very file LAMMPS read.
  const LammpsData d = read_lammps_data(data_path);
  const LeesEdwardsBox box(d.lx, d.ly, c.rate, c.dt, d.tilt, d.timestep);
  Simulation sim(d.particles, box, engine_settings(c), d.timestep);
  sim.setup();
  std::map<std::string, double> max_dev;
  std::size_t unfolded_frames = 0;
  double header_tilt_x_dev = 0.0;  // x deviation if unfolded with the header tilt s(n)
  std::size_t next_change = 0;
  for (const DumpFrame& f : frames) {
    while (sim.step_count() < f.timestep) {
      if (next_change < rate_changes.size() &&
          sim.step_count() == rate_changes[next_change].first)
        sim.set_shear_rate(rate_changes[next_change++].second);
      sim.step();
    }
    const LeesEdwardsBox& now = sim.box();
    // LAMMPS's header tilt is s(n); near 0 it may be written as s - Lx.
    const double tilt_error = std::remainder(now.offset(f.timestep) - f.xy, box.lx());
    EXPECT_NEAR(tilt_error, 0.0, 1e-12) << "tilt at step " << f.timestep;
    // Positions at step n belong to the geometry s(n-1) (see test_lammps_reference.cpp).
    const FrameDeviation dv =
        compare_with_dump_frame(f, sim.particles(), box.lx(), box.ly(), now.offset(f.timestep - 1),
                                now.boundary_velocity(), kCompared);
    if (std::getenv("DSTMD_VERBOSE")) {
      std::printf("  step %5lld unfolded %3zu |", static_cast<long long>(f.timestep), dv.unfolded);
      for (const std::string& col : kCompared)
        std::printf(" %s %.1e", col.c_str(), dv.max_relative.at(col));
      std::printf("\n");
    }
    for (const std::string& col : kCompared) {
      max_dev[col] = std::max(max_dev[col], dv.max_relative.at(col));
      EXPECT_LE(dv.max_relative.at(col), kTolerance)
          << c.name << ": column " << col << " at step " << f.timestep << ", worst id "
          << dv.worst_id.at(col);
    }
    if (dv.unfolded > 0) {
      ++unfolded_frames;
      const FrameDeviation with_header = compare_with_dump_frame(
          f, sim.particles(), box.lx(), box.ly(), f.xy, now.boundary_velocity(), {"x"});
      header_tilt_x_dev = std::max(header_tilt_x_dev, with_header.max_relative.at("x"));
    }
  }
  std::printf("%s: crossings %lld, builds %lld, frames with unfolded particles %zu\n  max rel dev:",
              c.name.c_str(), static_cast<long long>(sim.boundary_crossings()),
              static_cast<long long>(sim.neighbour_search().builds()), unfolded_frames);
  for (const std::string& col : kCompared) {
    std::printf(" %s %.2e", col.c_str(), max_dev[col]);
    RecordProperty("max_rel_" + col, std::to_string(max_dev[col]));
  }
  std::printf("\n");
  if (unfolded_frames > 0)
    std::printf("  unfolding x with the header tilt s(n) instead of s(n-1): %.2e\n",
                header_tilt_x_dev);
  EXPECT_GT(sim.boundary_crossings(), 0) << "no particle crossed the y boundary";
  // Some frames must hold particles that the two programs have in different images, and
  // for them unfolding with the header tilt s(n) must fail: this is what shows that the
  // positions of step n belong to the geometry s(n-1).
  EXPECT_GT(unfolded_frames, 0u);
  if (unfolded_frames > 0) {
    EXPECT_GT(header_tilt_x_dev, 1e-6);
  }
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(LammpsDataExchange, LammpsReadsOurFileAndWeReadItsFile) {
  // LAMMPS reads a data file written by write_lammps_data (tilted box, atoms above the box
  // with image flags), dumps its in-memory state and writes its own data file.
  const std::string lmp = lammps_binary();
  if (lmp.empty()) {
    if (std::getenv("CI")) FAIL() << "lmp (LAMMPS) not found, and CI is set";
    GTEST_SKIP() << "lmp (LAMMPS) not found";
  }
  LiveCase c;
  c.initial_tilt = 1.3;
  const std::string dir = test::make_temp_dir("lammps-exchange");
  const LammpsData made = make_initial_state(c);
  const LeesEdwardsBox box(made.lx, made.ly, c.rate, c.dt, made.tilt, 0);
  write_lammps_data(dir + "/ours.data", made.particles, box, made.tilt, 0, false);
  move_atoms_above_box(dir + "/ours.data", made, 5);
  std::ofstream(dir + "/in.lmp")
      << "units lj\ndimension 2\natom_style sphere\nboundary p p p\nread_data ours.data\n"
      << "write_data theirs.data\n"
      << "write_dump all custom state.dump id type radius mass x y vx vy omegaz fx fy tqz "
      << "modify format float %.17g sort id\n";
  const std::string cmd =
      "cd '" + dir + "' && '" + lmp + "' -in in.lmp -log log.lammps -screen none > lmp.out 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "LAMMPS failed, see " << dir;
  const DumpFrame lammps = read_lammps_dump(dir + "/state.dump").front();

  // 1. Our reading of our file is LAMMPS's reading of it: masses (from densities),
  //    radii, velocities bit for bit; positions up to LAMMPS's own round trip through
  //    triclinic lamda coordinates at read_data (an ulp or two of Lx).
  const LammpsData ours = read_lammps_data(dir + "/ours.data");
  std::map<std::int64_t, std::size_t> row;
  for (std::size_t r = 0; r < lammps.values.at("id").size(); ++r)
    row[static_cast<std::int64_t>(lammps.values.at("id")[r])] = r;
  for (std::size_t a = 0; a < ours.particles.size(); ++a) {
    const std::size_t r = row.at(ours.particles.id[a]);
    EXPECT_TRUE(same_bits(ours.particles.mass[a], lammps.values.at("mass")[r]));
    EXPECT_TRUE(same_bits(ours.particles.radius[a], lammps.values.at("radius")[r]));
    EXPECT_TRUE(same_bits(ours.particles.vx[a], lammps.values.at("vx")[r]));
    EXPECT_TRUE(same_bits(ours.particles.omega[a], lammps.values.at("omegaz")[r]));
  }
  const FrameDeviation d =
      compare_with_dump_frame(lammps, ours.particles, ours.lx, ours.ly, ours.tilt,
                              box.boundary_velocity(), {"x", "y", "vx", "vy", "omegaz"});
  EXPECT_EQ(d.unfolded, 0u);  // the five atoms above the box came back as LAMMPS put them
  EXPECT_LE(d.max_relative.at("x"), 1e-15);
  EXPECT_LE(d.max_relative.at("y"), 1e-15);
  std::size_t moved = 0;
  for (const std::int32_t iy : ours.image_y) moved += iy != 0;
  EXPECT_EQ(moved, 5u);

  // 2. LAMMPS's write_data output reads back to exactly its in-memory state.
  const LammpsData theirs = read_lammps_data(dir + "/theirs.data");
  EXPECT_EQ(theirs.tilt, 1.3);
  for (std::size_t a = 0; a < theirs.particles.size(); ++a) {
    const std::size_t r = row.at(theirs.particles.id[a]);
    EXPECT_TRUE(same_bits(theirs.particles.mass[a], lammps.values.at("mass")[r]));
    EXPECT_TRUE(same_bits(theirs.particles.x[a], lammps.values.at("x")[r]));
    EXPECT_TRUE(same_bits(theirs.particles.y[a], lammps.values.at("y")[r]));
    EXPECT_TRUE(same_bits(theirs.particles.vy[a], lammps.values.at("vy")[r]));
  }
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

std::vector<LiveCase> live_cases() {
  LiveCase undamped;
  undamped.name = "dampflag0_disc";
  undamped.dampflag = false;
  LiveCase damped;
  damped.name = "dampflag1_disc";
  LiveCase sphere;
  sphere.name = "dampflag1_sphere_inertia";
  sphere.inertia = InertiaShape::sphere;
  LiveCase tilted;
  tilted.name = "initial_tilt_atoms_outside";
  tilted.initial_tilt = 1.3;
  tilted.atoms_outside_box = true;
  // A down-sweep of three stages in one LAMMPS process: positions, velocities and histories
  // carry over, the tilt stays continuous, each stage's setup uses its rate.
  LiveCase sweep;
  sweep.name = "rate_sweep_three_stages";
  sweep.stages = {{300, 6e-4}, {350, 2e-4}, {350, 5e-5}};
  sweep.rate = 6e-4;
  sweep.steps = 1000;
  return {undamped, damped, sphere, tilted, sweep};
}

INSTANTIATE_TEST_SUITE_P(Cases, LammpsLive, ::testing::ValuesIn(live_cases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace dstmd
