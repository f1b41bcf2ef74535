// Profile parsing (include/dstmd/app/profile.hpp): values, defaults, "lammps-default", overrides,
// relative paths, canonical text, and the file:line:key of every error.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <dstmd/core/input_error.hpp>
#include <dstmd/app/profile.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

const std::string kBase = "/runs/base";

/// run.steps and shear.rate have no defaults (a profile must write them): texts that are
/// about other keys get them as overrides, which leaves their line numbers as they are.
std::vector<std::string> with_required_keys(const std::string& text,
                                            std::vector<std::string> sets) {
  const auto given = [&](const std::string& key, const std::string& section) {
    for (const auto& s : sets)
      if (s.rfind(section + "." + key, 0) == 0) return true;
    const std::size_t at = text.find("[" + section + "]");
    if (at == std::string::npos) return false;
    const std::size_t end = text.find("\n[", at + 1);
    return text.substr(at, end == std::string::npos ? std::string::npos : end - at)
               .find("\n" + key + " =") != std::string::npos;
  };
  if (!given("rate", "shear")) sets.insert(sets.begin(), "shear.rate=0");
  if (!given("steps", "run")) sets.insert(sets.begin(), "run.steps=0");
  return sets;
}

RunProfile parse(const std::string& text, const std::vector<std::string>& sets = {}) {
  return parse_profile(text, "p.toml", kBase, with_required_keys(text, sets));
}

/// The InputError a text raises (fails the test if none).
InputError parse_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    parse(text, sets);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return InputError("", 0, "", "none");
}

using test::read_file;

const std::string kMinimal = "[system]\nn = 64\n";

TEST(Profile, IssueProfileParsesAsWritten) {
  const std::string path = test::source_dir() + "/profiles/lammps-reference.toml";
  const RunProfile p = load_profile(path);
  EXPECT_EQ(p.source, path);
  ASSERT_TRUE(p.lammps_data.has_value());
  EXPECT_FALSE(p.packing.has_value());
  // Relative to the profile's directory, not to the working directory.
  EXPECT_EQ(
      *p.lammps_data,
      (fs::absolute(test::source_dir()) / "profiles" / "start.data").lexically_normal().string());
  EXPECT_EQ(p.law.kn, 1.0);
  EXPECT_EQ(p.law.kt, 0.5);
  EXPECT_EQ(p.law.gamma_n, 1.0);
  EXPECT_EQ(p.law.gamma_t, 1.0);
  EXPECT_EQ(p.law.mu, 1.0);
  EXPECT_TRUE(p.law.tangential_damping);
  EXPECT_TRUE(p.law.mass_weighted_damping);
  EXPECT_EQ(p.dt, 0.05);
  EXPECT_EQ(p.inertia, InertiaShape::disc);
  EXPECT_EQ(p.rate, 1e-4);
  EXPECT_EQ(p.steps, 1000);
  ASSERT_TRUE(p.dump.has_value());
  EXPECT_EQ(p.dump->every, 250);
  EXPECT_EQ(fs::path(p.dump->file).filename(), "traj.dump");
  EXPECT_TRUE(fs::path(p.dump->file).is_absolute());
  const std::vector<std::string> cols = {"id", "type", "radius", "mass", "x",  "y",
                                         "vx", "vy",   "omegaz", "fx",   "fy", "tqz"};
  EXPECT_EQ(p.dump->columns, cols);
  EXPECT_FALSE(p.observables || p.checkpoint || p.final_data);
}

TEST(Profile, DefaultsOfAMinimalProfile) {
  const RunProfile p = parse(kMinimal);
  ASSERT_TRUE(p.packing.has_value());
  const PackingSpec d;
  EXPECT_EQ(p.packing->n, 64);
  EXPECT_EQ(p.packing->phi, d.phi);
  EXPECT_EQ(p.packing->size_ratio, d.size_ratio);
  EXPECT_EQ(p.packing->small_fraction, d.small_fraction);
  EXPECT_EQ(p.packing->small_radius, d.small_radius);
  EXPECT_EQ(p.packing->seed, d.seed);
  EXPECT_EQ(p.packing->aspect, d.aspect);
  const ContactLaw law;
  EXPECT_EQ(p.law.kn, law.kn);
  EXPECT_EQ(p.law.kt, law.kt);
  EXPECT_EQ(p.law.gamma_n, law.gamma_n);
  EXPECT_EQ(p.law.gamma_t, law.gamma_t);
  EXPECT_EQ(p.law.mu, law.mu);
  EXPECT_TRUE(p.law.tangential_damping);
  EXPECT_TRUE(p.law.mass_weighted_damping);
  EXPECT_EQ(p.dt, 0.05);
  EXPECT_EQ(p.inertia, InertiaShape::disc);
  EXPECT_EQ(p.rate, 0.0);
  EXPECT_EQ(p.skin, 0.2);
  EXPECT_EQ(p.sort_every, 20);
  EXPECT_EQ(p.steps, 0);
  EXPECT_EQ(p.threads, 0);
  EXPECT_FALSE(p.dump || p.observables || p.checkpoint || p.final_data);
  EXPECT_EQ(p.base_dir, kBase);
}

TEST(Profile, EveryKeyIsRead) {
  const RunProfile p = parse(R"(
[system]
n = 100
phi = 0.75
size_ratio = 1.2
small_fraction = 0.25
small_radius = 0.4
seed = 77
aspect = 2
[contact]
kn = 2
kt = 0.75
gamma_n = 0.5
gamma_t = 0.25
mu = 0.3
dampflag = 0
damping = "raw"
[integrate]
dt = 0.01
inertia = "sphere"
[shear]
rate = -3e-5
[neighbour]
skin = 0.3
near_skin = 0.07
sort_every = 0
[run]
steps = 1e3
threads = 2
[output.dump]
file = "sub/t.dump"
every = 10
columns = ["id", "x", "y"]
[output.observables]
file = "/abs/obs.csv"
every = 5
[output.checkpoint]
file = "c.bin"
every = 100
[output.data]
file = "../final.data"
)");
  EXPECT_EQ(p.packing->n, 100);
  EXPECT_EQ(p.packing->phi, 0.75);
  EXPECT_EQ(p.packing->size_ratio, 1.2);
  EXPECT_EQ(p.packing->small_fraction, 0.25);
  EXPECT_EQ(p.packing->small_radius, 0.4);
  EXPECT_EQ(p.packing->seed, 77u);
  EXPECT_EQ(p.packing->aspect, 2.0);
  EXPECT_EQ(p.law.kn, 2.0);  // an integer where a number is expected
  EXPECT_EQ(p.law.kt, 0.75);
  EXPECT_EQ(p.law.gamma_n, 0.5);
  EXPECT_EQ(p.law.gamma_t, 0.25);
  EXPECT_EQ(p.law.mu, 0.3);
  EXPECT_FALSE(p.law.tangential_damping);
  EXPECT_EQ(p.law.effective_gamma_t(), 0.0);
  EXPECT_FALSE(p.law.mass_weighted_damping);
  EXPECT_EQ(p.dt, 0.01);
  EXPECT_EQ(p.inertia, InertiaShape::sphere);
  EXPECT_EQ(p.rate, -3e-5);
  EXPECT_EQ(p.skin, 0.3);
  EXPECT_EQ(p.near_skin, 0.07);
  EXPECT_EQ(p.sort_every, 0);
  EXPECT_EQ(p.steps, 1000);  // an exactly integral float where an integer is expected
  EXPECT_EQ(p.threads, 2);
  EXPECT_EQ(p.dump->file, "/runs/base/sub/t.dump");
  EXPECT_EQ(p.dump->every, 10);
  EXPECT_EQ(p.dump->columns, (std::vector<std::string>{"id", "x", "y"}));
  EXPECT_EQ(p.observables->file, "/abs/obs.csv");
  EXPECT_EQ(p.observables->every, 5);
  EXPECT_EQ(p.checkpoint->file, "/runs/base/c.bin");
  EXPECT_EQ(p.checkpoint->every, 100);
  EXPECT_EQ(*p.final_data, "/runs/final.data");
}

TEST(Profile, LammpsDefaultResolution) {
  const RunProfile p = parse(kMinimal + R"(
[contact]
kn = 3.5
kt = "lammps-default"
gamma_n = 0.8
gamma_t = "lammps-default"
)");
  EXPECT_EQ(p.law.kt, ContactLaw::lammps_default_kt(3.5));
  EXPECT_DOUBLE_EQ(p.law.kt, 1.0);
  EXPECT_EQ(p.law.gamma_t, ContactLaw::lammps_default_gamma_t(0.8));
  EXPECT_DOUBLE_EQ(p.law.gamma_t, 0.4);
  // Resolution uses the final kn and gamma_n, overrides included.
  const RunProfile q = parse(kMinimal + "[contact]\nkt = \"lammps-default\"\n", {"contact.kn=7"});
  EXPECT_DOUBLE_EQ(q.law.kt, 2.0);
}

TEST(Profile, DumpColumnsDefaultToTheLammpsReferenceSet) {
  const RunProfile p = parse(kMinimal + "[output.dump]\nfile = \"a.dump\"\nevery = 3\n");
  EXPECT_EQ(p.dump->columns.size(), 12u);
  EXPECT_EQ(p.dump->columns.front(), "id");
  EXPECT_EQ(p.dump->columns.back(), "tqz");
}

TEST(Profile, Overrides) {
  const std::string text =
      "[system]\nlammps_data = \"start.data\"\n[shear]\nrate = 1e-4\n"
      "[output.dump]\nfile = \"t.dump\"\nevery = 250\n";
  const RunProfile p =
      parse(text, {"shear.rate=1e-5", "output.dump.every=100", "integrate.inertia=sphere",
                   "run.steps = 2e5", "output.data.file=final.data", "contact.kt=lammps-default"});
  EXPECT_EQ(p.rate, 1e-5);
  EXPECT_EQ(p.dump->every, 100);
  EXPECT_EQ(p.inertia, InertiaShape::sphere);  // a bare word is a string
  EXPECT_EQ(p.steps, 200000);
  ASSERT_TRUE(p.final_data.has_value());  // --set may create a section
  EXPECT_EQ(*p.final_data, "/runs/base/final.data");
  EXPECT_DOUBLE_EQ(p.law.kt, 2.0 / 7.0);
  // Both a TOML string and a bare word work for paths; relative to the profile.
  EXPECT_EQ(*parse(text, {"system.lammps_data=\"x.data\""}).lammps_data, "/runs/base/x.data");
  EXPECT_EQ(*parse(text, {"system.lammps_data=sub/x.data"}).lammps_data, "/runs/base/sub/x.data");
  // Overrides are applied in order; the last wins.
  EXPECT_EQ(parse(text, {"shear.rate=1", "shear.rate=2"}).rate, 2.0);
  // The text holds the final document.
  const RunProfile again = parse_profile(p.text, "again.toml", kBase);
  EXPECT_EQ(again.rate, 1e-5);
  EXPECT_EQ(again.dump->every, 100);
  EXPECT_EQ(again.steps, 200000);
  EXPECT_NE(p.text.find("[output.data]"), std::string::npos);
}

TEST(Profile, MalformedOverridesNameSetAndKey) {
  struct Case {
    std::string arg, key;
  };
  const std::vector<Case> cases = {
      {"shear.rate", "shear.rate"},        // no '='
      {"shear=1e-5", "shear"},             // no key inside a section
      {"shear.rate=", "shear.rate"},       // empty value
      {"shear..rate=1", "shear..rate"},    // empty segment
      {"she ar.rate=1", "she ar.rate"},    // not a bare key
      {"shear.rate.x=1", "shear.rate.x"},  // through a value
      {"=1", ""},
  };
  const std::string text = kMinimal + "[shear]\nrate = 1e-4\n";
  for (const Case& c : cases) {
    const InputError e = parse_error(text, {c.arg});
    EXPECT_EQ(e.file(), "--set") << c.arg;
    EXPECT_EQ(e.key(), c.key) << c.arg;
    EXPECT_NE(std::string(e.what()).find("--set"), std::string::npos) << e.what();
  }
}

TEST(Profile, BadOverrideValuesNameTheArgument) {
  const InputError e = parse_error(kMinimal, {"integrate.dt=fast"});
  EXPECT_EQ(e.file(), "--set integrate.dt=fast");
  EXPECT_EQ(e.key(), "integrate.dt");
  EXPECT_NE(std::string(e.what()).find("\"fast\""), std::string::npos) << e.what();
  const InputError u = parse_error(kMinimal, {"contact.kx=1"});
  EXPECT_EQ(u.file(), "--set contact.kx=1");
  EXPECT_EQ(u.key(), "contact.kx");
  EXPECT_NE(std::string(u.what()).find("did you mean 'kn'"), std::string::npos) << u.what();
  const InputError s = parse_error(kMinimal, {"contacts.kn=1"});
  EXPECT_EQ(s.key(), "contacts");
}

// Every error names the file, the line and the dotted key.
TEST(Profile, ErrorsNameFileLineAndKey) {
  struct Case {
    std::string text;
    int line;
    std::string key;
    std::string words;  ///< part of the message
  };
  const std::vector<Case> cases = {
      {"[system]\nn = 64\n[contact]\nkn_typo = 1\n", 4, "contact.kn_typo", "unknown key"},
      {"[system]\nn = 64\n\n[contacts]\nkn = 1\n", 4, "contacts", "unknown section"},
      {"steps = 3\n[system]\nn = 64\n", 1, "steps", "top-level"},
      {"[system]\nn = 64\n[output.dumps]\nfile = \"a\"\n", 3, "output.dumps", "unknown output"},
      {"[system]\nn = 64\n[output]\nfile = \"a\"\n", 4, "output.file", "unknown output"},
      {"[system]\nn = 64\n[integrate]\ndt = \"0.05\"\n", 4, "integrate.dt",
       "expected a number > 0"},
      {"[system]\nn = 64\n[integrate]\ndt = 0\n", 4, "integrate.dt", "> 0"},
      {"[system]\nn = 64\n[integrate]\ndt = -1e-3\n", 4, "integrate.dt", "> 0"},
      {"[system]\nn = 64\n[integrate]\ndt = inf\n", 4, "integrate.dt", "> 0"},
      {"[system]\nn = 64\n[integrate]\ninertia = \"cylinder\"\n", 4, "integrate.inertia",
       "\"disc\", \"sphere\""},
      {"[system]\nn = 64\n[contact]\nkn = 0\n", 4, "contact.kn", "> 0"},
      {"[system]\nn = 64\n[contact]\nkt = -1\n", 4, "contact.kt", "lammps-default"},
      {"[system]\nn = 64\n[contact]\nkt = \"default\"\n", 4, "contact.kt", "lammps-default"},
      {"[system]\nn = 64\n[contact]\ngamma_n = -1\n", 4, "contact.gamma_n", ">= 0"},
      {"[system]\nn = 64\n[contact]\ngamma_t = true\n", 4, "contact.gamma_t", "boolean"},
      {"[system]\nn = 64\n[contact]\nmu = -0.1\n", 4, "contact.mu", ">= 0"},
      {"[system]\nn = 64\n[contact]\ndampflag = 2\n", 4, "contact.dampflag", "0 or 1"},
      {"[system]\nn = 64\n[contact]\ndampflag = 1.0001\n", 4, "contact.dampflag", "0 or 1"},
      {"[system]\nn = 64\n[contact]\ndamping = \"linear\"\n", 4, "contact.damping",
       "mass-weighted"},
      {"[system]\nn = 64\n[shear]\nrate = nan\n", 4, "shear.rate", "finite"},
      {"[system]\nn = 64\n[shear]\nrate = \"fast\"\n", 4, "shear.rate", "finite"},
      {"[system]\nn = 64\n[neighbour]\nskin = 0\n", 4, "neighbour.skin", "> 0"},
      {"[system]\nn = 64\n[neighbour]\nsort_every = -1\n", 4, "neighbour.sort_every", ">= 0"},
      {"[system]\nn = 64\n[neighbour]\nnear_skin = -0.01\n", 4, "neighbour.near_skin",
       ">= 0"},
      {"[system]\nn = 64\n[neighbour]\nnear_skin = 0.2\n", 4, "neighbour.near_skin",
       "below neighbour.skin"},
      {"[system]\nn = 64\n[neighbour]\nskin = 0.04\n", 4, "neighbour.skin",
       "below neighbour.skin"},
      {"[system]\nn = 64\n[run]\nsteps = -100\n", 4, "run.steps", ">= 0"},
      {"[system]\nn = 64\n[run]\nsteps = 1.5\n", 4, "run.steps", "integer"},
      {"[system]\nn = 64\n[run]\nsteps = \"10\"\n", 4, "run.steps", "string"},
      {"[system]\nn = 64\n[run]\nthreads = -1\n", 4, "run.threads", "integer"},
      {"[system]\nn = 1\n", 2, "system.n", ">= 2"},
      {"[system]\nn = 64\nphi = 0.95\n", 3, "system.phi", "(0, 0.9)"},
      {"[system]\nn = 64\nphi = 0\n", 3, "system.phi", "(0, 0.9)"},
      {"[system]\nn = 64\nsize_ratio = 0.9\n", 3, "system.size_ratio", ">= 1"},
      {"[system]\nn = 64\nsmall_fraction = 1.5\n", 3, "system.small_fraction", "[0, 1]"},
      {"[system]\nn = 64\nsmall_radius = 0\n", 3, "system.small_radius", "> 0"},
      {"[system]\nn = 64\nseed = -1\n", 3, "system.seed", ">= 0"},
      {"[system]\nn = 64\naspect = 0\n", 3, "system.aspect", "> 0"},
      {"[system]\nlammps_data = 3\n", 2, "system.lammps_data", "string"},
      {"[system]\nlammps_data = \"\"\n", 2, "system.lammps_data", "non-empty"},
      {"[system]\nn = 64\nlammps_data = \"a.data\"\n", 3, "system.lammps_data", "system.n"},
      {"\n[system]\n", 2, "system", "either"},
      {"[contact]\nkn = 1\n", 0, "system", "missing section"},
      {"system = 3\n", 1, "system", "expected a section"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"a\"\nevery = 0\n", 5, "output.dump.every",
       ">= 1"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"a\"\n", 3, "output.dump.every", "missing key"},
      {"[system]\nn = 64\n[output.dump]\nevery = 4\n", 3, "output.dump.file", "missing key"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"a\"\nevery = 1\ncolumns = [\"id\",\n"
       "\"velocity\"]\n",
       7, "output.dump.columns", "velocity"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"a\"\nevery = 1\ncolumns = [\"x\", \"x\"]\n", 6,
       "output.dump.columns", "twice"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"a\"\nevery = 1\ncolumns = []\n", 6,
       "output.dump.columns", "non-empty"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"a\"\nevery = 1\ncolumns = \"id\"\n", 6,
       "output.dump.columns", "array"},
      {"[system]\nn = 64\n[output.observables]\nfile = \"o.csv\"\nevery = 1.5\n", 5,
       "output.observables.every", "integer"},
      {"[system]\nn = 64\n[output.checkpoint]\nfile = \"c\"\nevery = 0\n", 5,
       "output.checkpoint.every", ">= 1"},
      {"[system]\nn = 64\n[output.data]\nfile = 1\n", 4, "output.data.file", "string"},
      {"[system]\nn = 64\n[output.dump]\nfile = \"x\"\nevery = 1\n[output.observables]\n"
       "file = \"x\"\nevery = 1\n",
       7, "output.observables.file", "output.dump.file"},
      {"[system]\nlammps_data = \"x\"\n[output.data]\nfile = \"x\"\n", 4, "output.data.file",
       "system.lammps_data"},
  };
  for (const Case& c : cases) {
    const InputError e = parse_error(c.text);
    EXPECT_EQ(e.file(), "p.toml") << c.text;
    EXPECT_EQ(e.line(), c.line) << c.text << "\n" << e.what();
    EXPECT_EQ(e.key(), c.key) << c.text << "\n" << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find(c.words), std::string::npos) << c.text << "\n" << what;
    const std::string prefix = c.line > 0
                                   ? "p.toml:" + std::to_string(c.line) + ": key '" + c.key + "'"
                                   : "p.toml: key '" + c.key + "'";
    EXPECT_EQ(what.rfind(prefix, 0), 0u) << what;
  }
}

TEST(Profile, UnknownKeysAreReportedInLineOrderWithSuggestions) {
  const InputError e =
      parse_error("[system]\nn = 64\n[run]\nzzz = 1\nstep = 5\n[contact]\nmu_ = 1\n");
  EXPECT_EQ(e.line(), 4);
  EXPECT_EQ(e.key(), "run.zzz");
  const InputError s = parse_error("[system]\nn = 64\n[run]\nstep = 5\n");
  EXPECT_NE(std::string(s.what()).find("did you mean 'steps'"), std::string::npos) << s.what();
}

TEST(Profile, TomlSyntaxErrorsNameFileAndLine) {
  const InputError e = parse_error("[system]\nn = 64\n\n[shear]\nrate = = 1e-4\n");
  EXPECT_EQ(e.file(), "p.toml");
  EXPECT_EQ(e.line(), 5);
  EXPECT_NE(std::string(e.what()).find("syntax"), std::string::npos);
  const InputError d = parse_error("[system]\nn = 64\n[run]\nsteps = 1\n[run]\nthreads = 1\n");
  EXPECT_EQ(d.line(), 5);
}

TEST(Profile, IllFormedUtf8IsRefusedWithItsLine) {
  // toml11 3.7 reads past its buffer on a bad sequence inside a multi-line string (found by
  // tests/fuzz/fuzz_profile; under ASan a heap overflow): the text is checked first.
  const InputError ml = parse_error("[system]\nn = 64\n[run]\nsteps = '''\n\xC3\x28'''\n");
  EXPECT_EQ(ml.line(), 5);
  EXPECT_NE(std::string(ml.what()).find("not valid UTF-8"), std::string::npos) << ml.what();
  // Overlong form, surrogate, beyond U+10FFFF, truncated sequence, stray continuation byte.
  for (const char* bad :
       {"\xC0\xAF", "\xED\xA0\x80", "\xF4\x90\x80\x80", "\xE2\x82", "\x80"}) {
    const InputError e = parse_error(std::string("# ") + bad + "\n[system]\nn = 64\n");
    EXPECT_EQ(e.line(), 1) << e.what();
    EXPECT_NE(std::string(e.what()).find("byte 3 "), std::string::npos) << e.what();
  }
  // Well-formed multi-byte text passes: 2, 3 and 4 bytes (U+00E9, U+20AC, U+1F600).
  const RunProfile p = parse_profile("# \xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80\n[system]\nn = 64\n"
                                     "[shear]\nrate = 0\n[run]\nsteps = 0\n",
                                     "p.toml", ".");
  EXPECT_EQ(p.packing->n, 64);
}

TEST(Profile, DeepNestingIsRefusedBeforeTheParserRecurses) {
  // toml11 recurses once per '[': thousands of them overflowed the stack (found by
  // tests/fuzz/fuzz_profile). Refused with the line; brackets in strings and comments and
  // the shipped forms (arrays, inline tables, table headers) do not count as nesting.
  const std::string deep = "[system]\nn = 64\n[output.dump]\ncolumns = " +
                           std::string(100000, '[') + std::string(100000, ']') + "\n";
  const InputError e = parse_error(deep);
  EXPECT_EQ(e.line(), 4);
  EXPECT_NE(std::string(e.what()).find("nested deeper than 32"), std::string::npos) << e.what();
  const std::string brackets_in_text = "# [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\n[system]\n"
                                       "n = 64 # {{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{{\n"
                                       "[output.dump]\nfile = \"[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[.dump\"\n"
                                       "columns = ['x', \"\"\"y\"\"\", '''\n[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[''']\n";
  const InputError c = parse_error(brackets_in_text);  // the column name is refused, not the nesting
  EXPECT_EQ(std::string(c.what()).find("nested"), std::string::npos) << c.what();
}

TEST(Profile, LongBinaryIntegersAreRefusedBeforeTheParserOverflows) {
  // toml11 doubles a signed place value per binary digit: 64 digits overflow it (undefined
  // behaviour; found by tests/fuzz/fuzz_profile).
  const InputError e = parse_error("[system]\nn = 0b" + std::string(90, '1') + "\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_NE(std::string(e.what()).find("binary integer with 90 digits"), std::string::npos)
      << e.what();
  // Short binary integers, and "0b" inside keys or strings, are left to the parser.
  EXPECT_EQ(parse("[system]\nn = 0b1000000\n").packing->n, 64);
  const InputError k = parse_error("[system]\nn0b" + std::string(90, '1') + " = 3\n");
  EXPECT_NE(std::string(k.what()).find("unknown key"), std::string::npos) << k.what();
}

TEST(Profile, LoadProfileErrors) {
  try {
    load_profile("/nonexistent/dir/p.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/dir/p.toml");
  }
  const std::string dir = test::make_temp_dir("profile-load");
  { std::ofstream(dir + "/bad.toml") << "[system]\nn = 64\n[integrate]\ndt = 0\n"; }
  try {
    load_profile(dir + "/bad.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir + "/bad.toml");
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.key(), "integrate.dt");
  }
}

TEST(Profile, RelativePathsResolveAgainstTheProfileDirectory) {
  const std::string dir = test::make_temp_dir("profile-paths");
  fs::create_directories(dir + "/run");
  {
    std::ofstream(dir + "/run/p.toml")
        << "[system]\nlammps_data = \"../in/start.data\"\n[output.dump]\nfile = \"t.dump\"\n"
           "every = 1\n[shear]\nrate = 0\n[run]\nsteps = 0\n";
  }
  const RunProfile p = load_profile(dir + "/run/p.toml");
  EXPECT_EQ(*p.lammps_data, (fs::path(dir) / "in" / "start.data").lexically_normal().string());
  EXPECT_EQ(p.dump->file, (fs::path(dir) / "run" / "t.dump").lexically_normal().string());
  EXPECT_EQ(p.base_dir, (fs::path(dir) / "run").lexically_normal().string());
}

TEST(Profile, CanonicalTextRoundTrips) {
  const std::string text = R"(# comment
[shear]
rate = 1.2345678901234567e-5   # exact double
[system]
n = 64
[contact]
kt = "lammps-default"
kn = 0.30000000000000004
[output.dump]
columns = ["id", "x"]
every = 7
file = "a \"quoted\" name.dump"
)";
  const RunProfile p = parse(text);
  // Sections in schema order, comments gone.
  EXPECT_LT(p.text.find("[system]"), p.text.find("[contact]"));
  EXPECT_LT(p.text.find("[contact]"), p.text.find("[shear]"));
  EXPECT_EQ(p.text.find("comment"), std::string::npos);
  const RunProfile q = parse_profile(p.text, "q.toml", kBase);
  EXPECT_EQ(q.text, p.text);
  EXPECT_EQ(q.rate, 1.2345678901234567e-5);
  EXPECT_EQ(q.law.kn, 0.30000000000000004);
  EXPECT_EQ(q.law.kt, p.law.kt);
  EXPECT_EQ(q.dump->file, p.dump->file);
  EXPECT_EQ(q.dump->columns, p.dump->columns);
  // The unresolved document is kept: "lammps-default" stays a string.
  EXPECT_NE(p.text.find("kt = \"lammps-default\""), std::string::npos);
  // Integral floats stay floats.
  EXPECT_NE(parse(kMinimal + "[contact]\nkn = 2.0\n").text.find("kn = 2.0"), std::string::npos);
}

TEST(Profile, ResolvedProfileIsAnEquivalentProfile) {
  const RunProfile p = parse(kMinimal + R"(
[contact]
kt = "lammps-default"
gamma_t = "lammps-default"
dampflag = 0
[integrate]
inertia = "sphere"
[shear]
rate = 3e-5
[output.dump]
file = "t.dump"
every = 5
[output.observables]
file = "o.csv"
every = 5
[output.checkpoint]
file = "c.bin"
every = 50
[output.data]
file = "f.data"
)");
  const RunProfile q = parse_profile(resolved_profile_toml(p), "r.toml", "/elsewhere");
  EXPECT_EQ(q.packing->n, p.packing->n);
  EXPECT_EQ(q.packing->phi, p.packing->phi);
  EXPECT_EQ(q.packing->seed, p.packing->seed);
  EXPECT_EQ(q.law.kt, p.law.kt);
  EXPECT_EQ(q.law.gamma_t, p.law.gamma_t);
  EXPECT_EQ(q.law.tangential_damping, p.law.tangential_damping);
  EXPECT_EQ(q.inertia, p.inertia);
  EXPECT_EQ(q.rate, p.rate);
  EXPECT_EQ(q.steps, p.steps);
  EXPECT_EQ(q.dump->file, p.dump->file);  // absolute: independent of the new base directory
  EXPECT_EQ(q.dump->columns, p.dump->columns);
  EXPECT_EQ(q.observables->file, p.observables->file);
  EXPECT_EQ(q.checkpoint->every, p.checkpoint->every);
  EXPECT_EQ(*q.final_data, *p.final_data);
}

TEST(Profile, StripAndParticleOutputs) {
  const RunProfile p = parse(kMinimal + R"(
[output.strips]
file = "s.csv"
every = 100
[output.particles]
file = "p.txt"
every = 1e3
)");
  ASSERT_TRUE(p.strips && p.particles);
  EXPECT_EQ(p.strips->file, kBase + "/s.csv");
  EXPECT_EQ(p.strips->every, 100);
  EXPECT_TRUE(p.strips->width_in_radii);  // default 2R: the paper's 1.4 for R = 0.7
  EXPECT_EQ(p.strips->target_width(0.7), 1.4);
  EXPECT_EQ(p.particles->file, kBase + "/p.txt");
  EXPECT_EQ(p.particles->every, 1000);
  const RunProfile four =
      parse(kMinimal + "[output.strips]\nfile = \"s\"\nevery = 1\nwidth = \"4R\"\n");
  EXPECT_EQ(four.strips->target_width(0.7), 2.8);
  const RunProfile numeric =
      parse(kMinimal + "[output.strips]\nfile = \"s\"\nevery = 1\nwidth = 2\n");
  EXPECT_FALSE(numeric.strips->width_in_radii);
  EXPECT_EQ(numeric.strips->target_width(0.7), 2.0);
  // The resolved profile names them and is an equivalent profile.
  for (const RunProfile* r : {&p, &four, &numeric}) {
    const RunProfile q = parse_profile(resolved_profile_toml(*r), "r.toml", "/elsewhere");
    EXPECT_EQ(q.strips->file, r->strips->file);
    EXPECT_EQ(q.strips->every, r->strips->every);
    EXPECT_EQ(q.strips->width, r->strips->width);
    EXPECT_EQ(q.strips->width_in_radii, r->strips->width_in_radii);
  }
  EXPECT_NE(resolved_profile_toml(four).find(
                "[output.strips]\nfile = \"/runs/base/s\"\nevery = 1\nwidth = \"4R\"\n"),
            std::string::npos);
  EXPECT_NE(resolved_profile_toml(p).find(
                "[output.particles]\nfile = \"/runs/base/p.txt\"\nevery = 1000\n"),
            std::string::npos);
  // A resume compares them like every other key.
  EXPECT_EQ(profile_differences(p.text, "a", four.text, "b", {}),
            (std::vector<std::string>{"output.particles.every", "output.particles.file",
                                      "output.strips.every", "output.strips.file",
                                      "output.strips.width"}));
  EXPECT_EQ(profile_differences(
                four.text, "a",
                parse(kMinimal + "[output.strips]\nfile = \"s\"\nevery = 1\nwidth = 2.8\n").text,
                "b", {}),
            (std::vector<std::string>{"output.strips.width"}));

  struct Case {
    std::string text;
    int line;
    std::string key;
    std::string words;
  };
  const std::string head = kMinimal + "[output.strips]\nfile = \"s\"\nevery = 5\n";
  const std::vector<Case> cases = {
      {head + "width = 0\n", 6, "output.strips.width", "a width > 0"},
      {head + "width = -1.4\n", 6, "output.strips.width", "a width > 0"},
      {head + "width = \"R\"\n", 6, "output.strips.width", "\"2R\""},
      {head + "width = \"4 R\"\n", 6, "output.strips.width", "\"4 R\""},
      {head + "width = \" 4R\"\n", 6, "output.strips.width", "\" 4R\""},
      {head + "width = \"-2R\"\n", 6, "output.strips.width", "a width > 0"},
      {head + "width = \"nanR\"\n", 6, "output.strips.width", "a width > 0"},
      {head + "width = true\n", 6, "output.strips.width", "boolean"},
      {head + "widht = 1.4\n", 6, "output.strips.widht", "did you mean 'width'"},
      {kMinimal + "[output.strips]\nfile = \"s\"\nevery = 0\n", 5, "output.strips.every", ">= 1"},
      {kMinimal + "[output.strips]\nevery = 5\n", 3, "output.strips.file", "missing key"},
      {kMinimal + "[output.particles]\nfile = \"p\"\nevery = 2.5\n", 5, "output.particles.every",
       "2.5"},
      {kMinimal + "[output.particles]\nfile = 3\nevery = 2\n", 4, "output.particles.file",
       "file name"},
      {kMinimal + "[output.particles]\nfile = \"p\"\nevery = 2\nwidth = 1\n", 6,
       "output.particles.width", "unknown key"},
      {kMinimal + "[output.particle]\nfile = \"p\"\n", 3, "output.particle",
       "did you mean 'particles'"},
      {kMinimal + "[output.strips]\nfile = \"s\"\nevery = 5\n[output.particles]\nfile = "
                  "\"s\"\nevery = 5\n",
       7, "output.particles.file", "output.strips.file"},
  };
  for (const Case& c : cases) {
    const InputError e = parse_error(c.text);
    EXPECT_EQ(e.file(), "p.toml") << c.text;
    EXPECT_EQ(e.line(), c.line) << c.text << e.what();
    EXPECT_EQ(e.key(), c.key) << c.text << e.what();
    EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << c.text << e.what();
  }
}

TEST(Profile, Differences) {
  const RunProfile a = parse(kMinimal + "[shear]\nrate = 1e-4\n[run]\nsteps = 10\nthreads = 1\n");
  const RunProfile b = parse(kMinimal + "[shear]\nrate = 1e-4\n[run]\nsteps = 20\n");
  EXPECT_TRUE(profile_differences(a.text, "a", b.text, "b", {"run.steps", "run.threads"}).empty());
  EXPECT_EQ(profile_differences(a.text, "a", b.text, "b", {}),
            (std::vector<std::string>{"run.steps", "run.threads"}));
  const RunProfile c = parse(kMinimal + "[shear]\nrate = 2e-4\n[run]\nsteps = 20\n");
  EXPECT_EQ(profile_differences(a.text, "a", c.text, "c", {"run.steps", "run.threads"}),
            (std::vector<std::string>{"shear.rate"}));
  // 1 and 1.0 are the same value.
  EXPECT_TRUE(
      profile_differences("[contact]\nkn = 1\n", "a", "[contact]\nkn = 1.0\n", "b", {}).empty());
  EXPECT_THROW(profile_differences("x = = 1", "a", "", "b", {}), InputError);
}

TEST(Profile, ProfileErrorLocatesKeys) {
  const RunProfile p =
      parse("[system]\nn = 64\n\n[output.dump]\nfile = \"t.dump\"\nevery = 2\n", {"run.steps=5"});
  const InputError a = profile_error(p, "output.dump.file", "x");
  EXPECT_EQ(a.file(), "p.toml");
  EXPECT_EQ(a.line(), 5);
  EXPECT_EQ(a.key(), "output.dump.file");
  const InputError b = profile_error(p, "output.dump.columns", "x");  // not given: its section
  EXPECT_EQ(b.line(), 4);
  const InputError c = profile_error(p, "run.steps", "x");
  EXPECT_EQ(c.file(), "--set run.steps=5");
  const InputError d = profile_error(p, "neighbour.skin", "x");  // neither key nor section
  EXPECT_EQ(d.file(), "p.toml");
  EXPECT_EQ(d.line(), 0);
}

TEST(Profile, EmbeddedDefaultMatchesProfilesDefaultToml) {
  EXPECT_EQ(read_file(test::source_dir() + "/profiles/default.toml"), embedded_default_profile());
  const RunProfile p = parse_profile(embedded_default_profile(), kEmbeddedProfileName, "/cwd");
  ASSERT_TRUE(p.packing.has_value());
  EXPECT_EQ(p.packing->n, 1024);
  EXPECT_EQ(p.law.kn, 1.0);
  EXPECT_EQ(p.law.kt, 0.5);
  EXPECT_EQ(p.law.gamma_n, 1.0);
  EXPECT_EQ(p.law.gamma_t, 1.0);
  EXPECT_EQ(p.law.mu, 1.0);
  EXPECT_TRUE(p.law.tangential_damping);
  EXPECT_EQ(p.dt, 0.05);
  EXPECT_EQ(p.rate, 1e-4);
  ASSERT_TRUE(p.dump && p.observables);
  // Outputs of the embedded profile land in the working directory.
  EXPECT_EQ(fs::path(p.dump->file).parent_path(), "/cwd");
  EXPECT_EQ(fs::path(p.observables->file).parent_path(), "/cwd");
}

TEST(Profile, ShippedProfilesParse) {
  for (const auto& entry : fs::directory_iterator(test::source_dir() + "/profiles")) {
    if (entry.path().extension() != ".toml") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW(load_profile(entry.path().string()));
  }
  const RunProfile big = load_profile(test::source_dir() + "/profiles/paper-n16384.toml");
  EXPECT_EQ(big.packing->n, 16384);
  EXPECT_EQ(big.packing->phi, 0.81);
  EXPECT_EQ(big.rate, 1e-4);
  EXPECT_EQ(big.law.kt, 0.5);
}

}  // namespace
}  // namespace dstmd
