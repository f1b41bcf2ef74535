// The dstmd executable on bad input (tests/data/bad_profiles/): every malformed profile,
// data file or --set exits with status 2 and a message naming the file, the line and the
// key, and leaves the run directory exactly as it was. Also: refusing to overwrite, the
// issue's profile running as written, the embedded default, and --resume end to end.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <dstmd/io/lammps_data.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include <dstmd/app/profile.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

using test::read_file;

void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct Result {
  int exit_code = -1;
  std::string out, err;
};

/// Runs `dstmd <args>` in `cwd`; stdout and stderr are captured outside of it. `shell`
/// runs before it in the same shell (limits).
Result run_dstmd(const std::string& cwd, const std::string& args, const std::string& shell = "") {
  const std::string capture = test::make_temp_dir("cli-capture");
  const std::string cmd = "cd " + shell_quote(cwd) + " && " + shell + shell_quote(DSTMD_BINARY) + " " +
                          args + " > " + shell_quote(capture + "/out") + " 2> " +
                          shell_quote(capture + "/err");
  const int status = std::system(cmd.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(capture + "/out");
  r.err = read_file(capture + "/err");
  fs::remove_all(capture);
  return r;
}

/// Every file under `dir` (relative path -> bytes; directories as "<dir>").
std::map<std::string, std::string> snapshot(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    files[rel] = e.is_directory() ? "<dir>" : read_file(e.path().string());
  }
  return files;
}

std::string bad_profiles_dir() { return test::source_dir() + "/tests/data/bad_profiles"; }
std::string reference_dir() { return test::shared_reference_dir() + "/lammps-paper-params"; }

const std::string kSentinel = "pre-existing output file: must stay byte for byte untouched\n";

struct BadCase {
  std::string name;
  std::string profile;                   ///< in bad_profiles/ (copied unless missing)
  std::vector<std::string> extra_files;  ///< also copied from bad_profiles/
  std::string extra_args;                ///< shell-quoted already
  std::vector<std::string> expected;     ///< substrings of stderr
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.name; }

const std::vector<BadCase>& bad_cases() {
  static const std::vector<BadCase> cases = {
      {"UnknownKey",
       "unknown_key.toml",
       {},
       "",
       {"unknown_key.toml:9:", "'contact.kn_typo'", "unknown key"}},
      {"UnknownSection",
       "unknown_section.toml",
       {},
       "",
       {"unknown_section.toml:5:", "'contacts'", "unknown section"}},
      {"WrongType", "wrong_type.toml", {}, "", {"wrong_type.toml:5:", "'integrate.dt'", "string"}},
      {"KnNotPositive", "kn_zero.toml", {}, "", {"kn_zero.toml:6:", "'contact.kn'", "> 0"}},
      {"DtNegative", "dt_negative.toml", {}, "", {"dt_negative.toml:6:", "'integrate.dt'", "> 0"}},
      {"DampflagTwo",
       "dampflag_two.toml",
       {},
       "",
       {"dampflag_two.toml:6:", "'contact.dampflag'", "0 or 1"}},
      {"BadInertia",
       "bad_inertia.toml",
       {},
       "",
       {"bad_inertia.toml:6:", "'integrate.inertia'", "cylinder"}},
      {"BadDamping",
       "bad_damping.toml",
       {},
       "",
       {"bad_damping.toml:5:", "'contact.damping'", "linear"}},
      {"BadKtString",
       "bad_kt_string.toml",
       {},
       "",
       {"bad_kt_string.toml:6:", "'contact.kt'", "lammps-default"}},
      {"PhiOutOfRange",
       "phi_out_of_range.toml",
       {},
       "",
       {"phi_out_of_range.toml:3:", "'system.phi'", "0.95"}},
      {"BothDataAndN",
       "both_data_and_n.toml",
       {},
       "",
       {"both_data_and_n.toml:3:", "'system.lammps_data'", "system.n"}},
      {"MissingSystem",
       "missing_system.toml",
       {},
       "",
       {"missing_system.toml", "'system'", "missing section"}},
      {"MissingDataFile",
       "missing_data_file.toml",
       {},
       "",
       {"missing_data_file.toml:2:", "'system.lammps_data'", "nowhere.data"}},
      {"MalformedDataFile",
       "malformed_data.toml",
       {"malformed.data"},
       "",
       {"malformed_data.toml:2:", "'system.lammps_data'", "malformed.data:14"}},
      {"TruncatedDataFile",
       "malformed_data2.toml",
       {"truncated.data"},
       "",
       {"malformed_data2.toml:2:", "'system.lammps_data'", "truncated.data:"}},
      {"BadDumpColumn",
       "bad_dump_column.toml",
       {},
       "",
       {"bad_dump_column.toml:8:", "'output.dump.columns'", "velocity"}},
      {"EveryZero",
       "every_zero.toml",
       {},
       "",
       {"every_zero.toml:6:", "'output.dump.every'", ">= 1"}},
      {"MissingEvery",
       "missing_every.toml",
       {},
       "",
       {"missing_every.toml:4:", "'output.observables.every'", "missing key"}},
      {"SameOutputTwice",
       "same_output_twice.toml",
       {},
       "",
       {"same_output_twice.toml:9:", "'output.observables.file'", "output.dump.file"}},
      {"MissingOutputDirectory",
       "missing_output_dir.toml",
       {},
       "",
       {"missing_output_dir.toml:5:", "'output.dump.file'", "no_such_dir"}},
      {"NegativeSteps",
       "negative_steps.toml",
       {},
       "",
       {"negative_steps.toml:6:", "'run.steps'", ">= 0"}},
      {"FractionalSteps",
       "fractional_steps.toml",
       {},
       "",
       {"fractional_steps.toml:5:", "'run.steps'", "1.5"}},
      {"TomlSyntaxError", "syntax_error.toml", {}, "", {"syntax_error.toml:5:", "syntax"}},
      {"DuplicateSection",
       "duplicate_section.toml",
       {},
       "",
       {"duplicate_section.toml:7:", "syntax"}},
      {"BadStripWidth",
       "bad_strip_width.toml",
       {},
       "",
       {"bad_strip_width.toml:7:", "'output.strips.width'", "\"4R\""}},
      {"UnknownParticlesKey",
       "unknown_particles_key.toml",
       {},
       "",
       {"unknown_particles_key.toml:7:", "'output.particles.colums'", "unknown key"}},
      {"StripsMissingEvery",
       "strips_missing_every.toml",
       {},
       "",
       {"strips_missing_every.toml:8:", "'output.strips.every'", "missing key"}},
      {"ParticlesInTheObservablesFile",
       "strips_same_file.toml",
       {},
       "",
       {"strips_same_file.toml:9:", "'output.particles.file'", "output.observables.file"}},
      {"SetStripWidthNegative",
       "good.toml",
       {},
       "--set output.strips.file=s.csv --set output.strips.every=5 --set output.strips.width=-1",
       {"--set output.strips.width=-1", "'output.strips.width'", "> 0"}},
      {"SetWithoutEquals", "good.toml", {}, "--set shear.rate", {"--set", "'shear.rate'", "'='"}},
      {"SetOneSegment",
       "good.toml",
       {},
       "--set rate=1e-5",
       {"--set", "'rate'", "section.key=value"}},
      {"SetBadValue",
       "good.toml",
       {},
       "--set integrate.dt=fast",
       {"--set integrate.dt=fast", "'integrate.dt'", "\"fast\""}},
      {"SetUnknownKey",
       "good.toml",
       {},
       "--set contact.kx=1",
       {"--set contact.kx=1", "'contact.kx'", "unknown key"}},
      {"SetOutOfRange",
       "good.toml",
       {},
       "--set output.dump.every=-5",
       {"--set output.dump.every=-5", "'output.dump.every'"}},
      {"MissingProfile", "nonexistent.toml", {}, "", {"nonexistent.toml", "cannot open"}},
      // dt at or above the velocity-Verlet limit of one contact (time_step_stability.hpp):
      // for a generated packing (checked before it is prepared) and for a data file.
      {"DtAboveStabilityLimit",
       "good.toml",
       {},
       "--set integrate.dt=0.6",
       {"--set integrate.dt=0.6", "'integrate.dt'", "stability limit", "tangential mode"}},
      // Without tangential damping the normal mode sets the limit, and the packing
      // preparation's drag lowers it below the shear run's (0.9207 to 0.7658).
      {"DtAboveStabilityLimitOfThePackingPreparation",
       "good.toml",
       {},
       "--set contact.dampflag=0 --set integrate.dt=0.8",
       {"'integrate.dt'", "in the packing preparation", "0.7658"}},
      {"DtAboveStabilityLimitDataFile",
       "unstable_dt_data.toml",
       {"four_disks.data"},
       "",
       {"unstable_dt_data.toml:6:", "'integrate.dt'", "stability limit", "0.5046"}},
      // Issue 16: inputs that ran to garbage (NaN rows, a misleading instability, a silent
      // default) or crashed. 1: coincident centres in a data file.
      {"CoincidentAtoms",
       "coincident.toml",
       {"coincident.data"},
       "",
       {"coincident.toml:3:", "'system.lammps_data'", "coincident.data:15:",
        "atoms 1 (line 13) and 3 (line 15)", "centres 0 apart", "half their radii sum"}},
      // 2: a disk larger than the box (the box narrower than the neighbour cutoff).
      {"DiskLargerThanTheBox",
       "big_disk.toml",
       {"big_disk.data"},
       "",
       {"big_disk.toml:3:", "'system.lammps_data'", "big_disk.data", "box 10 x 10",
        "2 R_max + neighbour.skin = 12.2"}},
      // 3: an atom far outside the box.
      {"AtomFarOutsideInX",
       "far_x.toml",
       {"far_x.data"},
       "",
       {"far_x.toml:3:", "far_x.data:14:", "atom 2", "outside the box in x"}},
      // 4: integers beyond int64, numbers beyond the doubles, steps beyond 2^53.
      {"StepsBeyondInt64",
       "good.toml",
       {},
       "--set run.steps=99999999999999999999",
       {"--set run.steps=99999999999999999999", "'run.steps'", "beyond the range of a 64-bit"}},
      {"StepsFloatBeyond2To53",
       "good.toml",
       {},
       "--set run.steps=1e30",
       {"--set run.steps=1e30", "'run.steps'", "1e+30"}},
      {"SeedBeyondInt64",
       "seed_overflow.toml",
       {},
       "",
       {"seed_overflow.toml:5:", "'system.seed'", "99999999999999999999",
        "beyond the range of a 64-bit integer"}},
      {"RateBeyondTheDoubles",
       "rate_overflow.toml",
       {},
       "",
       {"rate_overflow.toml:7:", "'shear.rate'", "'1e400'", "beyond the range of a double"}},
      {"SetRateBeyondTheDoubles",
       "good.toml",
       {},
       "--set shear.rate=-1e400",
       {"--set shear.rate=-1e400", "'shear.rate'", "beyond the range of a double"}},
      {"DataTimestepBeyond2To53",
       "huge_timestep.toml",
       {"huge_timestep.data"},
       "",
       {"huge_timestep.toml:3:", "huge_timestep.data:1:", "timestep 9223372036854775000",
        "2^53"}},
      {"DataTimestepPlusStepsBeyond2To53",
       "late_timestep.toml",
       {"late_timestep.data"},
       "",
       {"late_timestep.toml:9:", "'run.steps'", "9007199254740990 + 10", "2^53"}},
      // 5: run.steps and shear.rate have no defaults.
      {"MissingSteps",
       "missing_steps.toml",
       {},
       "",
       {"missing_steps.toml:9:", "'run.steps'", "missing key 'steps'", "write it explicitly"}},
      {"MissingRate",
       "missing_rate.toml",
       {},
       "",
       {"missing_rate.toml", "'shear.rate'", "missing key 'rate'", "0 for no shear"}},
      // 6: a packing beyond the machine's memory.
      {"PackingBeyondPhysicalMemory",
       "good.toml",
       {},
       "--set system.n=2e9",
       {"--set system.n=2e9", "'system.n'", "2000000000 disks", "GB", "physical memory"}},
      // 8: the profile named as an output.
      {"ProfileAsOutput",
       "self_output.toml",
       {},
       "",
       {"self_output.toml:13:", "'output.dump.file'", "the profile itself"}},
      {"DataFileAsOutput",
       "coincident.toml",
       {"coincident.data"},
       "--set output.data.file=coincident.data",
       {"--set output.data.file=coincident.data", "'output.data.file'", "system.lammps_data"}},
  };
  return cases;
}

class CliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadInput, ExitsWithAMessageAndTouchesNothing) {
  const BadCase& c = GetParam();
  for (const bool overwrite : {true, false}) {
    SCOPED_TRACE(overwrite ? "with --overwrite" : "without --overwrite");
    const std::string dir = test::make_temp_dir("cli-bad");
    if (fs::exists(bad_profiles_dir() + "/" + c.profile))
      fs::copy_file(bad_profiles_dir() + "/" + c.profile, dir + "/" + c.profile);
    for (const auto& f : c.extra_files) fs::copy_file(bad_profiles_dir() + "/" + f, dir + "/" + f);
    // Every bad profile names obs.csv as its observables output.
    write_file(dir + "/obs.csv", kSentinel);
    const auto before = snapshot(dir);

    const Result r =
        run_dstmd(dir, "run " + c.profile + " " + c.extra_args + (overwrite ? " --overwrite" : ""));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("dstmd: error: ", 0), 0u) << r.err;
    // With --overwrite the existing output cannot be the reason, so the message must name
    // the actual problem; without it either message is right.
    if (overwrite) {
      for (const auto& e : c.expected)
        EXPECT_NE(r.err.find(e), std::string::npos) << "missing '" << e << "' in: " << r.err;
    }
    EXPECT_EQ(read_file(dir + "/obs.csv"), kSentinel);
    EXPECT_EQ(snapshot(dir), before) << "the run directory changed";
    fs::remove_all(dir);
  }
}

INSTANTIATE_TEST_SUITE_P(BadProfiles, CliBadInput, ::testing::ValuesIn(bad_cases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) {
                           return info.param.name;
                         });

TEST(Cli, AtLeastFourteenBadInputsAreCovered) { EXPECT_GE(bad_cases().size(), 14u); }

// A run that blows up (here: a disk of the data file moving at 1e100) stops at the step
// that finds it with exit status 1 and says so; what it wrote before stays, and nothing
// non-finite is written.
TEST(Cli, BlowUpStopsWithAMessageAndKeepsWhatWasWritten) {
  const std::string dir = test::make_temp_dir("cli-blow-up");
  for (const char* f : {"blow_up.toml", "four_disks.data"})
    fs::copy_file(bad_profiles_dir() + "/" + f, dir + "/" + f);
  const Result r = run_dstmd(dir, "run blow_up.toml");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  // The state guard (engine/state_guard.hpp) refuses the initial state before its row.
  EXPECT_NE(r.err.find("numerical instability at step 0: particle id 3 moves at 1e+100"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("no checkpoint was written"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/checkpoint.bin"));
  // The header only: nothing of the broken state.
  std::istringstream obs(read_file(dir + "/obs.csv"));
  std::string header, extra;
  ASSERT_TRUE(std::getline(obs, header));
  EXPECT_EQ(header.rfind("step,", 0), 0u) << header;
  EXPECT_FALSE(std::getline(obs, extra)) << "a row of the broken state: " << extra;
  fs::remove_all(dir);
}

// 7: an output that cannot be written during the run exits 1 naming the path and the
// system's reason; a final data file or checkpoint that existed stays as it was (written to
// a temporary file, fsync, rename), and no temporary file is left. The failure is a file
// size limit (ulimit -f, SIGXFSZ ignored: writes fail with EFBIG), and /dev/full.
const std::string kSmallRun = R"([system]
n = 64
phi = 0.7
[shear]
rate = 1e-4
[run]
steps = 10
)";

TEST(Cli, FailedFinalDataWriteExitsOneAndKeepsTheOldFile) {
  const std::string dir = test::make_temp_dir("cli-write-data");
  write_file(dir + "/p.toml", kSmallRun + "[output.data]\nfile = \"final.data\"\n");
  write_file(dir + "/final.data", kSentinel);
  const Result r = run_dstmd(dir, "run p.toml --overwrite", "trap '' XFSZ; ulimit -f 4; ");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(r.err.rfind("dstmd: error: cannot write data file ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("final.data"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::strerror(EFBIG)), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("no checkpoint was written"), std::string::npos) << r.err;
  EXPECT_EQ(read_file(dir + "/final.data"), kSentinel);
  EXPECT_FALSE(fs::exists(dir + "/final.data.tmp"));
  // Without the limit the same run replaces it.
  const Result ok = run_dstmd(dir, "run p.toml --overwrite");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(read_lammps_data(dir + "/final.data").timestep, 10);
  fs::remove_all(dir);
}

TEST(Cli, FailedCheckpointWriteExitsOneAndKeepsTheOldCheckpoint) {
  const std::string dir = test::make_temp_dir("cli-write-ckpt");
  write_file(dir + "/p.toml", kSmallRun + "[output.checkpoint]\nfile = \"ckpt.bin\"\nevery = 5\n");
  write_file(dir + "/ckpt.bin", kSentinel);
  const Result r = run_dstmd(dir, "run p.toml --overwrite", "trap '' XFSZ; ulimit -f 4; ");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot write checkpoint"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("ckpt.bin"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::strerror(EFBIG)), std::string::npos) << r.err;
  EXPECT_EQ(read_file(dir + "/ckpt.bin"), kSentinel);
  EXPECT_FALSE(fs::exists(dir + "/ckpt.bin.tmp"));
  fs::remove_all(dir);
}

TEST(Cli, FullDiskExitsOneWithTheReason) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string dir = test::make_temp_dir("cli-dev-full");
  write_file(dir + "/p.toml", kSmallRun + "[output.data]\nfile = \"/dev/full\"\n");
  const Result r = run_dstmd(dir, "run p.toml --overwrite");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("/dev/full"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(std::strerror(ENOSPC)), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_character_file("/dev/full"));  // written in place, never renamed over
  EXPECT_FALSE(fs::exists("/dev/full.tmp"));
  fs::remove_all(dir);
}

TEST(Cli, FullDiskForAnAppendedOutputExitsOneWithTheReason) {
  // Nothing is lost silently: a record that cannot be written stops the run (exit 1).
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  for (const std::string section : {"observables", "strips", "particles"}) {
    const std::string dir = test::make_temp_dir("cli-dev-full-" + section);
    write_file(dir + "/p.toml",
               kSmallRun + "[output." + section + "]\nfile = \"/dev/full\"\nevery = 5\n");
    const Result r = run_dstmd(dir, "run p.toml --overwrite");
    EXPECT_EQ(r.exit_code, 1) << section << ": " << r.err;
    EXPECT_NE(r.err.find("cannot write"), std::string::npos) << section << ": " << r.err;
    EXPECT_NE(r.err.find("/dev/full"), std::string::npos) << section << ": " << r.err;
    EXPECT_NE(r.err.find(std::strerror(ENOSPC)), std::string::npos) << section << ": " << r.err;
    fs::remove_all(dir);
  }
}

/// A run directory with the issue's profile and the LAMMPS reference start state.
std::string reference_run_dir(const std::string& tag) {
  const std::string dir = test::make_temp_dir(tag);
  fs::copy_file(test::source_dir() + "/profiles/lammps-reference.toml", dir + "/p.toml");
  fs::copy_file(reference_dir() + "/start.data", dir + "/start.data");
  return dir;
}

TEST(Cli, RefusesToOverwriteExistingOutputs) {
  const std::string dir = reference_run_dir("cli-exists");
  write_file(dir + "/traj.dump", kSentinel);
  const auto before = snapshot(dir);
  const Result r = run_dstmd(dir, "run p.toml");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("p.toml:18:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'output.dump.file'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("traj.dump"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--overwrite"), std::string::npos) << r.err;
  EXPECT_EQ(snapshot(dir), before);

  const Result ok = run_dstmd(dir, "run p.toml --overwrite");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(read_lammps_dump(dir + "/traj.dump").size(), 5u);
  fs::remove_all(dir);
}

// The profile of the issue runs as written and reproduces the LAMMPS reference dump.
TEST(Cli, IssueProfileRunsAsWritten) {
  const std::string dir = reference_run_dir("cli-issue");
  const Result r = run_dstmd(dir, "run p.toml");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("N = 1024"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("projected wall time"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ns per particle-step"), std::string::npos) << r.out;
  // Only the dump was created.
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"p.toml", "start.data", "traj.dump"}));

  const std::vector<DumpFrame> frames = read_lammps_dump(dir + "/traj.dump");
  const std::vector<DumpFrame> reference = read_lammps_dump(reference_dir() + "/traj.dump");
  ASSERT_EQ(frames.size(), 5u);
  ASSERT_EQ(reference.size(), 5u);
  const std::vector<std::string> columns = {"id", "type", "radius", "mass", "x",  "y",
                                            "vx", "vy",   "omegaz", "fx",   "fy", "tqz"};
  const double lx = reference[0].xhi - reference[0].xlo;  // untilted at step 0
  const double ly = reference[0].yhi - reference[0].ylo;
  const double boundary_velocity = 1e-4 * ly;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const DumpFrame& a = frames[f];
    const DumpFrame& b = reference[f];
    EXPECT_EQ(a.timestep, static_cast<std::int64_t>(250 * f));
    EXPECT_EQ(a.columns, columns);
    EXPECT_NEAR(a.xy, b.xy, 1e-12);
    ASSERT_EQ(a.values.at("id"), b.values.at("id"));
    const std::size_t n = b.values.at("id").size();
    ASSERT_EQ(n, 1024u);
    // Both codes wrap only at their own list builds: unfold the Lees–Edwards image first.
    std::map<std::string, double> worst, scale;
    for (const auto& c : columns) {
      for (double v : b.values.at(c)) scale[c] = std::max(scale[c], std::fabs(v));
      if (scale[c] == 0) scale[c] = 1;
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double k = std::round((a.values.at("y")[i] - b.values.at("y")[i]) / ly);
      for (const auto& c : columns) {
        double d = a.values.at(c)[i] - b.values.at(c)[i];
        if (c == "y") d -= k * ly;
        if (c == "vx") d -= k * boundary_velocity;
        if (c == "x") {
          d -= k * a.xy;
          d -= lx * std::round(d / lx);
        }
        worst[c] = std::max(worst[c], std::fabs(d) / scale[c]);
      }
    }
    for (const auto& c : columns) EXPECT_LT(worst[c], 1e-8) << c;
  }
  fs::remove_all(dir);
}

TEST(Cli, EmbeddedDefaultProfileRuns) {
  const std::string dir = test::make_temp_dir("cli-default");
  const Result r = run_dstmd(dir,
                             "run --set system.n=64 --set run.steps=40 --set output.dump.every=20 "
                             "--set output.observables.every=10 --set output.checkpoint.every=20");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("embedded default"), std::string::npos) << r.out;
  for (const char* f : {"observables.csv", "traj.dump", "checkpoint.bin", "final.data"})
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  const std::vector<DumpFrame> frames = read_lammps_dump(dir + "/traj.dump");
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames.back().timestep, 40);
  const LammpsData d = read_lammps_data(dir + "/final.data");
  EXPECT_EQ(d.particles.size(), 64u);
  EXPECT_EQ(d.timestep, 40);
  // observables: header + steps 0, 10, ..., 40
  const std::string csv = read_file(dir + "/observables.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);
  // A second run refuses to overwrite.
  const auto before = snapshot(dir);
  const Result again = run_dstmd(dir, "run --set system.n=64 --set run.steps=40");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_EQ(snapshot(dir), before);
  fs::remove_all(dir);
}

TEST(Cli, VersionAndProfileShow) {
  const std::string dir = test::make_temp_dir("cli-show");
  const Result v = run_dstmd(dir, "--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.out.rfind("dstmd ", 0), 0u) << v.out;

  fs::copy_file(test::source_dir() + "/profiles/lammps-reference.toml", dir + "/p.toml");
  const Result s = run_dstmd(dir, "profile show p.toml --set contact.kt=lammps-default");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const RunProfile shown = parse_profile(s.out, "shown.toml", "/elsewhere");
  EXPECT_DOUBLE_EQ(shown.law.kt, 2.0 / 7.0);
  EXPECT_EQ(*shown.lammps_data, (fs::path(dir) / "start.data").lexically_normal().string());
  EXPECT_EQ(shown.steps, 1000);
  EXPECT_EQ(snapshot(dir).size(), 1u);  // nothing created

  const Result d = run_dstmd(dir, "profile show");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(parse_profile(d.out, "d.toml", "/x").packing->n, 1024);

  const Result bad = run_dstmd(dir, "frobnicate");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err.rfind("dstmd: error: ", 0), 0u) << bad.err;
  fs::remove_all(dir);
}

// A resumed run keeps the profile's neighbour.near_skin (checkpoint version 2; version 1
// did not store it, and a resume ran with the default near list).
TEST(Cli, ResumeKeepsTheProfilesNearSkin) {
  const std::string dir = test::make_temp_dir("cli-resume-near");
  write_file(dir + "/p.toml", R"([system]
lammps_data = "start.data"
[shear]
rate = 1e-4
[neighbour]
near_skin = 0
[run]
steps = 600
[output.checkpoint]
file = "ckpt.bin"
every = 300
)");
  fs::copy_file(reference_dir() + "/start.data", dir + "/start.data");
  ASSERT_EQ(run_dstmd(dir, "run p.toml --set run.steps=300").exit_code, 0);
  const Result r = run_dstmd(dir, "run p.toml --resume");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(" 0 near-list prunes"), std::string::npos) << r.out;
  // The same run with the default inner skin does prune: the check above can fail.
  const Result d = run_dstmd(dir, "run p.toml --set neighbour.near_skin=0.05 --set "
                                  "output.checkpoint.file=\"other.bin\"");
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.out.find(" 0 near-list prunes"), std::string::npos) << d.out;
  fs::remove_all(dir);
}

// --resume through the command line: 2N steps in one go against N steps, then N more from
// the checkpoint; and a resume from an older checkpoint whose dump and observables already
// run past it (an interrupted run). Outputs must agree byte for byte.
TEST(Cli, ResumeIsBitwiseIdenticalToAnUninterruptedRun) {
  const std::string profile = R"([system]
lammps_data = "start.data"
[shear]
rate = 1e-4
[run]
steps = 600
[output.dump]
file = "traj.dump"
every = 100
[output.observables]
file = "obs.csv"
every = 25
[output.checkpoint]
file = "ckpt.bin"
every = 200
)";
  const auto make_dir = [&](const std::string& tag) {
    const std::string dir = test::make_temp_dir(tag);
    write_file(dir + "/p.toml", profile);
    fs::copy_file(reference_dir() + "/start.data", dir + "/start.data");
    return dir;
  };
  const std::string full = make_dir("cli-resume-full");
  ASSERT_EQ(run_dstmd(full, "run p.toml").exit_code, 0);

  // N + N.
  const std::string split = make_dir("cli-resume-split");
  ASSERT_EQ(run_dstmd(split, "run p.toml --set run.steps=300").exit_code, 0);
  EXPECT_EQ(read_lammps_dump(split + "/traj.dump").size(), 4u);
  const Result r = run_dstmd(split, "run p.toml --resume");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("checkpoint"), std::string::npos) << r.out;
  EXPECT_EQ(read_file(split + "/traj.dump"), read_file(full + "/traj.dump"));
  EXPECT_EQ(read_file(split + "/obs.csv"), read_file(full + "/obs.csv"));
  EXPECT_EQ(read_file(split + "/ckpt.bin"), read_file(full + "/ckpt.bin"));

  // Interrupted: the checkpoint of step 200 with outputs that reached step 500.
  const std::string crash = make_dir("cli-resume-crash");
  ASSERT_EQ(run_dstmd(crash, "run p.toml --set run.steps=200").exit_code, 0);
  fs::copy_file(crash + "/ckpt.bin", crash + "/ckpt-200.bin");
  ASSERT_EQ(run_dstmd(crash, "run p.toml --resume --set run.steps=500").exit_code, 0);
  EXPECT_EQ(read_lammps_dump(crash + "/traj.dump").back().timestep, 500);
  fs::copy_file(crash + "/ckpt-200.bin", crash + "/ckpt.bin", fs::copy_options::overwrite_existing);
  // A partial last frame, as a crash while writing would leave it.
  { std::ofstream(crash + "/traj.dump", std::ios::app) << "ITEM: TIMESTEP\n5"; }
  const Result rc = run_dstmd(crash, "run p.toml --resume --threads 2");
  ASSERT_EQ(rc.exit_code, 0) << rc.err;
  EXPECT_EQ(read_file(crash + "/traj.dump"), read_file(full + "/traj.dump"));
  EXPECT_EQ(read_file(crash + "/obs.csv"), read_file(full + "/obs.csv"));

  // A resume with another physics is refused and touches nothing.
  const auto before = snapshot(crash);
  const Result bad =
      run_dstmd(crash, "run p.toml --resume --set shear.rate=2e-4 --set run.steps=900");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("'shear.rate'"), std::string::npos) << bad.err;
  EXPECT_EQ(bad.err.find("run.steps,"), std::string::npos) << bad.err;  // steps may change
  EXPECT_EQ(snapshot(crash), before);
  // Resuming past the end of the run is refused too.
  const Result past = run_dstmd(crash, "run p.toml --resume --set run.steps=100");
  EXPECT_EQ(past.exit_code, 2);
  EXPECT_NE(past.err.find("'run.steps'"), std::string::npos) << past.err;
  EXPECT_EQ(snapshot(crash), before);
  // Without a checkpoint there is nothing to resume.
  const std::string none = make_dir("cli-resume-none");
  const Result nr = run_dstmd(none, "run p.toml --resume");
  EXPECT_EQ(nr.exit_code, 2);
  EXPECT_NE(nr.err.find("'output.checkpoint.file'"), std::string::npos) << nr.err;
  EXPECT_EQ(snapshot(none).size(), 2u);
  for (const auto& d : {full, split, crash, none}) fs::remove_all(d);
}

}  // namespace
}  // namespace dstmd

namespace dstmd {
namespace {

// Sweeps (README "Sweeps") on bad input: exit 2, a message naming what is wrong, and the
// directory as it was (a sweep directory that exists is never written to by a refused
// command).
struct SweepBadCase {
  std::string name;
  std::string profile;  ///< written as p.toml
  std::string args;     ///< after "dstmd"
  std::vector<std::string> expected;
  std::string prepare;  ///< shell commands run in the directory first
};

std::ostream& operator<<(std::ostream& os, const SweepBadCase& c) { return os << c.name; }

const std::string kTinySweep =
    "[system]\nn = 64\nphi = 0.8\n[sweep]\nrates = [1e-3, 5e-4]\nstrain = 0.01\n"
    "[output.observables]\nevery = 50\n";

const std::vector<SweepBadCase>& sweep_bad_cases() {
  static const std::vector<SweepBadCase> cases = {
      {"SweepProfileGivenToRun", kTinySweep, "run p.toml",
       {"p.toml", "'sweep'", "run it with 'dstmd sweep'"}, ""},
      {"RunProfileGivenToSweep", "[system]\nn = 64\n[shear]\nrate = 1e-3\n[run]\nsteps = 5\n",
       "sweep p.toml", {"'sweep'", "no [sweep] table"}, ""},
      {"RateInASweep", "[shear]\nrate = 1e-4\n" + kTinySweep, "sweep p.toml",
       {"p.toml:2:", "'shear.rate'", "set by [sweep]"}, ""},
      {"RatesNotAWholeNumberOfSteps",
       "[system]\nn = 64\n[sweep]\nfrom = 1e-3\nto = 3e-4\nper_decade = 4\n", "sweep p.toml",
       {"p.toml:5:", "'sweep.to'", "not a whole number", "choose to ="}, ""},
      {"MemberWithoutEnsemble", kTinySweep, "sweep p.toml --member 0",
       {"'ensemble'", "--member needs an [ensemble]"}, ""},
      {"MemberBeyondTheEnsemble", kTinySweep + "[ensemble]\n\"system.seed\" = [1, 2, 3]\n",
       "sweep p.toml --member 3", {"--member 3 is beyond the ensemble's 3 members"}, ""},
      {"DirectoryWithOtherFiles", kTinySweep, "sweep p.toml",
       {"'sweep.directory'", "holds files but no dstmd sweep"}, "mkdir p && echo mine > p/notes.txt"},
      {"DirectoryWithAnotherSweep", kTinySweep, "sweep p.toml --resume",
       {"'sweep.directory'", "holds a different sweep", "system.seed"},
       "mkdir p && printf '[system]\\nn = 64\\nseed = 9\\n' > p/profile.toml"},
      {"DiskCannotHoldTheOutputs",
       "[system]\nn = 256\nphi = 0.8\n[sweep]\nrates = [1e-7]\nstrain = 20\n[output.particles]\n"
       "every = 1\n",
       "sweep p.toml", {"'sweep.directory'", "only", "are free", "--force"}, ""},
  };
  return cases;
}

class CliSweepBadInput : public ::testing::TestWithParam<SweepBadCase> {};

TEST_P(CliSweepBadInput, ExitsTwoWithAMessageAndTouchesNoOutput) {
  const SweepBadCase& c = GetParam();
  const std::string dir = test::make_temp_dir("cli-sweep-bad");
  write_file(dir + "/p.toml", c.profile);
  if (!c.prepare.empty()) {
    ASSERT_EQ(std::system(("cd " + shell_quote(dir) + " && " + c.prepare).c_str()), 0);
  }
  const auto before = snapshot(dir);
  const Result r = run_dstmd(dir, c.args);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("dstmd: error: ", 0), 0u) << r.err;
  for (const auto& e : c.expected) EXPECT_NE(r.err.find(e), std::string::npos) << e << "\n" << r.err;
  auto after = snapshot(dir);
  if (c.name == "DiskCannotHoldTheOutputs") {
    // Refused after claiming the directory: it holds the profile only, no stage, no state.
    EXPECT_TRUE(after.count("p/profile.toml"));
    EXPECT_FALSE(after.count("p/stage-01"));
    EXPECT_FALSE(after.count("p/sweep.json"));
    after.erase("p");
    after.erase("p/profile.toml");
    after.erase("p/lock");
  }
  EXPECT_TRUE(after == before) << "the command changed files in " << dir;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Table, CliSweepBadInput, ::testing::ValuesIn(sweep_bad_cases()),
                         [](const auto& info) { return info.param.name; });

TEST(Cli, ASweepTwiceWithoutResumeIsRefusedAndTheFirstIsKept) {
  const std::string dir = test::make_temp_dir("cli-sweep-twice");
  write_file(dir + "/p.toml", kTinySweep);
  ASSERT_EQ(run_dstmd(dir, "sweep p.toml").exit_code, 0);
  const auto before = snapshot(dir);
  const Result r = run_dstmd(dir, "sweep p.toml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("already holds this sweep: continue it with 'dstmd sweep --resume'"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(snapshot(dir) == before);
  // --resume of a finished sweep runs nothing and changes no output.
  const Result again = run_dstmd(dir, "sweep p.toml --resume");
  EXPECT_EQ(again.exit_code, 0) << again.err;
  auto now = snapshot(dir), then = before;
  for (const char* f : {"p/sweep.json", "p/lock"}) {  // how the run went, not its results
    now.erase(f);
    then.erase(f);
  }
  EXPECT_TRUE(now == then);
  const Result status = run_dstmd(dir, "status p");
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("2 of 2 stages done"), std::string::npos) << status.out;
  EXPECT_EQ(run_dstmd(dir, "status nowhere").exit_code, 2);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dstmd
