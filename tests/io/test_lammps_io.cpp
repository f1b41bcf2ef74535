// LAMMPS data files and dumps: round trips, LAMMPS conventions, and every malformed input
// rejected with the file and line named.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <dstmd/core/input_error.hpp>
#include <dstmd/io/lammps_data.hpp>
#include <dstmd/io/lammps_dump.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

std::string reference_file(const std::string& name) {
  return test::shared_reference_dir() + "/lammps-paper-params/" + name;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// A bidisperse state inside [0, lx) x [0, ly) with shuffled, gappy ids and every field set.
Particles random_state(std::size_t n, double lx, double ly, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles p;
  p.resize(n);
  std::vector<std::int64_t> ids(n);
  for (std::size_t a = 0; a < n; ++a) ids[a] = static_cast<std::int64_t>(3 * a + 7);
  std::shuffle(ids.begin(), ids.end(), rng);
  for (std::size_t a = 0; a < n; ++a) {
    const bool large = u(rng) < 0.5;
    p.id[a] = ids[a];
    p.type[a] = large ? 2 : 1;
    p.radius[a] = large ? 0.7 : 0.5;
    p.mass[a] = M_PI * p.radius[a] * p.radius[a];
    p.x[a] = lx * u(rng);
    p.y[a] = ly * u(rng);
    p.vx[a] = 1e-3 * (u(rng) - 0.5);
    p.vy[a] = 1e-3 * (u(rng) - 0.5);
    p.omega[a] = 1e-2 * (u(rng) - 0.5);
  }
  return p;
}

void expect_same_particles(const Particles& a, const Particles& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a.id[k], b.id[k]);
    EXPECT_EQ(a.type[k], b.type[k]);
    for (const auto member : {&Particles::radius, &Particles::mass, &Particles::x, &Particles::y,
                              &Particles::vx, &Particles::vy, &Particles::omega})
      EXPECT_TRUE(same_bits((a.*member)[k], (b.*member)[k]))
          << "id " << a.id[k] << ": " << (a.*member)[k] << " vs " << (b.*member)[k];
  }
}

class LammpsIo : public ::testing::Test {
 protected:
  std::string dir_ = test::make_temp_dir("lammps-io");
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  void TearDown() override { std::filesystem::remove_all(dir_); }
};

// ---------------------------------------------------------------------------------------
// Data files.

TEST_F(LammpsIo, DataRoundTripIsBitwise) {
  const double lx = 21.3, ly = 17.9, rate = 1e-4, dt = 0.05;
  const Particles p = random_state(257, lx, ly, 1);
  const LeesEdwardsBox box(lx, ly, rate, dt, 0.0, 0);
  const double offset = 3.25;
  write_lammps_data(path("state.data"), p, box, offset, 123456789012LL, false);
  const LammpsData d = read_lammps_data(path("state.data"));
  expect_same_particles(p, d.particles);
  EXPECT_EQ(d.lx, lx);
  EXPECT_EQ(d.ly, ly);
  EXPECT_EQ(d.xlo, 0.0);
  EXPECT_EQ(d.ylo, 0.0);
  EXPECT_EQ(d.tilt, offset);
  EXPECT_EQ(d.timestep, 123456789012LL);
  EXPECT_TRUE(d.has_velocities);
}

TEST_F(LammpsIo, ReferenceStartDataRoundTripsBitwise) {
  const LammpsData ref = read_lammps_data(reference_file("start.data"));
  const LeesEdwardsBox box(ref.lx, ref.ly, 1e-4, 0.05, ref.tilt, ref.timestep);
  write_lammps_data(path("again.data"), ref.particles, box, ref.tilt, ref.timestep, false);
  expect_same_particles(ref.particles, read_lammps_data(path("again.data")).particles);
}

TEST_F(LammpsIo, DensityReproducesMassesMadeFromDensities) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.1, 3.0);
  for (int k = 0; k < 10000; ++k) {
    const double diameter = u(rng), density = u(rng);
    const double m = sphere_mass_from_density(density, diameter);
    EXPECT_EQ(sphere_mass_from_density(sphere_density_for_mass(m, diameter), diameter), m);
  }
}

TEST_F(LammpsIo, StartDataHeaderAndVelocities) {
  const LammpsData d = read_lammps_data(reference_file("start.data"));
  EXPECT_EQ(d.particles.size(), 1024u);
  EXPECT_EQ(d.lx, 38.335);
  EXPECT_EQ(d.ly, 38.335);
  EXPECT_EQ(d.tilt, 0.0);
  EXPECT_EQ(d.timestep, 0);
  EXPECT_TRUE(d.has_velocities);
  // Atom 1: "1 1 1 1.5 12.647932743950957 8.555786767246056 0 0 0 0" and
  // "1 0.0009389234168961016 -4.690913300236543e-05 0 0 0 0.00020945252026339557".
  EXPECT_EQ(d.particles.id[0], 1);
  EXPECT_EQ(d.particles.radius[0], 0.5);
  EXPECT_EQ(d.particles.x[0], 12.647932743950957);
  EXPECT_EQ(d.particles.y[0], 8.555786767246056);
  EXPECT_EQ(d.particles.vx[0], 0.0009389234168961016);
  EXPECT_EQ(d.particles.vy[0], -4.690913300236543e-05);
  EXPECT_EQ(d.particles.omega[0], 0.00020945252026339557);
}

TEST_F(LammpsIo, MassesEqualTheReferenceDumpBitwise) {
  // LAMMPS computed the dump's mass column from start.data's densities.
  const LammpsData d = read_lammps_data(reference_file("start.data"));
  const DumpFrame f = read_lammps_dump(reference_file("traj.dump")).front();
  std::map<std::int64_t, std::size_t> row;
  for (std::size_t r = 0; r < f.values.at("id").size(); ++r)
    row[static_cast<std::int64_t>(f.values.at("id")[r])] = r;
  for (std::size_t a = 0; a < d.particles.size(); ++a) {
    const std::size_t r = row.at(d.particles.id[a]);
    EXPECT_TRUE(same_bits(d.particles.mass[a], f.values.at("mass")[r])) << d.particles.id[a];
    EXPECT_TRUE(same_bits(d.particles.radius[a], f.values.at("radius")[r]));
    EXPECT_EQ(d.particles.type[a], f.values.at("type")[r]);
  }
}

TEST_F(LammpsIo, TiltIsReadAndFoldedIntoHalfBoxWhenWritten) {
  const Particles p = random_state(10, 10.0, 8.0, 2);
  const LeesEdwardsBox box(10.0, 8.0, 0.0, 0.05);
  write_lammps_data(path("t.data"), p, box, 8.5, 0, false);  // LAMMPS wants |xy| <= Lx/2
  EXPECT_NE(slurp(path("t.data")).find("\n-1.5 0 0 xy xz yz\n"), std::string::npos);
  const LammpsData d = read_lammps_data(path("t.data"));
  EXPECT_EQ(d.tilt, -1.5);
  expect_same_particles(p, d.particles);
}

const char* kSmallHeader =
    "title line, timestep = 40\n\n"
    "3 atoms\n2 atom types\n\n"
    "-1 9 xlo xhi\n2 10 ylo yhi\n-0.5 0.5 zlo zhi\n0.75 0 0 xy xz yz\n\n";

TEST_F(LammpsIo, ImageFlagsAreKeptButNotApplied) {
  // See lammps_data.hpp: applying iy would need vx shifted by iy rate Ly (remap v).
  write_text(path("img.data"), std::string(kSmallHeader) +
                                   "Atoms # sphere\n\n"
                                   "1 1 1 1.5 0 3 0 1 -1 0\n"
                                   "2 2 1.4 1 4 5 0 0 2 0\n"
                                   "3 1 1 1.5 8 9 0\n");
  const LammpsData d = read_lammps_data(path("img.data"));
  EXPECT_EQ(d.timestep, 40);
  EXPECT_EQ(d.lx, 10.0);
  EXPECT_EQ(d.ly, 8.0);
  EXPECT_EQ(d.tilt, 0.75);
  EXPECT_FALSE(d.has_velocities);
  const Particles& p = d.particles;
  EXPECT_EQ(p.x[0], 1.0);  // relative to xlo = -1
  EXPECT_EQ(p.y[0], 1.0);  // relative to ylo = 2
  EXPECT_EQ(p.x[1], 5.0);
  EXPECT_EQ(p.y[1], 3.0);
  EXPECT_EQ(d.image_x, (std::vector<std::int32_t>{1, 0, 0}));
  EXPECT_EQ(d.image_y, (std::vector<std::int32_t>{-1, 2, 0}));
  EXPECT_EQ(p.vx[0], 0.0);
  // Mass in LAMMPS's operation order: density * (4 pi / 3 * r r r).
  EXPECT_EQ(p.mass[1], 1.0 * (4.0 * M_PI / 3.0 * 0.7 * 0.7 * 0.7));
}

TEST_F(LammpsIo, AtomOutsideTheBoxInYIsMappedLikeReadData) {
  // LAMMPS's read_data puts it back into the box along the tilted image vector
  // (y - Ly, x - xy) and leaves its velocity alone.
  write_text(path("out.data"), std::string(kSmallHeader) +
                                   "Velocities\n\n"
                                   "1 0.5 0 0 0 0 0\n2 0.25 0 0 0 0 0\n3 0 0 0 0 0 0\n\n"
                                   "Atoms # sphere\n\n"
                                   "1 1 1 1.5 3 10.5 0\n"  // y - ylo = 8.5 >= Ly
                                   "2 1 1 1.5 3 1.5 0\n"   // y - ylo = -0.5 < 0
                                   "3 1 1 1.5 3 4 0\n");
  const LammpsData d = read_lammps_data(path("out.data"));
  const Particles& p = d.particles;
  EXPECT_EQ(p.y[0], 0.5);
  EXPECT_EQ(p.x[0], 4.0 - 0.75);
  EXPECT_EQ(p.vx[0], 0.5);
  EXPECT_EQ(p.y[1], 7.5);
  EXPECT_EQ(p.x[1], 4.0 + 0.75);
  EXPECT_EQ(p.vx[1], 0.25);
}

TEST_F(LammpsIo, WriterPutsEscapedParticlesIntoTheCellWithThePreviousStepsOffset) {
  // Between list builds a particle may sit above the cell. Its image in the cell, taken
  // in the geometry of the previous step s - rate Ly dt, is the state the engine would
  // wrap it to at its next build (see lammps_data.hpp).
  Particles p = test::make_particles(2, 0.5);
  const double lx = 10.0, ly = 8.0, rate = 1e-2, dt = 0.1, s = 2.0;
  const LeesEdwardsBox box(lx, ly, rate, dt);
  p.x[0] = 3.0;
  p.y[0] = ly + 0.25;
  p.vx[0] = 0.1;
  p.x[1] = 4.0;
  p.y[1] = -0.25;
  p.vx[1] = -0.1;
  write_lammps_data(path("esc.data"), p, box, s, 0, false);
  const LammpsData d = read_lammps_data(path("esc.data"));
  const double previous = s - rate * ly * dt;
  EXPECT_DOUBLE_EQ(d.particles.y[0], 0.25);
  EXPECT_DOUBLE_EQ(d.particles.x[0], 3.0 - previous);
  EXPECT_DOUBLE_EQ(d.particles.vx[0], 0.1 - rate * ly);
  EXPECT_DOUBLE_EQ(d.particles.y[1], ly - 0.25);
  EXPECT_DOUBLE_EQ(d.particles.x[1], 4.0 + previous);
  EXPECT_DOUBLE_EQ(d.particles.vx[1], -0.1 + rate * ly);
}

TEST_F(LammpsIo, SectionsInAnyOrderAndMassesSkipped) {
  write_text(path("order.data"),
             "LAMMPS data file\n\n2 atoms\n1 atom types\n0 4 xlo xhi\n0 4 ylo yhi\n\n"
             "Velocities\n\n2 0.2 0.3 0 0 0 0.4\n1 0.1 0 0 0 0 0\n\n"
             "Masses\n\n1 99\n\n"
             "Atoms # sphere\n\n2 1 1 1.5 1 1 0\n1 1 1 1.5 3 3 0 # comment\n");
  const LammpsData d = read_lammps_data(path("order.data"));
  ASSERT_EQ(d.particles.size(), 2u);
  EXPECT_EQ(d.particles.id[0], 2);
  EXPECT_EQ(d.particles.vx[0], 0.2);
  EXPECT_EQ(d.particles.vy[0], 0.3);
  EXPECT_EQ(d.particles.omega[0], 0.4);
  EXPECT_EQ(d.particles.vx[1], 0.1);
  EXPECT_EQ(d.tilt, 0.0);
}

TEST_F(LammpsIo, ExistingDataFileIsNotOverwritten) {
  write_text(path("keep.data"), "precious\n");
  const Particles p = random_state(5, 5.0, 5.0, 3);
  const LeesEdwardsBox box(5.0, 5.0, 0.0, 0.05);
  EXPECT_THROW(write_lammps_data(path("keep.data"), p, box, 0.0, 0, false), InputError);
  EXPECT_EQ(slurp(path("keep.data")), "precious\n");
  write_lammps_data(path("keep.data"), p, box, 0.0, 0, true);
  expect_same_particles(p, read_lammps_data(path("keep.data")).particles);
}

// ---------------------------------------------------------------------------------------
// Malformed data files: InputError naming the file and the line.

struct Malformed {
  const char* name;
  std::string text;
  int line;              // the line the error must name
  const char* mentions;  // a phrase the message must contain
};

const std::string kHead = "bad file\n\n2 atoms\n1 atom types\n0 5 xlo xhi\n0 5 ylo yhi\n\n";
// Lines 1-7 are kHead; "Atoms" is line 8, its first entry line 10.
const std::string kAtoms = "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n2 1 1 1.5 2 2 0\n";

void PrintTo(const Malformed& m, std::ostream* os) { *os << m.name; }

std::vector<Malformed> malformed_cases() {
  return {
      {"missing_atom_count", "bad file\n\n1 atom types\n0 5 xlo xhi\n0 5 ylo yhi\n\n" + kAtoms, 7,
       "N atoms"},
      {"missing_box_line", "bad file\n\n2 atoms\n1 atom types\n0 5 xlo xhi\n\n" + kAtoms, 7,
       "ylo yhi"},
      {"wrong_column_count", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n2 1 1 1.5 2 2\n", 11,
       "found 6"},
      {"non_numeric_field", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n2 1 1 1.5 abc 2 0\n", 11,
       "'abc'"},
      {"non_numeric_id", kHead + "Atoms # sphere\n\n1.5 1 1 1.5 1 1 0\n2 1 1 1.5 2 2 0\n", 10,
       "integer"},
      {"id_beyond_history_keys",
       kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n4294967295 1 1 1.5 2 2 0\n", 11,
       "atom id in 1..4294967294"},
      {"duplicate_id", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n1 1 1 1.5 2 2 0\n", 11,
       "duplicate atom id 1"},
      {"fewer_atoms_than_declared", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n", 10,
       "expected 2 lines, found 1"},
      {"more_atoms_than_declared", kHead + kAtoms + "3 1 1 1.5 3 3 0\n", 12, "found more"},
      {"negative_diameter", kHead + "Atoms # sphere\n\n1 1 -1 1.5 1 1 0\n2 1 1 1.5 2 2 0\n", 10,
       "positive diameter"},
      {"zero_density", kHead + "Atoms # sphere\n\n1 1 1 0 1 1 0\n2 1 1 1.5 2 2 0\n", 10,
       "positive density"},
      {"type_out_of_range", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0\n2 3 1 1.5 2 2 0\n", 11,
       "atom type in 1..1"},
      {"nonzero_z", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 1 0.1\n2 1 1 1.5 2 2 0\n", 10, "z = 0"},
      {"far_outside_in_y", kHead + "Atoms # sphere\n\n1 1 1 1.5 1 11 0\n2 1 1 1.5 2 2 0\n", 10,
       "more than one box length"},
      {"other_atom_style", kHead + "Atoms # atomic\n\n1 1 1 1\n2 1 2 2\n", 8, "sphere"},
      {"velocity_for_unknown_id", kHead + kAtoms + "\nVelocities\n\n1 0 0 0 0 0 0\n7 0 0 0 0 0 0\n",
       16, "atom id 7, which is not in Atoms"},
      {"duplicate_velocity", kHead + kAtoms + "\nVelocities\n\n1 0 0 0 0 0 0\n1 0 0 0 0 0 0\n", 16,
       "duplicate velocity"},
      {"velocity_column_count", kHead + kAtoms + "\nVelocities\n\n1 0 0 0 0 0\n2 0 0 0 0 0 0\n", 15,
       "found 6"},
      {"velocity_out_of_plane", kHead + kAtoms + "\nVelocities\n\n1 0 0 0.5 0 0 0\n2 0 0 0 0 0 0\n",
       15, "vz = wx = wy = 0"},
      {"bonds_section", kHead + kAtoms + "\nBonds\n\n1 1 1 2\n", 13, "not supported"},
      {"nonzero_bond_count",
       "bad file\n\n2 atoms\n1 atom types\n3 bonds\n0 5 xlo xhi\n0 5 ylo yhi\n\n" + kAtoms, 5,
       "no bonds"},
      {"garbage_header_line",
       "bad file\n\n2 atoms\nhello world\n0 5 xlo xhi\n0 5 ylo yhi\n\n" + kAtoms, 4,
       "'hello world'"},
      {"no_atoms_section", kHead + "Velocities\n\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n", 8,
       "no Atoms section"},
      {"inverted_box", "bad file\n\n2 atoms\n1 atom types\n5 0 xlo xhi\n0 5 ylo yhi\n\n" + kAtoms,
       8, "xhi > xlo"},
      {"infinite_coordinate", kHead + "Atoms # sphere\n\n1 1 1 1.5 inf 1 0\n2 1 1 1.5 2 2 0\n", 10,
       "finite number"},
  };
}

class MalformedData : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedData, ThrowsInputErrorNamingFileAndLine) {
  const Malformed& m = GetParam();
  const std::string dir = test::make_temp_dir("lammps-bad");
  const std::string file = dir + "/" + m.name + ".data";
  write_text(file, m.text);
  try {
    read_lammps_data(file);
    ADD_FAILURE() << "no exception for " << m.name;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file);
    EXPECT_EQ(e.line(), m.line) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find(file + ":" + std::to_string(m.line) + ":"), std::string::npos) << what;
    EXPECT_NE(what.find(m.mentions), std::string::npos) << what;
  }
  std::filesystem::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Cases, MalformedData, ::testing::ValuesIn(malformed_cases()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST_F(LammpsIo, MissingFileIsAnInputError) {
  EXPECT_THROW(read_lammps_data(path("does-not-exist.data")), InputError);
  EXPECT_THROW(read_lammps_dump(path("does-not-exist.dump")), InputError);
}

// ---------------------------------------------------------------------------------------
// Dumps.

const std::vector<std::string> kReferenceColumns = {"id", "type", "radius", "mass", "x",  "y",
                                                    "vx", "vy",   "omegaz", "fx",   "fy", "tqz"};

/// The state of a reference dump frame, in shuffled order (the writer must sort by id).
Particles particles_of(const DumpFrame& f) {
  const std::size_t n = f.values.at("id").size();
  Particles p;
  p.resize(n);
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t a = (r * 389) % n;  // a permutation for n = 1024
    p.id[a] = static_cast<std::int64_t>(f.values.at("id")[r]);
    p.type[a] = static_cast<std::int32_t>(f.values.at("type")[r]);
    p.radius[a] = f.values.at("radius")[r];
    p.mass[a] = f.values.at("mass")[r];
    p.x[a] = f.values.at("x")[r];
    p.y[a] = f.values.at("y")[r];
    p.vx[a] = f.values.at("vx")[r];
    p.vy[a] = f.values.at("vy")[r];
    p.omega[a] = f.values.at("omegaz")[r];
    p.fx[a] = f.values.at("fx")[r];
    p.fy[a] = f.values.at("fy")[r];
    p.torque[a] = f.values.at("tqz")[r];
  }
  return p;
}

TEST_F(LammpsIo, DumpLayoutIsByteIdenticalToLammps) {
  // Rewrite frames 0 and 250 of traj.dump from their own values: same bytes as LAMMPS.
  const std::string ref_text = slurp(reference_file("traj.dump"));
  const std::vector<DumpFrame> frames = read_lammps_dump(reference_file("traj.dump"));
  {
    DumpWriter w(path("re.dump"), kReferenceColumns, false);
    for (int k = 0; k < 2; ++k) {
      const DumpFrame& f = frames[static_cast<std::size_t>(k)];
      const LeesEdwardsBox box(38.335, 38.335, 1e-4, 0.05);
      w.write_frame(f.timestep, particles_of(f), box, f.xy);
    }
    w.flush();
  }
  const std::string mine = slurp(path("re.dump"));
  ASSERT_GT(mine.size(), 1000u);
  EXPECT_EQ(mine, ref_text.substr(0, mine.size()));
  EXPECT_EQ(ref_text.compare(mine.size(), 15, "ITEM: TIMESTEP\n"), 0);
}

TEST_F(LammpsIo, DumpRoundTrip) {
  const double lx = 12.0, ly = 9.0;
  Particles p = random_state(33, lx, ly, 4);
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.fx[a] = 0.1 * p.x[a] - 0.3;
    p.fy[a] = -0.2 * p.y[a];
    p.torque[a] = 1e-5 * p.vx[a];
  }
  const LeesEdwardsBox box(lx, ly, 1e-3, 0.05);
  std::vector<std::string> columns = kReferenceColumns;
  for (const char* extra : {"z", "vz", "fz", "tqx", "tqy", "omegax", "omegay"})
    columns.push_back(extra);
  {
    DumpWriter w(path("rt.dump"), columns, false);
    w.write_frame(0, p, box, 0.0);
    w.write_frame(10, p, box, 5.5);
  }
  {
    DumpWriter w(path("rt.dump"), columns, false, /*append=*/true);
    w.write_frame(20, p, box, -1.25);  // LAMMPS writes negative tilts after a box flip
  }
  const std::vector<DumpFrame> frames = read_lammps_dump(path("rt.dump"));
  ASSERT_EQ(frames.size(), 3u);
  const double tilts[] = {0.0, 5.5, -1.25};
  std::map<std::int64_t, std::size_t> index;
  for (std::size_t a = 0; a < p.size(); ++a) index[p.id[a]] = a;
  for (std::size_t k = 0; k < 3; ++k) {
    const DumpFrame& f = frames[k];
    EXPECT_EQ(f.timestep, static_cast<std::int64_t>(10 * k));
    EXPECT_EQ(f.xy, tilts[k]);
    EXPECT_EQ(f.xlo, 0.0);
    EXPECT_EQ(f.xhi, lx);
    EXPECT_EQ(f.ylo, 0.0);
    EXPECT_EQ(f.yhi, ly);
    EXPECT_EQ(f.columns, columns);
    const auto& ids = f.values.at("id");
    ASSERT_EQ(ids.size(), p.size());
    for (std::size_t r = 0; r < ids.size(); ++r) {
      if (r > 0) {
        EXPECT_LT(ids[r - 1], ids[r]);  // sorted by id
      }
      const std::size_t a = index.at(static_cast<std::int64_t>(ids[r]));
      EXPECT_EQ(f.values.at("type")[r], p.type[a]);
      EXPECT_TRUE(same_bits(f.values.at("x")[r], p.x[a]));
      EXPECT_TRUE(same_bits(f.values.at("vy")[r], p.vy[a]));
      EXPECT_TRUE(same_bits(f.values.at("omegaz")[r], p.omega[a]));
      EXPECT_TRUE(same_bits(f.values.at("fx")[r], p.fx[a]));
      EXPECT_TRUE(same_bits(f.values.at("tqz")[r], p.torque[a]));
      EXPECT_EQ(f.values.at("vz")[r], 0.0);
    }
  }
}

TEST_F(LammpsIo, ExistingDumpIsNotOverwrittenAndUnknownColumnCreatesNothing) {
  write_text(path("keep.dump"), "precious\n");
  EXPECT_THROW(DumpWriter(path("keep.dump"), {"id", "x"}, false), InputError);
  EXPECT_EQ(slurp(path("keep.dump")), "precious\n");
  EXPECT_THROW(DumpWriter(path("new.dump"), {"id", "speed"}, false), InputError);
  EXPECT_FALSE(std::filesystem::exists(path("new.dump")));
  EXPECT_TRUE(is_dump_column("tqz"));
  EXPECT_FALSE(is_dump_column("speed"));
  { DumpWriter w(path("keep.dump"), {"id"}, true); }
  EXPECT_EQ(slurp(path("keep.dump")), "");
}

TEST_F(LammpsIo, OrthogonalDumpHeaderIsRead) {
  write_text(path("o.dump"),
             "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n"
             "0 4\n-1 3\n-0.5 0.5\nITEM: ATOMS id x\n2 1.5\n1 0.5\n");
  const std::vector<DumpFrame> f = read_lammps_dump(path("o.dump"));
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].timestep, 5);
  EXPECT_EQ(f[0].xhi, 4.0);
  EXPECT_EQ(f[0].ylo, -1.0);
  EXPECT_EQ(f[0].xy, 0.0);
  EXPECT_EQ(f[0].values.at("x"), (std::vector<double>{0.5, 1.5}));
}

TEST_F(LammpsIo, MalformedDumpNamesTheLine) {
  const auto expect_refused_at = [&](const std::string& name, const std::string& text, int line) {
    write_text(path(name), text);
    try {
      read_lammps_dump(path(name));
      ADD_FAILURE() << "no exception for " << name;
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
    }
  };
  const std::string head = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n";
  const std::string box = "ITEM: BOX BOUNDS pp pp pp\n0 4\n-1 3\n-0.5 0.5\nITEM: ATOMS id x\n";
  expect_refused_at("bad.dump", head + "2\n" + box + "2 1.5\n1\n", 11);
  expect_refused_at("short.dump", head + "2\n" + box + "2 1.5\n", 11);
  // A declared count far beyond the file: refused at its end, without allocating for the
  // count (1e12 rows of two doubles would need terabytes; found by fuzz_lammps_dump).
  expect_refused_at("huge.dump", head + "1000000000000\n" + box + "2 1.5\n1 0.5\n", 12);
  // An integer beyond what a double holds exactly, whose int64 conversion would be undefined.
  expect_refused_at("timestep.dump", "ITEM: TIMESTEP\n1e82\n", 2);
}

TEST_F(LammpsIo, CompareWithDumpFrameUnfoldsLeesEdwardsImages) {
  // A particle one image up (y + Ly, x + s, vx + rate Ly) matches its reference.
  write_text(path("one.dump"),
             "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS xy xz yz pp pp pp\n"
             "0 10.5 0.5\n0 8 0\n-0.5 0.5 0\nITEM: ATOMS id x y vx vy omegaz fx fy tqz\n"
             "1 9.5 1 0.01 0 0 0 0 0\n2 2 4 0 0 0 0 0 0\n");
  const DumpFrame f = read_lammps_dump(path("one.dump")).front();
  Particles p = test::make_particles(2, 0.5);
  const double s = 3.0, vb = 0.08;
  p.x[0] = 9.5 + s - 10.0;  // and one box length to the left
  p.y[0] = 1.0 + 8.0;
  p.vx[0] = 0.01 + vb;
  p.x[1] = 2.0;
  p.y[1] = 4.0;
  const std::vector<std::string> cols = {"x", "y", "vx", "vy", "omegaz", "fx", "fy", "tqz"};
  const FrameDeviation d = compare_with_dump_frame(f, p, 10.0, 8.0, s, vb, cols);
  EXPECT_EQ(d.unfolded, 1u);
  EXPECT_EQ(d.max_abs_image, 1);
  for (const auto& c : cols) EXPECT_LE(d.max_relative.at(c), 1e-14) << c;
  p.vx[0] += 1e-3;
  EXPECT_GT(compare_with_dump_frame(f, p, 10.0, 8.0, s, vb, cols).max_relative.at("vx"), 0.1);
}

}  // namespace
}  // namespace dstmd

namespace dstmd {
namespace {

/// The pair refuse_deep_overlaps must find, by brute force over the nearest Lees–Edwards
/// image: whether any pair is centred closer than half its radii sum.
bool has_deep_overlap_brute_force(const LammpsData& d) {
  const Particles& p = d.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      for (int ky = -1; ky <= 1; ++ky)
        for (int kx = -2; kx <= 2; ++kx) {
          const double dx = p.x[i] - (p.x[j] + kx * d.lx + ky * d.tilt);
          const double dy = p.y[i] - (p.y[j] + ky * d.ly);
          const double limit = 0.5 * (p.radius[i] + p.radius[j]);
          if (dx * dx + dy * dy < limit * limit) return true;
        }
  return false;
}

// The spatial hash of the deep-overlap check against brute force, in tilted boxes, with
// pairs across the x and the sheared y boundary, in dilute and crowded sets.
TEST(DeepOverlap, CheckAgreesWithBruteForce) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int refused = 0, accepted = 0;
  for (int trial = 0; trial < 400; ++trial) {
    LammpsData d;
    d.lx = 6.0 + 20.0 * u(rng);
    d.ly = 6.0 + 20.0 * u(rng);
    d.tilt = (u(rng) - 0.5) * d.lx;
    const std::size_t n = 2 + static_cast<std::size_t>(u(rng) * 60);
    d.particles.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      d.particles.id[k] = static_cast<std::int64_t>(k + 1);
      d.particles.radius[k] = u(rng) < 0.5 ? 0.5 : 0.7;
      d.particles.x[k] = (u(rng) * 1.2 - 0.1) * d.lx;  // some outside [0, Lx)
      d.particles.y[k] = u(rng) * d.ly;
    }
    // Often put one pair close across a boundary.
    if (trial % 2 == 0) {
      d.particles.x[1] = d.particles.x[0] + d.tilt + (u(rng) - 0.5) * 0.6;
      d.particles.y[0] = 0.1 * u(rng);
      d.particles.y[1] = d.ly - 0.1 * u(rng);
    }
    bool threw = false;
    try {
      refuse_deep_overlaps(d, "t.data");
    } catch (const InputError& e) {
      threw = true;
      EXPECT_NE(std::string(e.what()).find("half their radii sum"), std::string::npos);
    }
    EXPECT_EQ(threw, has_deep_overlap_brute_force(d)) << "trial " << trial;
    (threw ? refused : accepted) += 1;
  }
  EXPECT_GT(refused, 20);
  EXPECT_GT(accepted, 20);
}

}  // namespace
}  // namespace dstmd
