#include <dstmd/io/checkpoint.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <dstmd/core/input_error.hpp>
#include <dstmd/core/shift_table.hpp>
#include <dstmd/neighbour/tangential_history_map.hpp>

// File layout (all integers and doubles little-endian, doubles as their IEEE-754 bits):
//
//   "DSTMDCKP"            8 bytes magic
//   u32 version           kCheckpointVersion
//   u64 file_size         total bytes including the checksum (detects truncation)
//   sections              each: u32 tag (4 ASCII chars), u64 payload bytes, payload
//     PROF  profile text            u64 length, bytes
//     BOX_  lx ly rate dt origin_offset (f64), origin_step (i64)
//     ENGN  kn kt gamma_n gamma_t mu (f64), tangential_damping, mass_weighted (u8),
//           inertia (u8: 0 disc, 1 sphere), dt (equal to BOX_'s, checked), skin (f64),
//           rebuild_every_step (u8),
//           sort_every (i32), viscous_damping (f64), kernel as configured and kernel
//           resolved by the writer (u8 each: 0 automatic, 1 reference, 2 sse2, 3 avx2,
//           4 avx512); from version 2: near_skin (f64), near_min_lifetime (i64)
//     PART  u64 n; id[n] (i64), type[n] (i32), radius mass x y vx vy omega fx fy torque
//           (each f64[n])
//     LIST  u64 pairs; i[pairs] j[pairs] (i32), shift[pairs] (u8), history_x history_y
//           force_x force_y torque_unit (f64[pairs]); incident_start, incident (u64 count,
//           u32[count])
//     BULD  built (u8), builds (i64), offset max_radius (f64), x, y (u64 count, f64[count])
//     STEP  step crossings (i64), forces_valid (u8)
//   u64 checksum          64-bit FNV-1a of every byte before it
//
// Every array count is checked against the bytes that remain before anything is allocated,
// every index against the array it addresses, and every number against the range the
// profile and data readers allow (finite; positive lengths, radii, masses, stiffnesses;
// ids in 1..2^32-2 and unique; steps within +-2^53; a build offset in [0, Lx)).

namespace dstmd {

namespace {

constexpr char kMagic[8] = {'D', 'S', 'T', 'M', 'D', 'C', 'K', 'P'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 8;
constexpr std::size_t kChecksumBytes = 8;

std::uint64_t fnv1a(const std::uint8_t* data, std::size_t n) {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t k = 0; k < n; ++k) {
    h ^= data[k];
    h *= 1099511628211ull;
  }
  return h;
}

std::uint32_t tag_of(const char (&s)[5]) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(s[0])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[3])) << 24;
}

// ---- writing ---------------------------------------------------------------------------

class Writer {
 public:
  void u8(std::uint8_t v) { bytes_.push_back(v); }
  void u32(std::uint32_t v) {
    for (int k = 0; k < 4; ++k) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  }
  void u64(std::uint64_t v) {
    for (int k = 0; k < 8; ++k) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  void boolean(bool v) { u8(v ? 1 : 0); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes_.insert(bytes_.end(), b, b + n);
  }
  template <class V>
  void f64_array(const V& v, std::size_t n) {
    for (std::size_t k = 0; k < n; ++k) f64(v[k]);
  }

  /// Open a section: tag now, payload length patched by end_section().
  void begin_section(const char (&tag)[5]) {
    u32(tag_of(tag));
    section_start_ = bytes_.size();
    u64(0);
  }
  void end_section() {
    const std::uint64_t len = bytes_.size() - section_start_ - 8;
    for (int k = 0; k < 8; ++k)
      bytes_[section_start_ + k] = static_cast<std::uint8_t>(len >> (8 * k));
  }
  void patch_u64(std::size_t at, std::uint64_t v) {
    for (int k = 0; k < 8; ++k) bytes_[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
  }
  std::size_t size() const { return bytes_.size(); }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  std::vector<std::uint8_t> bytes_;
  std::size_t section_start_ = 0;
};

std::uint8_t kernel_code(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::automatic:
      return 0;
    case KernelIsa::reference:
      return 1;
    case KernelIsa::sse2:
      return 2;
    case KernelIsa::avx2:
      return 3;
    case KernelIsa::avx512:
      return 4;
  }
  throw std::logic_error("kernel_code: unknown KernelIsa");
}

std::vector<std::uint8_t> encode(const Simulation& sim, const std::string& profile_text) {
  const Simulation::Snapshot s = sim.snapshot();
  const LeesEdwardsBox& box = sim.box();
  const EngineSettings& es = sim.settings();
  Writer w;
  w.raw(kMagic, sizeof kMagic);
  w.u32(kCheckpointVersion);
  const std::size_t size_field = w.size();
  w.u64(0);

  w.begin_section("PROF");
  w.u64(profile_text.size());
  w.raw(profile_text.data(), profile_text.size());
  w.end_section();

  w.begin_section("BOX_");
  w.f64(box.lx());
  w.f64(box.ly());
  w.f64(box.shear_rate());
  w.f64(box.dt());
  w.f64(box.origin_offset());
  w.i64(box.origin_step());
  w.end_section();

  w.begin_section("ENGN");
  w.f64(es.law.kn);
  w.f64(es.law.kt);
  w.f64(es.law.gamma_n);
  w.f64(es.law.gamma_t);
  w.f64(es.law.mu);
  w.boolean(es.law.tangential_damping);
  w.boolean(es.law.mass_weighted_damping);
  w.u8(es.inertia == InertiaShape::disc ? 0 : 1);
  w.f64(box.dt());  // the box owns dt; this slot (a copy) stays for the format's sake
  w.f64(es.neighbours.skin);
  w.boolean(es.neighbours.rebuild_every_step);
  w.i32(es.neighbours.sort_every);
  w.f64(es.viscous_damping);
  w.u8(kernel_code(es.kernel));
  w.u8(kernel_code(resolve_isa(es.kernel)));
  w.f64(es.neighbours.near_skin);
  w.i64(es.neighbours.near_min_lifetime);
  w.end_section();

  const Particles& p = s.particles;
  const std::size_t n = p.size();
  w.begin_section("PART");
  w.u64(n);
  for (std::size_t a = 0; a < n; ++a) w.i64(p.id[a]);
  for (std::size_t a = 0; a < n; ++a) w.i32(p.type[a]);
  for (const auto* v :
       {&p.radius, &p.mass, &p.x, &p.y, &p.vx, &p.vy, &p.omega, &p.fx, &p.fy, &p.torque})
    w.f64_array(*v, n);
  w.end_section();

  const VerletList& l = s.list;
  const std::size_t np = l.size();
  w.begin_section("LIST");
  w.u64(np);
  for (std::size_t c = 0; c < np; ++c) w.i32(l.i[c]);
  for (std::size_t c = 0; c < np; ++c) w.i32(l.j[c]);
  for (std::size_t c = 0; c < np; ++c) w.u8(l.shift[c]);
  for (const auto* v : {&l.history_x, &l.history_y, &l.force_x, &l.force_y, &l.torque_unit})
    w.f64_array(*v, np);
  for (const auto* v : {&l.incident_start, &l.incident}) {
    w.u64(v->size());
    for (std::uint32_t e : *v) w.u32(e);
  }
  w.end_section();

  const NeighbourSearch::BuildState& b = s.build;
  w.begin_section("BULD");
  w.boolean(b.built);
  w.i64(b.builds);
  w.f64(b.offset);
  w.f64(b.max_radius);
  for (const auto* v : {&b.x, &b.y}) {
    w.u64(v->size());
    w.f64_array(*v, v->size());
  }
  w.end_section();

  w.begin_section("STEP");
  w.i64(s.step);
  w.i64(s.crossings);
  w.boolean(s.forces_valid);
  w.end_section();

  w.patch_u64(size_field, w.size() + kChecksumBytes);
  w.u64(fnv1a(w.bytes().data(), w.size()));
  return std::move(w.bytes());
}

// ---- reading ---------------------------------------------------------------------------

class Reader {
 public:
  Reader(const std::string& file, const std::uint8_t* data, std::size_t n)
      : file_(file), p_(data), end_(data + n) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file_, 0, "", "corrupt checkpoint: " + what);
  }
  std::size_t remaining() const { return static_cast<std::size_t>(end_ - p_); }
  void need(std::size_t bytes, const char* what) const {
    if (bytes > remaining())
      fail(std::string(what) + " needs " + std::to_string(bytes) + " bytes, only " +
           std::to_string(remaining()) + " remain");
  }
  /// A count of elements of `elem` bytes each that must fit in what remains.
  std::size_t count(std::size_t elem, const char* what) {
    const std::uint64_t n = u64();
    if (n > remaining() / elem)
      fail(std::string(what) + ": " + std::to_string(n) + " entries cannot fit in the " +
           std::to_string(remaining()) + " bytes that remain");
    return static_cast<std::size_t>(n);
  }

  std::uint8_t u8() {
    need(1, "a byte");
    return *p_++;
  }
  std::uint32_t u32() {
    need(4, "a 32-bit integer");
    std::uint32_t v = 0;
    for (int k = 0; k < 4; ++k) v |= static_cast<std::uint32_t>(p_[k]) << (8 * k);
    p_ += 4;
    return v;
  }
  std::uint64_t u64() {
    need(8, "a 64-bit integer");
    std::uint64_t v = 0;
    for (int k = 0; k < 8; ++k) v |= static_cast<std::uint64_t>(p_[k]) << (8 * k);
    p_ += 8;
    return v;
  }
  std::int32_t i32() { return static_cast<std::int32_t>(u32()); }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() {
    const std::uint64_t bits = u64();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  bool boolean(const char* what) {
    const std::uint8_t v = u8();
    if (v > 1) fail(std::string(what) + " is " + std::to_string(v) + ", not 0 or 1");
    return v == 1;
  }
  /// A double that must be finite and at least `lo` (above it when `open`): the ranges the
  /// profile and data readers enforce, so that a restore never hands the engine a value no
  /// input could have given it.
  double f64_at_least(double lo, bool open, const char* what) {
    const double v = f64();
    if (!std::isfinite(v) || v < lo || (open && v == lo))
      fail(fmt::format("{} is {}, expected a finite number{}", what, v,
                       std::isfinite(lo) ? fmt::format(" {} {}", open ? "above" : "at least", lo)
                                         : std::string()));
    return v;
  }
  /// A step number: |n| <= 2^53, where step differences and their doubles are exact.
  std::int64_t step(const char* what) {
    const std::int64_t n = i64();
    if (n > kMaxStep || n < -kMaxStep)
      fail(std::string(what) + " is " + std::to_string(n) + ", beyond +-2^53");
    return n;
  }
  double finite_f64(const char* what) {
    return f64_at_least(-std::numeric_limits<double>::infinity(), false, what);
  }

  /// Enter the section `tag`; returns the reader position where it must end.
  const std::uint8_t* begin_section(const char (&tag)[5]) {
    const std::uint32_t t = u32();
    if (t != tag_of(tag)) fail(std::string("expected section ") + tag);
    const std::uint64_t len = u64();
    if (len > remaining())
      fail(std::string("section ") + tag + " claims " + std::to_string(len) + " bytes, only " +
           std::to_string(remaining()) + " remain");
    return p_ + len;
  }
  void end_section(const std::uint8_t* expected_end, const char* tag) const {
    if (p_ != expected_end) fail(std::string("section ") + tag + " has an unexpected length");
  }

 private:
  std::string file_;
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

// Fixed codes, independent of the enum's order in core/kernel_isa.hpp.
KernelIsa kernel_from_code(const Reader& r, std::uint8_t code) {
  switch (code) {
    case 0:
      return KernelIsa::automatic;
    case 1:
      return KernelIsa::reference;
    case 2:
      return KernelIsa::sse2;
    case 3:
      return KernelIsa::avx2;
    case 4:
      return KernelIsa::avx512;
    default:
      r.fail("unknown contact kernel code " + std::to_string(code));
  }
}

CheckpointContent decode(const std::string& file, const std::vector<std::uint8_t>& bytes) {
  auto error = [&](const std::string& what) { return InputError(file, 0, "", what); };
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw error("not a dstmd checkpoint (the file does not start with \"DSTMDCKP\")");
  if (bytes.size() < kHeaderBytes + kChecksumBytes)
    throw error("truncated checkpoint: " + std::to_string(bytes.size()) +
                " bytes, shorter than the header");
  Reader header(file, bytes.data() + sizeof kMagic, kHeaderBytes - sizeof kMagic);
  const std::uint32_t version = header.u32();
  if (version < kOldestCheckpointVersion || version > kCheckpointVersion)
    throw error("checkpoint format version " + std::to_string(version) +
                " is not supported (this build reads versions " +
                std::to_string(kOldestCheckpointVersion) + " to " +
                std::to_string(kCheckpointVersion) + ")");
  const std::uint64_t declared = header.u64();
  if (declared != bytes.size())
    throw error((declared > bytes.size() ? "truncated checkpoint: the header declares "
                                         : "checkpoint with trailing bytes: the header declares ") +
                std::to_string(declared) + " bytes, the file has " + std::to_string(bytes.size()));
  const std::size_t body = bytes.size() - kChecksumBytes;
  Reader tail(file, bytes.data() + body, kChecksumBytes);
  const std::uint64_t stored = tail.u64();
  if (stored != fnv1a(bytes.data(), body))
    throw error("checkpoint checksum mismatch: the file is corrupt");

  Reader r(file, bytes.data() + kHeaderBytes, body - kHeaderBytes);
  CheckpointContent out;

  const std::uint8_t* end = r.begin_section("PROF");
  {
    const std::size_t len = r.count(1, "profile text");
    out.profile_text.resize(len);
    for (std::size_t k = 0; k < len; ++k) out.profile_text[k] = static_cast<char>(r.u8());
  }
  r.end_section(end, "PROF");

  end = r.begin_section("BOX_");
  {
    const double lx = r.f64_at_least(0.0, true, "box length Lx");
    const double ly = r.f64_at_least(0.0, true, "box length Ly");
    const double rate = r.finite_f64("shear rate");
    const double dt = r.f64_at_least(0.0, true, "box dt");
    const double s0 = r.finite_f64("box origin offset");
    const std::int64_t n0 = r.step("the box's origin step");
    out.box = LeesEdwardsBox(lx, ly, rate, dt, s0, n0);
  }
  r.end_section(end, "BOX_");

  end = r.begin_section("ENGN");
  {
    EngineSettings& es = out.settings;
    es.law.kn = r.f64_at_least(0.0, true, "kn");
    es.law.kt = r.f64_at_least(0.0, true, "kt");
    es.law.gamma_n = r.f64_at_least(0.0, false, "gamma_n");
    es.law.gamma_t = r.f64_at_least(0.0, false, "gamma_t");
    es.law.mu = r.f64_at_least(0.0, false, "mu");
    es.law.tangential_damping = r.boolean("tangential_damping");
    es.law.mass_weighted_damping = r.boolean("mass_weighted_damping");
    const std::uint8_t shape = r.u8();
    if (shape > 1) r.fail("unknown inertia shape " + std::to_string(shape));
    es.inertia = shape == 0 ? InertiaShape::disc : InertiaShape::sphere;
    // The engine's copy of dt: the box's (read above) is the one used; they must agree.
    const double engine_dt = r.f64_at_least(0.0, true, "dt");
    if (engine_dt != out.box.dt())
      r.fail("the box's dt (" + fmt::format("{:.17g}", out.box.dt()) + ") and the engine's dt (" +
             fmt::format("{:.17g}", engine_dt) + ") differ");
    es.neighbours.skin = r.f64_at_least(0.0, false, "skin");
    es.neighbours.rebuild_every_step = r.boolean("rebuild_every_step");
    es.neighbours.sort_every = r.i32();
    if (es.neighbours.sort_every < 0)
      r.fail("sort_every is " + std::to_string(es.neighbours.sort_every) + ", expected >= 0");
    es.viscous_damping = r.f64_at_least(0.0, false, "viscous damping");
    es.kernel = kernel_from_code(r, r.u8());
    out.kernel_used = kernel_from_code(r, r.u8());
    if (out.kernel_used == KernelIsa::automatic) r.fail("the resolved kernel is 'automatic'");
    if (version >= 2) {
      NeighbourSettings& nb = es.neighbours;
      nb.near_skin = r.f64_at_least(0.0, false, "near_skin");
      nb.near_min_lifetime = r.i64();
      if (nb.near_min_lifetime < 0)
        r.fail("near_min_lifetime is " + std::to_string(nb.near_min_lifetime) +
               ", expected >= 0");
    }
  }
  r.end_section(end, "ENGN");

  Simulation::Snapshot& s = out.snapshot;
  end = r.begin_section("PART");
  const std::size_t n = r.count(4 + 8 + 10 * 8, "particle count");
  if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    r.fail("particle count beyond 32-bit indices");
  {
    Particles& p = s.particles;
    p.resize(n);
    for (std::size_t a = 0; a < n; ++a) {
      p.id[a] = r.i64();
      if (p.id[a] < 1 || p.id[a] > TangentialHistoryMap::kMaxId)
        r.fail("particle id " + std::to_string(p.id[a]) + " outside 1.." +
               std::to_string(TangentialHistoryMap::kMaxId));
    }
    std::vector<std::int64_t> ids(p.id.begin(), p.id.end());
    std::sort(ids.begin(), ids.end());
    const auto repeated = std::adjacent_find(ids.begin(), ids.end());
    if (repeated != ids.end()) r.fail("particle id " + std::to_string(*repeated) + " appears twice");
    for (std::size_t a = 0; a < n; ++a) p.type[a] = r.i32();
    for (std::size_t a = 0; a < n; ++a) p.radius[a] = r.f64_at_least(0.0, true, "a radius");
    for (std::size_t a = 0; a < n; ++a) p.mass[a] = r.f64_at_least(0.0, true, "a mass");
    for (auto* v : {&p.x, &p.y, &p.vx, &p.vy, &p.omega, &p.fx, &p.fy, &p.torque})
      for (std::size_t a = 0; a < n; ++a) (*v)[a] = r.finite_f64("a particle coordinate");
  }
  r.end_section(end, "PART");

  end = r.begin_section("LIST");
  {
    VerletList& l = s.list;
    const std::size_t np = r.count(4 + 4 + 1 + 5 * 8, "pair count");
    if (np > std::numeric_limits<std::uint32_t>::max() / 2)
      r.fail("pair count beyond 32-bit incident entries");
    l.resize(np);
    for (std::size_t c = 0; c < np; ++c) l.i[c] = r.i32();
    for (std::size_t c = 0; c < np; ++c) l.j[c] = r.i32();
    for (std::size_t c = 0; c < np; ++c) l.shift[c] = r.u8();
    for (auto* v : {&l.history_x, &l.history_y, &l.force_x, &l.force_y, &l.torque_unit})
      for (std::size_t c = 0; c < np; ++c) (*v)[c] = r.finite_f64("a pair's history or force");
    for (auto* v : {&l.incident_start, &l.incident}) {
      const std::size_t m = r.count(4, "incident array");
      v->resize(m);
      for (std::size_t k = 0; k < m; ++k) (*v)[k] = r.u32();
    }
    // Indices must stay inside the arrays they address (the engine does not check them).
    for (std::size_t c = 0; c < np; ++c) {
      if (l.i[c] < 0 || static_cast<std::size_t>(l.i[c]) >= n || l.j[c] < 0 ||
          static_cast<std::size_t>(l.j[c]) >= n || l.shift[c] >= kShiftCount)
        r.fail("pair " + std::to_string(c) + " refers to a missing particle or image");
    }
    const bool has_incidence = !l.incident_start.empty();
    if (has_incidence) {
      if (l.incident_start.size() != n + 1 || l.incident_start.front() != 0 ||
          l.incident_start.back() != l.incident.size())
        r.fail("incident index does not match the particle and pair counts");
      for (std::size_t a = 0; a < n; ++a)
        if (l.incident_start[a] > l.incident_start[a + 1]) r.fail("incident index not sorted");
    } else if (!l.incident.empty()) {
      r.fail("incident entries without an index");
    }
    if (has_incidence && l.incident.size() != 2 * np)
      r.fail("incident list does not hold two entries per pair");
    for (std::uint32_t e : l.incident)
      if ((e >> 1) >= np) r.fail("incident entry refers to a missing pair");
  }
  r.end_section(end, "LIST");

  end = r.begin_section("BULD");
  {
    NeighbourSearch::BuildState& b = s.build;
    b.built = r.boolean("built");
    b.builds = r.i64();
    if (b.builds < 0) r.fail("negative build count");
    // A build stores the box's offset then, in [0, Lx). Without a build (after
    // invalidate(), e.g. a rescaled box) it may be a stale one; it is still bounded, as the
    // reference that offset_near() unfolds the offset against.
    b.offset = r.finite_f64("the build's offset");
    if (b.built && !(b.offset >= 0.0 && b.offset < out.box.lx()))
      r.fail("the build's offset " + fmt::format("{}", b.offset) + " is not in [0, Lx)");
    if (!(std::fabs(b.offset) < 1048576.0 * out.box.lx()))
      r.fail("the build's offset " + fmt::format("{}", b.offset) + " is beyond 2^20 Lx");
    b.max_radius = r.f64_at_least(0.0, false, "the build's largest radius");
    for (auto* v : {&b.x, &b.y}) {
      const std::size_t m = r.count(8, "build positions");
      v->resize(m);
      for (std::size_t k = 0; k < m; ++k) (*v)[k] = r.finite_f64("a build position");
    }
  }
  r.end_section(end, "BULD");

  end = r.begin_section("STEP");
  s.step = r.step("the step");
  s.crossings = r.i64();
  s.forces_valid = r.boolean("forces_valid");
  r.end_section(end, "STEP");

  if (r.remaining() != 0) r.fail("unexpected bytes after the last section");
  // Forces valid means the list matches the particles (the next step uses it unchecked).
  if (s.forces_valid && (s.list.incident_start.size() != n + 1 || !s.build.built))
    r.fail("forces marked valid without a neighbour list");
  return out;
}

[[noreturn]] void write_failure(const std::string& path, const std::string& what, int err) {
  throw std::runtime_error("cannot write checkpoint " + path + ": " + what +
                           (err ? std::string(": ") + std::strerror(err) : std::string()));
}

}  // namespace

void write_checkpoint(const std::string& path, const Simulation& sim,
                      const std::string& profile_text) {
  const std::vector<std::uint8_t> bytes = encode(sim, profile_text);
  // A target that exists and is not a regular file (a device) cannot be replaced by a
  // rename: it is written in place (and a rename must never replace /dev/full).
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) write_failure(path, "cannot open", errno);
    const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() &&
                       std::fflush(f) == 0;
    const int err = wrote ? 0 : errno;
    if (std::fclose(f) != 0 || !wrote) write_failure(path, "write failed", err ? err : errno);
    return;
  }
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) write_failure(path, "cannot create " + tmp, errno);
  const bool wrote = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  int err = wrote ? 0 : errno;
  const bool flushed = wrote && std::fflush(f) == 0;
  if (wrote && !flushed) err = errno;
  // The data must be on disk before the rename makes it the checkpoint.
  const bool synced = flushed && ::fsync(::fileno(f)) == 0;
  if (flushed && !synced) err = errno;
  const bool closed = std::fclose(f) == 0;
  if (synced && !closed) err = errno;
  if (!(wrote && flushed && synced && closed)) {
    std::remove(tmp.c_str());
    write_failure(path, "writing " + tmp + " failed", err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    err = errno;
    std::remove(tmp.c_str());
    write_failure(path, "cannot rename " + tmp + " over it", err);
  }
  // Persist the rename itself (best effort: some file systems refuse fsync on directories).
  const std::string::size_type slash = path.find_last_of('/');
  const std::string dir =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

CheckpointContent read_checkpoint(const std::string& path) {
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(path, 0, "",
                     std::string("cannot open checkpoint") +
                         (errno ? std::string(": ") + std::strerror(errno) : ""));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path, 0, "", "error while reading the checkpoint");
  return decode(path, bytes);
}

Simulation restore_simulation(CheckpointContent content) {
  Simulation sim(content.snapshot.particles, content.box, content.settings, content.snapshot.step);
  sim.restore(std::move(content.snapshot));
  return sim;
}

}  // namespace dstmd
