// LAMMPS custom text dumps: writer in LAMMPS's exact layout, reader for tests and tools.
#include <dstmd/io/lammps_dump.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include <dstmd/core/input_error.hpp>

namespace dstmd {

namespace {

enum class Kind { integer, real };

// Value of column `name` for particle a; zero for the out-of-plane components.
struct ColumnSpec {
  const char* name;
  Kind kind;
  double (*value)(const Particles&, std::size_t);
};

const ColumnSpec kColumns[] = {
    {"id", Kind::integer, [](const Particles& p, std::size_t a) { return double(p.id[a]); }},
    {"type", Kind::integer, [](const Particles& p, std::size_t a) { return double(p.type[a]); }},
    {"radius", Kind::real, [](const Particles& p, std::size_t a) { return p.radius[a]; }},
    {"mass", Kind::real, [](const Particles& p, std::size_t a) { return p.mass[a]; }},
    {"x", Kind::real, [](const Particles& p, std::size_t a) { return p.x[a]; }},
    {"y", Kind::real, [](const Particles& p, std::size_t a) { return p.y[a]; }},
    {"vx", Kind::real, [](const Particles& p, std::size_t a) { return p.vx[a]; }},
    {"vy", Kind::real, [](const Particles& p, std::size_t a) { return p.vy[a]; }},
    {"omegaz", Kind::real, [](const Particles& p, std::size_t a) { return p.omega[a]; }},
    {"fx", Kind::real, [](const Particles& p, std::size_t a) { return p.fx[a]; }},
    {"fy", Kind::real, [](const Particles& p, std::size_t a) { return p.fy[a]; }},
    {"tqz", Kind::real, [](const Particles& p, std::size_t a) { return p.torque[a]; }},
    {"z", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
    {"vz", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
    {"fz", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
    {"tqx", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
    {"tqy", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
    {"omegax", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
    {"omegay", Kind::real, [](const Particles&, std::size_t) { return 0.0; }},
};

const ColumnSpec* find_column(const std::string& name) {
  for (const ColumnSpec& c : kColumns)
    if (name == c.name) return &c;
  return nullptr;
}

std::string known_columns() {
  std::string s;
  for (const ColumnSpec& c : kColumns) s += (s.empty() ? "" : " ") + std::string(c.name);
  return s;
}

}  // namespace

bool is_dump_column(const std::string& name) { return find_column(name) != nullptr; }

// ---------------------------------------------------------------------------------------
// Writer.

DumpWriter::DumpWriter(const std::string& path, std::vector<std::string> columns, bool overwrite,
                       bool append)
    : columns_(std::move(columns)), path_(path) {
  if (columns_.empty()) throw InputError(path, 0, "columns", "no dump columns given");
  for (const std::string& c : columns_)
    if (!is_dump_column(c))
      throw InputError(path, 0, "columns",
                       "unknown dump column '" + c + "'; expected one of: " + known_columns());
  // Exclusive create ("x") checks for an existing file and creates it in one step.
  const char* mode = append ? "a" : (overwrite ? "w" : "wx");
  f_ = std::fopen(path.c_str(), mode);
  if (!f_) {
    if (!append && !overwrite && errno == EEXIST)
      throw InputError(path, 0, "", "output file exists; refusing to overwrite it");
    throw InputError(path, 0, "", std::string("cannot open for writing: ") + std::strerror(errno));
  }
}

DumpWriter::~DumpWriter() {
  if (f_) std::fclose(f_);
}

void DumpWriter::write_frame(std::int64_t timestep, const Particles& p, const LeesEdwardsBox& box,
                             double offset) {
  std::vector<std::size_t> by_id(p.size());
  std::iota(by_id.begin(), by_id.end(), std::size_t{0});
  std::sort(by_id.begin(), by_id.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });

  // LAMMPS's triclinic dump header gives the bounding box of the tilted cell:
  // xlo_bound = xlo + min(0, xy), xhi_bound = xhi + max(0, xy), printed with %-1.16e.
  const double xy = offset;
  std::fprintf(f_, "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%zu\n",
               static_cast<long long>(timestep), p.size());
  std::fprintf(f_, "ITEM: BOX BOUNDS xy xz yz pp pp pp\n");
  std::fprintf(f_, "%-1.16e %-1.16e %-1.16e\n", 0.0 + std::min(0.0, xy),
               box.lx() + std::max(0.0, xy), xy);
  std::fprintf(f_, "%-1.16e %-1.16e %-1.16e\n", 0.0, box.ly(), 0.0);
  std::fprintf(f_, "%-1.16e %-1.16e %-1.16e\n", -0.5, 0.5, 0.0);
  std::fprintf(f_, "ITEM: ATOMS");
  std::vector<const ColumnSpec*> specs;
  for (const std::string& c : columns_) {
    specs.push_back(find_column(c));
    std::fprintf(f_, " %s", c.c_str());
  }
  std::fputc('\n', f_);
  for (const std::size_t a : by_id) {
    for (std::size_t k = 0; k < specs.size(); ++k) {
      if (k) std::fputc(' ', f_);
      if (specs[k]->kind == Kind::integer) {
        // Exact: ids and types are integers far below 2^53.
        std::fprintf(f_, "%lld", static_cast<long long>(specs[k]->value(p, a)));
      } else {
        std::fprintf(f_, "%.17g", specs[k]->value(p, a));
      }
    }
    std::fputc('\n', f_);
  }
  if (std::ferror(f_))
    throw std::runtime_error("cannot write dump file " + path_ + ": write failed: " +
                             std::strerror(errno ? errno : EIO));
}

void DumpWriter::flush() {
  if (std::fflush(f_) != 0)
    throw std::runtime_error("cannot write dump file " + path_ + ": write failed: " +
                             std::strerror(errno));
}

// ---------------------------------------------------------------------------------------
// Reader.

namespace {

class DumpParser {
 public:
  explicit DumpParser(const std::string& path) : path_(path), in_(path) {
    if (!in_) throw InputError(path, 0, "", std::string("cannot open: ") + std::strerror(errno));
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_, line_, "", what);
  }

  /// Next line; false at end of file.
  bool next(std::string& s) {
    if (!std::getline(in_, s)) return false;
    ++line_;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    return true;
  }
  std::string require(const char* what) {
    std::string s;
    if (!next(s)) {
      ++line_;
      fail(std::string("unexpected end of file: expected ") + what);
    }
    return s;
  }

  std::vector<double> numbers(const std::string& s, std::size_t min_count, std::size_t max_count,
                              const char* what) const {
    std::vector<double> v;
    std::istringstream in(s);
    for (std::string w; in >> w;) {
      const char* b = w.data();
      const char* e = b + w.size();
      if (b != e && *b == '+') ++b;
      double x = 0.0;
      const auto r = std::from_chars(b, e, x);
      if (r.ec != std::errc() || r.ptr != e)
        fail(std::string(what) + ": expected a number, found '" + w + "'");
      v.push_back(x);
    }
    if (v.size() < min_count || v.size() > max_count)
      fail(std::string(what) + ": expected " + std::to_string(min_count) +
           (min_count == max_count ? "" : " to " + std::to_string(max_count)) + " numbers, found " +
           std::to_string(v.size()));
    return v;
  }

  std::int64_t integer(const std::string& s, const char* what) const {
    const std::vector<double> v = numbers(s, 1, 1, what);
    // LAMMPS writes integers (bigint), read as doubles here: exact up to 2^53, and beyond
    // that the conversion to int64 would be undefined (found by tests/fuzz/fuzz_lammps_dump).
    if (v[0] != std::floor(v[0]) || std::fabs(v[0]) > 9007199254740992.0)
      fail(std::string(what) + ": expected an integer of magnitude at most 2^53, found '" + s +
           "'");
    return static_cast<std::int64_t>(v[0]);
  }

 private:
  std::string path_;
  std::ifstream in_;
  int line_ = 0;
};

bool starts_with(const std::string& s, const char* prefix) {
  return s.compare(0, std::strlen(prefix), prefix) == 0;
}

void read_box(DumpParser& ps, const std::string& item, DumpFrame& f) {
  const bool triclinic = item.find("xy") != std::string::npos;
  const std::size_t n = triclinic ? 3 : 2;
  const auto x = ps.numbers(ps.require("x bounds"), n, n, "x box bounds");
  const auto y = ps.numbers(ps.require("y bounds"), n, n, "y box bounds");
  ps.numbers(ps.require("z bounds"), n, n, "z box bounds");
  f.xy = triclinic ? x[2] : 0.0;
  // Undo LAMMPS's bounding-box convention (xz = yz = 0 in 2D).
  f.xlo = x[0] - std::min(0.0, f.xy);
  f.xhi = x[1] - std::max(0.0, f.xy);
  f.ylo = y[0];
  f.yhi = y[1];
}

void read_atoms(DumpParser& ps, const std::string& item, std::int64_t natoms, DumpFrame& f) {
  std::istringstream in(item.substr(std::strlen("ITEM: ATOMS")));
  for (std::string c; in >> c;) f.columns.push_back(c);
  if (f.columns.empty()) ps.fail("ITEM: ATOMS without column names");
  // Rows are added as they are read: the declared count alone must not size an allocation
  // (a corrupt "NUMBER OF ATOMS" of 1e9 asked for 24 GB; found by tests/fuzz/fuzz_lammps_dump).
  std::vector<std::vector<double>> rows;
  for (std::int64_t a = 0; a < natoms; ++a)
    rows.push_back(
        ps.numbers(ps.require("an atom row"), f.columns.size(), f.columns.size(), "atom row"));
  const auto id_col = std::find(f.columns.begin(), f.columns.end(), "id");
  if (id_col != f.columns.end()) {
    const std::size_t k = static_cast<std::size_t>(id_col - f.columns.begin());
    std::stable_sort(rows.begin(), rows.end(),
                     [k](const auto& a, const auto& b) { return a[k] < b[k]; });
  }
  for (std::size_t k = 0; k < f.columns.size(); ++k) {
    auto& v = f.values[f.columns[k]];
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(r[k]);
  }
}

}  // namespace

std::vector<DumpFrame> read_lammps_dump(const std::string& path) {
  DumpParser ps(path);
  std::vector<DumpFrame> frames;
  std::int64_t natoms = -1;
  std::string s;
  while (ps.next(s)) {
    if (s.find_first_not_of(" \t") == std::string::npos) continue;
    if (s == "ITEM: TIMESTEP") {
      frames.emplace_back();
      frames.back().timestep = ps.integer(ps.require("the timestep"), "timestep");
      natoms = -1;
      continue;
    }
    if (frames.empty()) ps.fail("expected 'ITEM: TIMESTEP', found '" + s + "'");
    DumpFrame& f = frames.back();
    if (s == "ITEM: NUMBER OF ATOMS") {
      natoms = ps.integer(ps.require("the number of atoms"), "number of atoms");
      if (natoms < 0) ps.fail("negative number of atoms");
    } else if (starts_with(s, "ITEM: BOX BOUNDS")) {
      read_box(ps, s, f);
    } else if (starts_with(s, "ITEM: ATOMS")) {
      if (natoms < 0) ps.fail("ITEM: ATOMS before ITEM: NUMBER OF ATOMS");
      read_atoms(ps, s, natoms, f);
    } else if (s == "ITEM: TIME" || s == "ITEM: UNITS") {
      ps.require("the value");  // dump_modify time/units: not needed
    } else {
      ps.fail("expected an ITEM: line, found '" + s + "'");
    }
  }
  return frames;
}

// ---------------------------------------------------------------------------------------
// Comparison with a reference frame.

namespace {

double particle_value(const Particles& p, std::size_t a, const std::string& column) {
  const ColumnSpec* c = find_column(column);
  if (!c) throw std::invalid_argument("unknown column '" + column + "'");
  return c->value(p, a);
}

double root_mean_square(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}

}  // namespace

FrameDeviation compare_with_dump_frame(const DumpFrame& reference, const Particles& p, double lx,
                                       double ly, double unfold_offset, double boundary_velocity,
                                       const std::vector<std::string>& columns) {
  const auto column = [&](const std::string& name) -> const std::vector<double>& {
    const auto it = reference.values.find(name);
    if (it == reference.values.end())
      throw std::invalid_argument("reference frame has no column '" + name + "'");
    return it->second;
  };
  const std::vector<double>& ref_id = column("id");
  const std::vector<double>& ref_y = column("y");
  if (ref_id.size() != p.size())
    throw std::invalid_argument("reference frame has " + std::to_string(ref_id.size()) +
                                " atoms, the state " + std::to_string(p.size()));
  std::map<std::int64_t, std::size_t> row_of;
  for (std::size_t r = 0; r < ref_id.size(); ++r) row_of[static_cast<std::int64_t>(ref_id[r])] = r;

  FrameDeviation dev;
  std::map<std::string, double> scale;
  for (const std::string& c : columns) {
    scale[c] = root_mean_square(column(c));
    dev.max_relative[c] = 0.0;
    dev.worst_id[c] = 0;
  }
  for (std::size_t a = 0; a < p.size(); ++a) {
    const auto it = row_of.find(p.id[a]);
    if (it == row_of.end())
      throw std::invalid_argument("atom id " + std::to_string(p.id[a]) + " not in the frame");
    const std::size_t r = it->second;
    const long k = std::lround((p.y[a] - ref_y[r]) / ly);
    if (k != 0) ++dev.unfolded;
    dev.max_abs_image = std::max(dev.max_abs_image, static_cast<int>(std::labs(k)));
    for (const std::string& c : columns) {
      const double b = column(c)[r];
      double diff = particle_value(p, a, c) - b;
      if (c == "x") {
        diff -= static_cast<double>(k) * unfold_offset;
        diff -= lx * std::round(diff / lx);
      } else if (c == "y") {
        diff -= static_cast<double>(k) * ly;
      } else if (c == "vx") {
        diff -= static_cast<double>(k) * boundary_velocity;
      }
      const double denom = std::max(std::fabs(b), scale[c]);
      const double rel = diff == 0.0 ? 0.0 : std::fabs(diff) / denom;
      if (rel > dev.max_relative[c]) {
        dev.max_relative[c] = rel;
        dev.worst_id[c] = p.id[a];
      }
    }
  }
  return dev;
}

}  // namespace dstmd
