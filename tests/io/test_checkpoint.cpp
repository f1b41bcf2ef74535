// Checkpoints: a resumed run is bitwise the uninterrupted one; corrupt files are refused
// with a message naming the file; a failed write leaves the old checkpoint intact.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <dstmd/io/checkpoint.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/app/packing.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

namespace fs = std::filesystem;

constexpr double kRate = 1e-3;
constexpr std::int64_t kHalfRun = 1000;  // the reference runs 2 * kHalfRun steps

const Packing& base_packing() {
  static const Packing pk = [] {
    PackingSpec s;
    s.n = 400;
    s.phi = 0.7;
    s.seed = 11;
    PackingProtocol quick;
    quick.compression_steps = 2000;
    quick.relax_damped_steps = 500;
    return prepare_packing(s, ContactLaw{}, 0.05, InertiaShape::disc, quick);
  }();
  return pk;
}

/// 400 disks under shear at 1e-3 with random velocities of up to 0.25 on top of the affine
/// profile, so that particles cross the y boundary and the list is rebuilt (and re-sorted,
/// sort_every = 3) many times within the run.
Simulation make_scene(const NeighbourSettings* neighbours = nullptr) {
  const Packing& pk = base_packing();
  Particles p = pk.particles;
  std::mt19937_64 rng(2024);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5; };
  for (std::size_t a = 0; a < p.size(); ++a) {
    p.vx[a] = kRate * (p.y[a] - 0.5 * pk.ly) + 0.5 * uniform();
    p.vy[a] = 0.5 * uniform();
    p.omega[a] = 0.1 * uniform();
  }
  EngineSettings es;
  es.neighbours.sort_every = 3;
  es.neighbours.skin = 0.2;
  if (neighbours) es.neighbours = *neighbours;
  return Simulation(std::move(p), LeesEdwardsBox(pk.lx, pk.ly, kRate, 0.05), es);
}

template <class V>
void expect_same_bits(const V& a, const V& b, std::size_t n, const char* name) {
  ASSERT_GE(a.size(), n) << name;
  ASSERT_GE(b.size(), n) << name;
  if (n == 0) return;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), n * sizeof(typename V::value_type)), 0)
      << name << " differs";
}

void expect_bitwise_equal(const Simulation& a, const Simulation& b) {
  EXPECT_EQ(a.step_count(), b.step_count());
  EXPECT_EQ(a.boundary_crossings(), b.boundary_crossings());
  EXPECT_EQ(a.forces_valid(), b.forces_valid());
  EXPECT_EQ(a.neighbour_search().builds(), b.neighbour_search().builds());
  const Particles &p = a.particles(), &q = b.particles();
  ASSERT_EQ(p.size(), q.size());
  const std::size_t n = p.size();
  expect_same_bits(p.id, q.id, n, "id");
  expect_same_bits(p.type, q.type, n, "type");
  expect_same_bits(p.radius, q.radius, n, "radius");
  expect_same_bits(p.mass, q.mass, n, "mass");
  expect_same_bits(p.x, q.x, n, "x");
  expect_same_bits(p.y, q.y, n, "y");
  expect_same_bits(p.vx, q.vx, n, "vx");
  expect_same_bits(p.vy, q.vy, n, "vy");
  expect_same_bits(p.omega, q.omega, n, "omega");
  expect_same_bits(p.fx, q.fx, n, "fx");
  expect_same_bits(p.fy, q.fy, n, "fy");
  expect_same_bits(p.torque, q.torque, n, "torque");
  expect_same_bits(p.half_dt_over_mass, q.half_dt_over_mass, n, "half_dt_over_mass");
  expect_same_bits(p.half_dt_over_inertia, q.half_dt_over_inertia, n, "half_dt_over_inertia");
  const VerletList &l = a.verlet_list(), &m = b.verlet_list();
  ASSERT_EQ(l.size(), m.size());
  const std::size_t np = l.size();
  expect_same_bits(l.i, m.i, np, "list.i");
  expect_same_bits(l.j, m.j, np, "list.j");
  expect_same_bits(l.shift, m.shift, np, "list.shift");
  expect_same_bits(l.history_x, m.history_x, np, "history_x");
  expect_same_bits(l.history_y, m.history_y, np, "history_y");
  expect_same_bits(l.force_x, m.force_x, np, "force_x");
  expect_same_bits(l.force_y, m.force_y, np, "force_y");
  expect_same_bits(l.torque_unit, m.torque_unit, np, "torque_unit");
  EXPECT_EQ(l.incident_start, m.incident_start);
  EXPECT_EQ(l.incident, m.incident);
  const auto &s = a.neighbour_search().build_state(), &t = b.neighbour_search().build_state();
  EXPECT_EQ(s.built, t.built);
  EXPECT_EQ(std::memcmp(&s.offset, &t.offset, sizeof s.offset), 0);
  ASSERT_EQ(s.x.size(), t.x.size());
  expect_same_bits(s.x, t.x, s.x.size(), "build x");
  expect_same_bits(s.y, t.y, s.y.size(), "build y");
}

std::vector<char> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void write_bytes(const std::string& path, const std::vector<char>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(b.data(), static_cast<std::streamsize>(b.size()));
}

/// The uninterrupted reference run and the number of list builds after each step.
struct Reference {
  std::vector<std::int64_t> builds_after;  // index = completed steps
  std::int64_t crossings = 0;
};
const Reference& reference_history() {
  static const Reference ref = [] {
    Reference r;
    Simulation sim = make_scene();
    sim.setup();
    r.builds_after.push_back(sim.neighbour_search().builds());
    for (std::int64_t k = 0; k < 2 * kHalfRun; ++k) {
      sim.step();
      r.builds_after.push_back(sim.neighbour_search().builds());
    }
    r.crossings = sim.boundary_crossings();
    return r;
  }();
  return ref;
}

/// Run `at` steps, checkpoint, restore into a fresh Simulation, run to 2 kHalfRun; compare
/// with the uninterrupted run.
void check_resume_at(std::int64_t at, bool setup_first = true) {
  const std::string dir = test::make_temp_dir("ckpt-resume");
  const std::string path = dir + "/state.ckpt";

  Simulation uninterrupted = make_scene();
  uninterrupted.run(2 * kHalfRun);

  Simulation first = make_scene();
  if (setup_first) first.setup();
  first.run(at);
  write_checkpoint(path, first, "[system]\nn = 400\n");
  Simulation resumed = restore_simulation(read_checkpoint(path));
  expect_bitwise_equal(first, resumed);
  resumed.run(2 * kHalfRun - at);
  expect_bitwise_equal(uninterrupted, resumed);
  fs::remove_all(dir);
}

TEST(Checkpoint, SceneCrossesBoundaryRebuildsAndResorts) {
  const Reference& r = reference_history();
  EXPECT_GT(r.crossings, 20);
  std::printf("reference: %lld crossings, %lld builds in %lld steps\n",
              static_cast<long long>(r.crossings), static_cast<long long>(r.builds_after.back()),
              static_cast<long long>(2 * kHalfRun));
  // sort_every = 3: builds 1, 4, 7, ... re-sort the particles.
  EXPECT_GE(r.builds_after.back(), 10);
}

TEST(Checkpoint, ResumeMidRunIsBitwiseIdentical) { check_resume_at(kHalfRun); }

TEST(Checkpoint, ResumeBeforeTheFirstSetup) { check_resume_at(0, /*setup_first=*/false); }

TEST(Checkpoint, ResumeRightAfterAndRightBeforeRebuilds) {
  const Reference& r = reference_history();
  std::vector<std::int64_t> after, before, after_sort;
  for (std::int64_t k = 2; k < 2 * kHalfRun; ++k) {
    if (r.builds_after[k] > r.builds_after[k - 1]) {
      if (after.size() < 2) after.push_back(k);
      if (before.size() < 2) before.push_back(k - 1);
      // The build just made had index builds_after[k] - 1; it re-sorted if that is 0 mod 3.
      if (after_sort.empty() && (r.builds_after[k] - 1) % 3 == 0) after_sort.push_back(k);
    }
  }
  ASSERT_EQ(after.size(), 2u);
  ASSERT_EQ(after_sort.size(), 1u);
  for (std::int64_t k : after) {
    SCOPED_TRACE("checkpoint right after the rebuild of step " + std::to_string(k));
    check_resume_at(k);
  }
  for (std::int64_t k : before) {
    SCOPED_TRACE("checkpoint right before the rebuild of step " + std::to_string(k + 1));
    check_resume_at(k);
  }
  SCOPED_TRACE("checkpoint right after a re-sort at step " + std::to_string(after_sort[0]));
  check_resume_at(after_sort[0]);
}

TEST(Checkpoint, ResumeAfterShearRateChangeAndWithDrag) {
  // A box whose origin is not step 0 (set_shear_rate) and a non-zero drag.
  const std::string dir = test::make_temp_dir("ckpt-rate");
  const std::string path = dir + "/state.ckpt";
  auto scene = [] {
    const Packing& pk = base_packing();
    Particles p = pk.particles;
    for (std::size_t a = 0; a < p.size(); ++a) p.vx[a] = kRate * (p.y[a] - 0.5 * pk.ly);
    EngineSettings es;
    es.neighbours.sort_every = 2;
    es.viscous_damping = 0.01;
    es.inertia = InertiaShape::sphere;
    es.law.mass_weighted_damping = false;
    es.kernel = KernelIsa::reference;  // an explicit choice survives the checkpoint
    return Simulation(std::move(p), LeesEdwardsBox(pk.lx, pk.ly, kRate, 0.05, 1.25, -7), es, 13);
  };
  Simulation a = scene(), b = scene();
  for (Simulation* s : {&a, &b}) {
    s->run(150);
    s->set_shear_rate(-3e-3);
    s->run(150);
  }
  write_checkpoint(path, b, "");
  Simulation c = restore_simulation(read_checkpoint(path));
  EXPECT_EQ(c.box().origin_step(), b.box().origin_step());
  EXPECT_EQ(c.box().origin_offset(), b.box().origin_offset());
  EXPECT_EQ(c.settings().kernel, KernelIsa::reference);
  a.run(300);
  c.run(300);
  expect_bitwise_equal(a, c);
  fs::remove_all(dir);
}

TEST(Checkpoint, ContentRoundTrip) {
  const std::string dir = test::make_temp_dir("ckpt-content");
  const std::string path = dir + "/state.ckpt";
  NeighbourSettings nb;  // none at its default, so that a field read as the default fails
  nb.skin = 0.2;
  nb.sort_every = 3;
  nb.near_skin = 0.04;
  nb.near_min_lifetime = 17;
  Simulation sim = make_scene(&nb);
  sim.run(50);
  std::string profile = "# profile\n[system]\nn = 400\nname = \"caf\xC3\xA9\"\n";
  profile.push_back('\0');  // arbitrary bytes survive
  profile += "tail";
  write_checkpoint(path, sim, profile);
  const CheckpointContent c = read_checkpoint(path);
  EXPECT_EQ(c.profile_text, profile);
  EXPECT_EQ(c.box.lx(), sim.box().lx());
  EXPECT_EQ(c.box.ly(), sim.box().ly());
  EXPECT_EQ(c.box.shear_rate(), sim.box().shear_rate());
  EXPECT_EQ(c.box.dt(), sim.box().dt());
  EXPECT_EQ(c.box.origin_offset(), sim.box().origin_offset());
  EXPECT_EQ(c.box.origin_step(), sim.box().origin_step());
  EXPECT_EQ(c.box.step_displacement(), sim.box().step_displacement());
  const EngineSettings &e = c.settings, &f = sim.settings();
  EXPECT_EQ(e.law.kn, f.law.kn);
  EXPECT_EQ(e.law.kt, f.law.kt);
  EXPECT_EQ(e.law.gamma_n, f.law.gamma_n);
  EXPECT_EQ(e.law.gamma_t, f.law.gamma_t);
  EXPECT_EQ(e.law.mu, f.law.mu);
  EXPECT_EQ(e.law.tangential_damping, f.law.tangential_damping);
  EXPECT_EQ(e.law.mass_weighted_damping, f.law.mass_weighted_damping);
  EXPECT_EQ(e.inertia, f.inertia);
  EXPECT_EQ(e.neighbours.skin, f.neighbours.skin);
  EXPECT_EQ(e.neighbours.rebuild_every_step, f.neighbours.rebuild_every_step);
  EXPECT_EQ(e.neighbours.sort_every, f.neighbours.sort_every);
  EXPECT_EQ(e.neighbours.near_skin, f.neighbours.near_skin);
  EXPECT_EQ(e.neighbours.near_min_lifetime, f.neighbours.near_min_lifetime);
  EXPECT_EQ(e.viscous_damping, f.viscous_damping);
  EXPECT_EQ(e.kernel, f.kernel);
  EXPECT_EQ(c.kernel_used, resolve_isa(f.kernel));
  EXPECT_EQ(c.snapshot.step, 50);
  EXPECT_EQ(c.snapshot.particles.size(), 400u);
  // Padded tail recreated by resize.
  EXPECT_EQ(c.snapshot.particles.x.size(), padded_size(400));

  const auto bytes = fs::file_size(path);
  const double per_particle = static_cast<double>(bytes) / 400.0;
  RecordProperty("checkpoint_bytes_per_particle", std::to_string(per_particle));
  std::printf("checkpoint: %ju bytes for 400 disks and %zu pairs (%.1f bytes per particle)\n",
              static_cast<std::uintmax_t>(bytes), sim.verlet_list().size(), per_particle);
  fs::remove_all(dir);
}

TEST(Checkpoint, ReplacesAnExistingCheckpointAndLeavesNoTemporary) {
  const std::string dir = test::make_temp_dir("ckpt-replace");
  const std::string path = dir + "/state.ckpt";
  Simulation sim = make_scene();
  write_checkpoint(path, sim, "first");
  sim.run(20);
  write_checkpoint(path, sim, "second");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const CheckpointContent c = read_checkpoint(path);
  EXPECT_EQ(c.profile_text, "second");
  EXPECT_EQ(c.snapshot.step, 20);
  fs::remove_all(dir);
}

TEST(Checkpoint, FailedWriteLeavesTheOldCheckpointIntact) {
  const std::string dir = test::make_temp_dir("ckpt-fail");
  const std::string path = dir + "/state.ckpt";
  Simulation sim = make_scene();
  write_checkpoint(path, sim, "old");
  const std::vector<char> old = file_bytes(path);
  sim.run(10);
  // The temporary cannot be created (a directory is in its place; this works as root too,
  // unlike a read-only directory).
  fs::create_directory(path + ".tmp");
  EXPECT_THROW(write_checkpoint(path, sim, "new"), std::runtime_error);
  EXPECT_EQ(file_bytes(path), old);
  EXPECT_EQ(read_checkpoint(path).profile_text, "old");
  fs::remove(path + ".tmp");
  // A directory that does not exist.
  try {
    write_checkpoint(dir + "/missing/state.ckpt", sim, "new");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing/state.ckpt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(file_bytes(path), old);
  fs::remove_all(dir);
}

class CorruptCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::make_temp_dir("ckpt-corrupt");
    good_ = dir_ + "/good.ckpt";
    bad_ = dir_ + "/bad.ckpt";
    Simulation sim = make_scene();
    sim.run(30);
    write_checkpoint(good_, sim, "[run]\nsteps = 30\n");
    bytes_ = file_bytes(good_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// read_checkpoint(bad_) must throw an InputError naming the file and containing `what`.
  void expect_refused(const std::string& what) {
    try {
      read_checkpoint(bad_);
      ADD_FAILURE() << "accepted a corrupt checkpoint (" << what << ")";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), bad_);
      EXPECT_NE(std::string(e.what()).find(bad_), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  }

  /// Rewrite the trailing FNV-1a checksum, so that only the decoder's checks can refuse b.
  static void fix_checksum(std::vector<char>& b) {
    std::uint64_t h = 14695981039346656037ull;
    for (std::size_t k = 0; k + 8 < b.size(); ++k) {
      h ^= static_cast<unsigned char>(b[k]);
      h *= 1099511628211ull;
    }
    for (int k = 0; k < 8; ++k) b[b.size() - 8 + k] = static_cast<char>((h >> (8 * k)) & 0xFF);
  }
  /// Offset of the payload of section `tag` (4 bytes tag, 8 bytes length, payload).
  std::size_t payload_of(const char* tag) const {
    const std::string all(bytes_.begin(), bytes_.end());
    const std::size_t at = all.find(tag, 20);
    EXPECT_NE(at, std::string::npos) << tag;
    return at + 12;
  }
  template <class T>
  static void put(std::vector<char>& b, std::size_t at, T v) {
    std::memcpy(b.data() + at, &v, sizeof v);  // little-endian host, as the format
  }

  std::string dir_, good_, bad_;
  std::vector<char> bytes_;
};

TEST_F(CorruptCheckpoint, TruncatedFile) {
  for (std::size_t keep : {std::size_t{0}, std::size_t{5}, std::size_t{12}, std::size_t{27},
                           bytes_.size() / 2, bytes_.size() - 8, bytes_.size() - 1}) {
    SCOPED_TRACE("kept " + std::to_string(keep) + " bytes");
    write_bytes(bad_, std::vector<char>(bytes_.begin(), bytes_.begin() + keep));
    expect_refused(keep < 8 ? "not a dstmd checkpoint" : "truncated");
  }
}

TEST_F(CorruptCheckpoint, FlippedByteFailsTheChecksum) {
  // Every region: header size field, sections, payloads, the checksum itself.
  for (std::size_t at : {std::size_t{14}, std::size_t{21}, std::size_t{40}, bytes_.size() / 3,
                         bytes_.size() / 2, bytes_.size() - 9, bytes_.size() - 1}) {
    SCOPED_TRACE("flipped byte " + std::to_string(at));
    std::vector<char> b = bytes_;
    b[at] = static_cast<char>(b[at] ^ 0x10);
    write_bytes(bad_, b);
    // A flip in the size field reads as truncation or trailing bytes; elsewhere a checksum
    // mismatch.
    expect_refused(at >= 12 && at < 20 ? "bytes" : "checksum");
  }
}

TEST_F(CorruptCheckpoint, WrongMagic) {
  std::vector<char> b = bytes_;
  b[0] = 'X';
  write_bytes(bad_, b);
  expect_refused("not a dstmd checkpoint");
  write_bytes(bad_, std::vector<char>{'h', 'e', 'l', 'l', 'o', ' ', 'w', 'o', 'r', 'l', 'd'});
  expect_refused("not a dstmd checkpoint");
}

TEST_F(CorruptCheckpoint, FutureVersion) {
  std::vector<char> b = bytes_;
  const std::uint32_t future = kCheckpointVersion + 1;
  for (int k = 0; k < 4; ++k) b[8 + k] = static_cast<char>((future >> (8 * k)) & 0xFF);
  write_bytes(bad_, b);
  expect_refused("version " + std::to_string(future) +
                 " is not supported (this build reads versions 1 to " +
                 std::to_string(kCheckpointVersion) + ")");
  const std::uint32_t none = 0;
  for (int k = 0; k < 4; ++k) b[8 + k] = static_cast<char>((none >> (8 * k)) & 0xFF);
  write_bytes(bad_, b);
  expect_refused("version 0 is not supported");
}

TEST_F(CorruptCheckpoint, Version1FilesAreStillRead) {
  // A version 1 file is a version 2 file without the near list's settings at the end of
  // ENGN. It reads as the same state with those settings at their defaults, and continues
  // bitwise the same trajectory (which list the kernels run on changes no result).
  ASSERT_EQ(kCheckpointVersion, 2u);
  NeighbourSettings nb;
  nb.skin = 0.2;
  nb.sort_every = 3;
  nb.near_skin = 0.0;  // no near list
  nb.near_min_lifetime = 5;
  Simulation sim = make_scene(&nb);
  sim.run(30);
  write_checkpoint(good_, sim, "[run]\nsteps = 30\n");
  bytes_ = file_bytes(good_);
  std::vector<char> b = bytes_;
  const std::size_t at = payload_of("ENGN") - 12;  // the section's tag
  std::uint64_t len = 0;
  std::memcpy(&len, b.data() + at + 4, sizeof len);
  const std::size_t end = at + 12 + len, drop = 8 + 8;
  b.erase(b.begin() + static_cast<std::ptrdiff_t>(end - drop),
          b.begin() + static_cast<std::ptrdiff_t>(end));
  put(b, at + 4, static_cast<std::uint64_t>(len - drop));
  put(b, 8, std::uint32_t{1});
  put(b, 12, static_cast<std::uint64_t>(b.size()));
  fix_checksum(b);
  write_bytes(bad_, b);
  CheckpointContent v1 = read_checkpoint(bad_);
  const NeighbourSettings defaults;
  EXPECT_EQ(v1.settings.neighbours.near_skin, defaults.near_skin);
  EXPECT_EQ(v1.settings.neighbours.near_min_lifetime, defaults.near_min_lifetime);
  const CheckpointContent v2 = read_checkpoint(good_);
  EXPECT_EQ(v2.settings.neighbours.near_skin, 0.0);
  EXPECT_EQ(v2.settings.neighbours.near_min_lifetime, 5);
  Simulation from_v1 = restore_simulation(std::move(v1));
  Simulation from_v2 = restore_simulation(read_checkpoint(good_));
  expect_bitwise_equal(from_v1, from_v2);
  from_v1.run(200);
  from_v2.run(200);
  EXPECT_GT(from_v1.near_list().prunes(), 0);  // the default near list
  EXPECT_EQ(from_v2.near_list().prunes(), 0);
  expect_bitwise_equal(from_v1, from_v2);
}

TEST_F(CorruptCheckpoint, AbsurdCountsAreRefusedBeforeAllocating) {
  // A valid checksum over a header-consistent file whose profile length claims 2^60 bytes:
  // the reader must refuse it without trying to allocate.
  std::vector<char> b = bytes_;
  const std::size_t len_at = 20 + 4 + 8;  // header, PROF tag, section length
  for (int k = 0; k < 8; ++k) b[len_at + k] = static_cast<char>(k == 7 ? 0x10 : 0);
  fix_checksum(b);
  write_bytes(bad_, b);
  expect_refused("cannot fit");
}

TEST_F(CorruptCheckpoint, ValuesNoInputCouldGiveAreRefused) {
  // Checksummed files whose numbers are out of the ranges the profile and data readers
  // enforce: a restore must refuse them rather than hand them to the engine (found by
  // tests/fuzz/fuzz_checkpoint: a NaN mass reached the time-step check, a step near 2^62
  // made the Lees-Edwards offset loop without end).
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t box = payload_of("BOX_"), engine = payload_of("ENGN");
  const std::size_t part = payload_of("PART"), build = payload_of("BULD");
  const std::size_t step = payload_of("STEP");
  std::uint64_t n = 0;
  std::memcpy(&n, bytes_.data() + part, sizeof n);
  struct Case {
    const char* what;
    std::size_t at;
    double value;
  };
  for (const Case& c : {Case{"box length Lx", box, 0.0}, Case{"box length Ly", box + 8, nan},
                        Case{"shear rate", box + 16, std::numeric_limits<double>::infinity()},
                        Case{"kn", engine, -1.0}, Case{"mu", engine + 32, nan},
                        Case{"near_skin", engine + 74, -0.5},
                        Case{"a radius", part + 8 + 12 * n, 0.0},
                        Case{"a mass", part + 8 + 20 * n + 8, nan},
                        Case{"a particle coordinate", part + 8 + 28 * n + 16, nan},
                        Case{"is not in [0, Lx)", build + 9, -1.0},
                        Case{"is not in [0, Lx)", build + 9, 1e300},
                        Case{"the build's offset is nan", build + 9, nan}}) {
    SCOPED_TRACE(c.what);
    std::vector<char> b = bytes_;
    put(b, c.at, c.value);
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused(c.what);
  }
  // Without a build the offset may be stale, but not unbounded.
  {
    std::vector<char> b = bytes_;
    b[build] = 0;  // built = false
    put(b, build + 9, 1e300);
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused("beyond 2^20 Lx");
    put(b, build + 9, 7.5);  // stale but bounded: accepted (forces then not valid either)
    put(b, step + 16, std::uint8_t{0});
    fix_checksum(b);
    write_bytes(bad_, b);
    EXPECT_NO_THROW(read_checkpoint(bad_));
  }
  // Ids outside the history map's keys, and a repeated id.
  for (std::int64_t id : {std::int64_t{0}, std::int64_t{1} << 32}) {
    std::vector<char> b = bytes_;
    put(b, part + 8, id);
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused("particle id " + std::to_string(id) + " outside 1..4294967294");
  }
  {
    std::vector<char> b = bytes_;
    std::int64_t first = 0;
    std::memcpy(&first, b.data() + part + 8, sizeof first);
    put(b, part + 16, first);
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused("particle id " + std::to_string(first) + " appears twice");
  }
  {
    std::vector<char> b = bytes_;
    put(b, engine + 82, std::int64_t{-3});
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused("near_min_lifetime is -3, expected >= 0");
  }
  for (std::size_t at : {box + 40, step}) {
    std::vector<char> b = bytes_;
    put(b, at, std::int64_t{1} << 62);
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused("beyond +-2^53");
  }
}

TEST_F(CorruptCheckpoint, TwoTimeStepsThatDisagreeAreRefused) {
  // The format holds dt twice (BOX_ and ENGN); the box's is the one used, and a file whose
  // copies differ is refused rather than resumed with either.
  const std::size_t box_dt = payload_of("BOX_") + 24, engine_dt = payload_of("ENGN") + 43;
  double dt = 0.0;
  std::memcpy(&dt, bytes_.data() + box_dt, sizeof dt);
  ASSERT_EQ(dt, 0.05);
  for (std::size_t at : {box_dt, engine_dt}) {
    std::vector<char> b = bytes_;
    put(b, at, 0.04);
    fix_checksum(b);
    write_bytes(bad_, b);
    expect_refused("the box's dt (" + std::string(at == box_dt ? "0.040000000000000001" : "0.050000000000000003") +
                   ") and the engine's dt (" +
                   (at == box_dt ? "0.050000000000000003" : "0.040000000000000001") + ") differ");
  }
  std::vector<char> b = bytes_;  // both changed alike: read, with that dt
  put(b, box_dt, 0.04);
  put(b, engine_dt, 0.04);
  fix_checksum(b);
  write_bytes(bad_, b);
  EXPECT_EQ(read_checkpoint(bad_).box.dt(), 0.04);
}

TEST_F(CorruptCheckpoint, ChecksummedGarbageIsRefusedOrReadNeverCrashes) {
  // Bytes changed and the checksum fixed up: only the structural checks stand between the
  // reader and out-of-range counts or indices. Each attempt must throw InputError or give
  // content whose indices are in range (run it under a sanitizer to see the difference).
  std::mt19937_64 rng(99);
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<char> b = bytes_;
    // Mostly the first bytes (header, section headers, counts), some anywhere.
    const std::size_t at = trial < 200 ? 12 + static_cast<std::size_t>(rng() % 120)
                                       : 12 + static_cast<std::size_t>(rng() % (b.size() - 20));
    b[at] = static_cast<char>(rng() & 0xFF);
    fix_checksum(b);
    write_bytes(bad_, b);
    try {
      const CheckpointContent c = read_checkpoint(bad_);
      const std::size_t n = c.snapshot.particles.size();
      for (std::size_t k = 0; k < c.snapshot.list.size(); ++k) {
        ASSERT_LT(static_cast<std::size_t>(c.snapshot.list.i[k]), n);
        ASSERT_LT(static_cast<std::size_t>(c.snapshot.list.j[k]), n);
      }
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), bad_);
    }
  }
}

TEST_F(CorruptCheckpoint, MissingFile) {
  fs::remove(bad_);
  expect_refused("cannot open");
}

}  // namespace
}  // namespace dstmd
