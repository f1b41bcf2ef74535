// LAMMPS data files, atom_style sphere, 2D (see lammps_data.hpp for the conventions).
#include <dstmd/io/lammps_data.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <stdexcept>
#include <sys/stat.h>
#include <unistd.h>
#include <fstream>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <dstmd/core/input_error.hpp>
#include <dstmd/neighbour/tangential_history_map.hpp>
#include "deep_overlap.hpp"

namespace dstmd {

double sphere_mass_from_density(double density, double diameter) {
  // LAMMPS AtomVecSphere: radius = 0.5 * diameter; rmass = density, then
  // rmass *= 4.0*MY_PI/3.0 * radius*radius*radius (the product evaluated left to right).
  const double r = 0.5 * diameter;
  return density * (4.0 * M_PI / 3.0 * r * r * r);
}

double sphere_density_for_mass(double mass, double diameter) {
  // LAMMPS write_data divides by the same volume factor. The quotient usually survives the
  // multiplication back; try its neighbours in case it does not. About one mass in ten
  // (arbitrary doubles) cannot be hit by any density, then the nearest is returned.
  const double r = 0.5 * diameter;
  const double guess = mass / (4.0 * M_PI / 3.0 * r * r * r);
  double best = guess;
  double best_error = std::fabs(sphere_mass_from_density(guess, diameter) - mass);
  for (const double toward : {HUGE_VAL, -HUGE_VAL}) {
    const double d = std::nextafter(guess, toward);
    const double e = std::fabs(sphere_mass_from_density(d, diameter) - mass);
    if (e < best_error) {
      best = d;
      best_error = e;
    }
  }
  return best;
}

namespace {

// ---------------------------------------------------------------------------------------
// Lexing: one line of the file, comment stripped, split on blanks.

struct Line {
  int number = 0;       // 1-based line number in the file
  std::string raw;      // as in the file
  std::string text;     // without the comment
  std::string comment;  // text after '#', trimmed
  std::vector<std::string> words;
};

std::vector<std::string> split_words(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

Line lex_line(int number, const std::string& raw) {
  Line l;
  l.number = number;
  l.raw = raw;
  const auto hash = raw.find('#');
  l.text = raw.substr(0, hash);
  if (hash != std::string::npos) l.comment = trim(raw.substr(hash + 1));
  l.words = split_words(l.text);
  return l;
}

// ---------------------------------------------------------------------------------------
// Numbers: the whole field must be consumed; nan and inf are rejected.

/// from_chars (exact, locale independent) over the whole word; a leading '+' is allowed.
template <class T>
bool parse_whole(const std::string& w, T& v) {
  const char* b = w.data();
  const char* e = b + w.size();
  if (b != e && *b == '+') ++b;
  const auto res = std::from_chars(b, e, v);
  return res.ec == std::errc() && res.ptr == e;
}

class Parser {
 public:
  explicit Parser(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(int line, const std::string& what) const {
    throw InputError(path_, line, "", what);
  }

  double real(const Line& l, std::size_t k, const char* field) const {
    double v = 0.0;
    if (!parse_whole(l.words[k], v) || !std::isfinite(v))
      fail(l.number, std::string("expected a finite number for ") + field + " (column " +
                         std::to_string(k + 1) + "), found '" + l.words[k] + "'");
    return v;
  }

  std::int64_t integer(const Line& l, std::size_t k, const char* field) const {
    std::int64_t v = 0;
    if (!parse_whole(l.words[k], v))
      fail(l.number, std::string("expected an integer for ") + field + " (column " +
                         std::to_string(k + 1) + "), found '" + l.words[k] + "'");
    return v;
  }

  void expect_columns(const Line& l, std::initializer_list<std::size_t> allowed,
                      const char* what) const {
    for (std::size_t n : allowed)
      if (l.words.size() == n) return;
    std::string list;
    for (std::size_t n : allowed) list += (list.empty() ? "" : " or ") + std::to_string(n);
    fail(l.number, std::string(what) + ": expected " + list + " columns, found " +
                       std::to_string(l.words.size()) + " ('" + trim(l.text) + "')");
  }

 private:
  std::string path_;
};

// ---------------------------------------------------------------------------------------
// Header.

struct Header {
  std::optional<std::int64_t> atoms;
  std::int64_t atom_types = 0;
  std::optional<std::pair<double, double>> x, y, z;
  std::optional<double> xy;
  int end_line = 0;  // first line after the header (a section keyword or EOF)
};

bool ends_with(const std::vector<std::string>& w, std::initializer_list<const char*> tail) {
  if (w.size() < tail.size()) return false;
  std::size_t k = w.size() - tail.size();
  for (const char* t : tail)
    if (w[k++] != t) return false;
  return true;
}

// Header counts that only other atom styles use; accepted when zero.
bool is_foreign_count(const std::vector<std::string>& w) {
  static const char* singles[] = {"bonds",      "angles", "dihedrals", "impropers",
                                  "ellipsoids", "lines",  "triangles", "bodies"};
  static const char* typed[] = {"bond", "angle", "dihedral", "improper"};
  if (w.size() == 2)
    for (const char* s : singles)
      if (w[1] == s) return true;
  if (w.size() == 3 && w[2] == "types")
    for (const char* s : typed)
      if (w[1] == s) return true;
  if (w.size() == 5 && w[1] == "extra" && w[3] == "per" && w[4] == "atom") return true;
  return false;
}

const std::vector<std::string>& section_keywords() {
  static const std::vector<std::string> k = {
      "Atoms",  "Velocities",  "Masses",       "Pair Coeffs",     "PairIJ Coeffs",  "Bonds",
      "Angles", "Dihedrals",   "Impropers",    "Ellipsoids",      "Lines",          "Triangles",
      "Bodies", "Bond Coeffs", "Angle Coeffs", "Dihedral Coeffs", "Improper Coeffs"};
  return k;
}

std::string section_name(const Line& l) {
  std::string s;
  for (const auto& w : l.words) s += (s.empty() ? "" : " ") + w;
  for (const auto& k : section_keywords())
    if (s == k) return k;
  return "";
}

Header parse_header(const Parser& ps, const std::vector<Line>& lines, std::size_t& pos) {
  Header h;
  for (; pos < lines.size(); ++pos) {
    const Line& l = lines[pos];
    const auto& w = l.words;
    if (w.empty()) continue;
    if (!section_name(l).empty()) break;
    if (w.size() == 2 && w[1] == "atoms") {
      h.atoms = ps.integer(l, 0, "the atom count");
    } else if (w.size() == 3 && w[1] == "atom" && w[2] == "types") {
      h.atom_types = ps.integer(l, 0, "the atom type count");
    } else if (w.size() == 4 && ends_with(w, {"xlo", "xhi"})) {
      h.x = {ps.real(l, 0, "xlo"), ps.real(l, 1, "xhi")};
    } else if (w.size() == 4 && ends_with(w, {"ylo", "yhi"})) {
      h.y = {ps.real(l, 0, "ylo"), ps.real(l, 1, "yhi")};
    } else if (w.size() == 4 && ends_with(w, {"zlo", "zhi"})) {
      h.z = {ps.real(l, 0, "zlo"), ps.real(l, 1, "zhi")};
    } else if (w.size() == 6 && ends_with(w, {"xy", "xz", "yz"})) {
      h.xy = ps.real(l, 0, "xy");
      if (ps.real(l, 1, "xz") != 0.0 || ps.real(l, 2, "yz") != 0.0)
        ps.fail(l.number, "2D box: expected xz = yz = 0, found '" + trim(l.text) + "'");
    } else if (is_foreign_count(w)) {
      if (ps.integer(l, 0, "a count") != 0)
        ps.fail(l.number, "atom_style sphere has no " + trim(l.text.substr(l.text.find(w[1]))) +
                              ": expected 0, found " + w[0]);
    } else {
      ps.fail(l.number,
              "expected a header line (N atoms, N atom types, lo hi xlo xhi, ylo yhi, "
              "zlo zhi, xy xz yz) or a section keyword, found '" +
                  trim(l.text) + "'");
    }
  }
  h.end_line = pos < lines.size() ? lines[pos].number : (lines.empty() ? 0 : lines.back().number);
  return h;
}

void validate_header(const Parser& ps, const Header& h) {
  const int at = h.end_line;
  if (!h.atoms) ps.fail(at, "header ended without the 'N atoms' line");
  if (*h.atoms <= 0)
    ps.fail(at, "expected a positive atom count, found " + std::to_string(*h.atoms));
  if (h.atom_types <= 0) ps.fail(at, "header ended without a positive 'N atom types' line");
  if (!h.x) ps.fail(at, "header ended without the 'xlo xhi' box line");
  if (!h.y) ps.fail(at, "header ended without the 'ylo yhi' box line");
  if (!(h.x->second > h.x->first)) ps.fail(at, "expected xhi > xlo");
  if (!(h.y->second > h.y->first)) ps.fail(at, "expected yhi > ylo");
  if (h.z && !(h.z->first < 0.0 && h.z->second > 0.0))
    ps.fail(at, "2D box: expected zlo < 0 < zhi");
}

// ---------------------------------------------------------------------------------------
// Sections.

/// The data lines of the section that starts at lines[pos] (its keyword line): exactly
/// `count` non-blank lines, after which the next non-blank line must be a keyword or EOF.
std::vector<const Line*> section_lines(const Parser& ps, const std::vector<Line>& lines,
                                       std::size_t& pos, std::int64_t count,
                                       const std::string& name) {
  const int keyword_line = lines[pos].number;
  ++pos;
  std::vector<const Line*> out;
  for (; pos < lines.size() && static_cast<std::int64_t>(out.size()) < count; ++pos) {
    const Line& l = lines[pos];
    if (l.words.empty()) continue;
    if (!section_name(l).empty())
      ps.fail(l.number, name + " section (line " + std::to_string(keyword_line) + "): expected " +
                            std::to_string(count) + " lines, found " + std::to_string(out.size()) +
                            " before '" + trim(l.text) + "'");
    out.push_back(&l);
  }
  if (static_cast<std::int64_t>(out.size()) < count)
    ps.fail(lines.empty() ? 0 : lines.back().number,
            name + " section (line " + std::to_string(keyword_line) + "): expected " +
                std::to_string(count) + " lines, found " + std::to_string(out.size()) +
                " before the end of the file");
  for (; pos < lines.size(); ++pos) {
    const Line& l = lines[pos];
    if (l.words.empty()) continue;
    if (section_name(l).empty())
      ps.fail(l.number, name + " section (line " + std::to_string(keyword_line) + "): expected " +
                            std::to_string(count) + " lines (the header's count), found more: '" +
                            trim(l.text) + "'");
    break;
  }
  return out;
}

struct AtomRecord {
  int line;
  std::int64_t id;
  std::int32_t type;
  double diameter, density, x, y;
  std::int32_t ix, iy;
};

AtomRecord parse_atom(const Parser& ps, const Line& l, const Header& h) {
  ps.expect_columns(l, {7, 10}, "Atoms (sphere: id type diameter density x y z [ix iy iz])");
  AtomRecord a{};
  a.line = l.number;
  a.id = ps.integer(l, 0, "the atom id");
  if (a.id <= 0 || a.id > TangentialHistoryMap::kMaxId)
    ps.fail(l.number, "expected an atom id in 1.." + std::to_string(TangentialHistoryMap::kMaxId) +
                          " (the tangential history is keyed by id pairs), found " + l.words[0]);
  const std::int64_t type = ps.integer(l, 1, "the atom type");
  if (type < 1 || type > h.atom_types)
    ps.fail(l.number, "expected an atom type in 1.." + std::to_string(h.atom_types) + ", found " +
                          l.words[1]);
  a.type = static_cast<std::int32_t>(type);
  a.diameter = ps.real(l, 2, "the diameter");
  if (!(a.diameter > 0.0)) ps.fail(l.number, "expected a positive diameter, found " + l.words[2]);
  a.density = ps.real(l, 3, "the density");
  if (!(a.density > 0.0)) ps.fail(l.number, "expected a positive density, found " + l.words[3]);
  a.x = ps.real(l, 4, "x");
  a.y = ps.real(l, 5, "y");
  if (ps.real(l, 6, "z") != 0.0) ps.fail(l.number, "2D: expected z = 0, found " + l.words[6]);
  if (l.words.size() == 10) {
    const std::int64_t ix = ps.integer(l, 7, "the image flag ix");
    const std::int64_t iy = ps.integer(l, 8, "the image flag iy");
    ps.integer(l, 9, "the image flag iz");
    const std::int64_t limit = 1 << 20;  // LAMMPS's default image-flag range (IMGMAX)
    if (std::llabs(ix) >= limit || std::llabs(iy) >= limit)
      ps.fail(l.number, "image flag out of range (|i| < 2^20)");
    a.ix = static_cast<std::int32_t>(ix);
    a.iy = static_cast<std::int32_t>(iy);
  }
  return a;
}

/// LAMMPS's read_data maps an atom that lies outside the periodic box into it without
/// touching its velocity (Domain::remap). Do the same in y, so that LAMMPS and dstmd start
/// from the same state; x is left as given (the engine wraps it, no velocity jump in x).
void remap_like_read_data(const Parser& ps, AtomRecord& a, double lx, double ly, double tilt) {
  // x may lie up to one box length outside as y may (the engine wraps it at its first
  // list build); farther out it is not a periodic image but a broken file.
  if (a.x < -lx || a.x >= 2.0 * lx)
    ps.fail(a.line, "atom " + std::to_string(a.id) +
                        " lies more than one box length outside "
                        "the box in x (x - xlo = " +
                        std::to_string(a.x) + ", Lx = " + std::to_string(lx) +
                        "); atoms must lie within [xlo - Lx, xhi + Lx)");
  if (a.y < -ly || a.y >= 2.0 * ly)
    ps.fail(a.line, "atom " + std::to_string(a.id) +
                        " lies more than one box length outside "
                        "the box in y (y - ylo = " +
                        std::to_string(a.y) + ", Ly = " + std::to_string(ly) + ")");
  if (a.y >= ly) {
    a.y -= ly;
    a.x -= tilt;
  } else if (a.y < 0.0) {
    a.y += ly;
    a.x += tilt;
    if (a.y >= ly) a.y = 0.0;  // -tiny + Ly rounded up to Ly
  }
}

}  // namespace

void refuse_deep_overlaps(const LammpsData& d, const std::string& path) {
  const Parser ps(path);
  const Particles& p = d.particles;
  const auto line = [&](std::size_t k) { return k < d.atom_line.size() ? d.atom_line[k] : 0; };
  const auto pair = find_deep_overlap(p, d.lx, d.ly, d.tilt, kDeepOverlapFraction);
  if (!pair) return;
  const auto [i, j] = *pair;
  char distance[64], sum[64];
  double dy = p.y[i] - p.y[j];
  const double ky = std::round(dy / d.ly);
  dy -= ky * d.ly;
  double dx = p.x[i] - p.x[j] - ky * d.tilt;
  dx -= d.lx * std::round(dx / d.lx);
  std::snprintf(distance, sizeof distance, "%.6g", std::sqrt(dx * dx + dy * dy));
  std::snprintf(sum, sizeof sum, "%.6g", p.radius[i] + p.radius[j]);
  ps.fail(line(j), "atoms " + std::to_string(p.id[i]) + " (line " + std::to_string(line(i)) +
                        ") and " + std::to_string(p.id[j]) + " (line " +
                        std::to_string(line(j)) + ") have centres " + distance +
                        " apart, less than half their radii sum " + sum +
                        ": coincident or nearly coincident disks, where the contact law has no "
                        "meaning (a compressed or sheared packing overlaps by at most about a "
                        "tenth of the radii sum)");
}

namespace {

void fill_atoms(const Parser& ps, const std::vector<const Line*>& rows, const Header& h,
                LammpsData& d, std::unordered_map<std::int64_t, std::size_t>& index) {
  d.atom_line.assign(rows.size(), 0);
  Particles& p = d.particles;
  p.resize(rows.size());
  d.image_x.assign(rows.size(), 0);
  d.image_y.assign(rows.size(), 0);
  std::unordered_map<std::int64_t, int> first_line;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    AtomRecord a = parse_atom(ps, *rows[k], h);
    const auto [it, fresh] = first_line.emplace(a.id, a.line);
    if (!fresh)
      ps.fail(a.line, "duplicate atom id " + std::to_string(a.id) + " (first on line " +
                          std::to_string(it->second) + ")");
    a.x -= d.xlo;
    a.y -= d.ylo;
    remap_like_read_data(ps, a, d.lx, d.ly, d.tilt);
    d.atom_line[k] = a.line;
    index[a.id] = k;
    p.id[k] = a.id;
    p.type[k] = a.type;
    p.radius[k] = 0.5 * a.diameter;
    p.mass[k] = sphere_mass_from_density(a.density, a.diameter);
    p.x[k] = a.x;
    p.y[k] = a.y;
    d.image_x[k] = a.ix;
    d.image_y[k] = a.iy;
  }
}

void fill_velocities(const Parser& ps, const std::vector<const Line*>& rows,
                     const std::unordered_map<std::int64_t, std::size_t>& index, Particles& p) {
  std::vector<int> seen(p.size(), 0);
  for (const Line* l : rows) {
    ps.expect_columns(*l, {7}, "Velocities (id vx vy vz wx wy wz)");
    const std::int64_t id = ps.integer(*l, 0, "the atom id");
    const auto it = index.find(id);
    if (it == index.end())
      ps.fail(l->number, "velocity for atom id " + l->words[0] + ", which is not in Atoms");
    if (seen[it->second])
      ps.fail(l->number, "duplicate velocity for atom id " + l->words[0] + " (first on line " +
                             std::to_string(seen[it->second]) + ")");
    seen[it->second] = l->number;
    const double vx = ps.real(*l, 1, "vx"), vy = ps.real(*l, 2, "vy");
    const double vz = ps.real(*l, 3, "vz"), wx = ps.real(*l, 4, "wx");
    const double wy = ps.real(*l, 5, "wy"), wz = ps.real(*l, 6, "wz");
    if (vz != 0.0 || wx != 0.0 || wy != 0.0)
      ps.fail(l->number, "2D: expected vz = wx = wy = 0, found " + l->words[3] + " " + l->words[4] +
                             " " + l->words[5]);
    p.vx[it->second] = vx;
    p.vy[it->second] = vy;
    p.omega[it->second] = wz;
  }
}

std::int64_t timestep_from_title(const Parser& ps, const std::string& title) {
  // LAMMPS write_data: "LAMMPS data file via write_data, version ..., timestep = N".
  const auto at = title.find("timestep =");
  if (at == std::string::npos) return 0;
  const std::string rest = title.substr(at + 10);
  std::istringstream in(rest);
  std::int64_t n = 0;
  if (in >> n) {
    // Checkpoints hold steps as doubles: the run must stay within +-kMaxStep.
    if (n < -kMaxStep || n > kMaxStep)
      ps.fail(1, "timestep " + std::to_string(n) + " in the title is beyond +-2^53 = " +
                     std::to_string(kMaxStep) + ", the step range of a run");
    return n;
  }
  // Digits that do not fit in 64 bits (the stream saturates and fails).
  const std::size_t digit = rest.find_first_not_of(" \t");
  if (digit != std::string::npos && (std::isdigit(static_cast<unsigned char>(rest[digit])) ||
                                     rest[digit] == '-' || rest[digit] == '+'))
    ps.fail(1, "timestep in the title is beyond the range of a 64-bit integer");
  return 0;
}

std::vector<Line> read_lines(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "", std::string("cannot open: ") + std::strerror(errno));
  std::vector<Line> lines;
  std::string raw;
  for (int n = 1; std::getline(in, raw); ++n) lines.push_back(lex_line(n, raw));
  return lines;
}

}  // namespace

LammpsData read_lammps_data(const std::string& path) {
  const Parser ps(path);
  const std::vector<Line> lines = read_lines(path);
  if (lines.empty()) ps.fail(0, "empty file: expected a LAMMPS data file");
  LammpsData d;
  // The first line is always a title (LAMMPS skips it).
  d.timestep = timestep_from_title(ps, lines[0].raw);
  std::size_t pos = 1;
  const Header h = parse_header(ps, lines, pos);
  validate_header(ps, h);
  d.xlo = h.x->first;
  d.ylo = h.y->first;
  d.lx = h.x->second - h.x->first;
  d.ly = h.y->second - h.y->first;
  d.tilt = h.xy.value_or(0.0);

  std::unordered_map<std::int64_t, std::size_t> index;
  std::vector<const Line*> velocity_rows;
  int velocity_line = 0;
  bool have_atoms = false;
  while (pos < lines.size()) {
    const Line& l = lines[pos];
    if (l.words.empty()) {
      ++pos;
      continue;
    }
    const std::string name = section_name(l);
    if (name == "Atoms") {
      if (have_atoms) ps.fail(l.number, "second Atoms section");
      if (!l.comment.empty() && split_words(l.comment)[0] != "sphere")
        ps.fail(l.number, "expected 'Atoms # sphere', found atom style '" + l.comment + "'");
      fill_atoms(ps, section_lines(ps, lines, pos, *h.atoms, name), h, d, index);
      have_atoms = true;
    } else if (name == "Velocities") {
      if (velocity_line) ps.fail(l.number, "second Velocities section");
      velocity_line = l.number;
      velocity_rows = section_lines(ps, lines, pos, *h.atoms, name);
    } else if (name == "Masses" || name == "Pair Coeffs" || name == "PairIJ Coeffs") {
      // Per-type coefficients do not describe the particles (sphere masses come from the
      // densities); skip them.
      const std::int64_t n =
          name == "PairIJ Coeffs" ? h.atom_types * (h.atom_types + 1) / 2 : h.atom_types;
      section_lines(ps, lines, pos, n, name);
    } else if (!name.empty()) {
      ps.fail(l.number, "section '" + name +
                            "' is not supported for atom_style sphere "
                            "(expected Atoms, Velocities, Masses or Pair Coeffs)");
    } else {
      ps.fail(l.number,
              "expected a section keyword (Atoms, Velocities, ...), found '" + trim(l.text) + "'");
    }
  }
  if (!have_atoms) ps.fail(h.end_line, "no Atoms section");
  // Velocities may come before Atoms: apply them once all ids are known.
  if (velocity_line) fill_velocities(ps, velocity_rows, index, d.particles);
  d.has_velocities = velocity_line != 0;
  return d;
}

// ---------------------------------------------------------------------------------------
// Writing.

namespace {

/// LAMMPS refuses |xy| > Lx/2 at read_data; every tilt differing by a multiple of Lx is
/// the same Lees–Edwards geometry.
double tilt_within_half_box(double offset, double lx) {
  double t = std::fmod(offset, lx);
  if (t > 0.5 * lx) t -= lx;
  if (t < -0.5 * lx) t += lx;
  return t;
}

[[noreturn]] void write_failure(const std::string& path, const std::string& what, int err) {
  throw std::runtime_error("cannot write data file " + path + ": " + what +
                           (err ? std::string(": ") + std::strerror(err) : std::string()));
}

/// Where the text goes first: a temporary file beside the target, renamed (or, without
/// overwrite, linked) over it once complete and on disk, so that a failed write (a full
/// disk) leaves the old file as it was. A target that exists and is not a regular file (a
/// device: /dev/full, /dev/null) is written in place: it cannot be replaced.
struct DataFileTarget {
  std::string path, tmp;
  bool in_place = false;
};

DataFileTarget data_file_target(const std::string& path, bool overwrite) {
  struct stat st {};
  const bool exists = ::stat(path.c_str(), &st) == 0;
  if (exists && !overwrite)
    throw InputError(path, 0, "", "output file exists; refusing to overwrite it");
  DataFileTarget t;
  t.path = path;
  t.in_place = exists && !S_ISREG(st.st_mode);
  t.tmp = t.in_place ? path : path + ".tmp";
  return t;
}

/// Closes f (fsync first unless in place), then moves the temporary file over the target.
void commit_data_file(std::FILE* f, const DataFileTarget& t, bool overwrite) {
  int err = std::ferror(f) ? (errno ? errno : EIO) : 0;
  bool ok = err == 0;
  if (ok && std::fflush(f) != 0) ok = false, err = errno;
  if (ok && !t.in_place && ::fsync(::fileno(f)) != 0) ok = false, err = errno;
  if (std::fclose(f) != 0 && ok) ok = false, err = errno;
  if (!ok) {
    if (!t.in_place) std::remove(t.tmp.c_str());
    write_failure(t.path, t.in_place ? "write failed" : "writing " + t.tmp + " failed", err);
  }
  if (t.in_place) return;
  if (overwrite) {
    if (std::rename(t.tmp.c_str(), t.path.c_str()) != 0) {
      err = errno;
      std::remove(t.tmp.c_str());
      write_failure(t.path, "cannot rename " + t.tmp + " over it", err);
    }
  } else {
    // link() refuses an existing target atomically, as fopen "wx" did.
    if (::link(t.tmp.c_str(), t.path.c_str()) != 0) {
      err = errno;
      std::remove(t.tmp.c_str());
      if (err == EEXIST)
        throw InputError(t.path, 0, "", "output file exists; refusing to overwrite it");
      write_failure(t.path, "cannot link " + t.tmp + " to it", err);
    }
    std::remove(t.tmp.c_str());
  }
  // Persist the rename (best effort: some file systems refuse fsync on directories).
  const std::string::size_type slash = t.path.find_last_of('/');
  const std::string dir =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : t.path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace

void write_lammps_data(const std::string& path, const Particles& p, const LeesEdwardsBox& box,
                       double offset, std::int64_t timestep, bool overwrite) {
  std::int32_t types = 1;
  for (std::size_t a = 0; a < p.size(); ++a) {
    if (p.type[a] < 1) throw std::invalid_argument("LAMMPS atom types start at 1");
    types = std::max(types, p.type[a]);
  }
  const double lx = box.lx(), ly = box.ly();
  // A particle outside [0, Ly) (it moved since the last list build) is written as its
  // image in the cell: LAMMPS's read_data would move it without the vx jump. The image is
  // taken in the geometry both programs would wrap it with at their next list build, the
  // offset of the previous step (SPEC.md section 2), so a continuation is unchanged.
  const double wrap_offset = offset - box.step_displacement();
  const double vb = box.boundary_velocity();

  const DataFileTarget target = data_file_target(path, overwrite);
  std::FILE* f = std::fopen(target.tmp.c_str(), "w");
  if (!f) write_failure(path, "cannot create " + target.tmp, errno);
  std::fprintf(f, "LAMMPS data file written by dstmd, timestep = %lld\n\n",
               static_cast<long long>(timestep));
  std::fprintf(f, "%zu atoms\n%d atom types\n\n", p.size(), types);
  std::fprintf(f, "0 %.17g xlo xhi\n0 %.17g ylo yhi\n-0.5 0.5 zlo zhi\n", lx, ly);
  std::fprintf(f, "%.17g 0 0 xy xz yz\n\nAtoms # sphere\n\n", tilt_within_half_box(offset, lx));
  std::vector<double> vx(p.size());
  for (std::size_t a = 0; a < p.size(); ++a) {
    double x = p.x[a], y = p.y[a];
    vx[a] = p.vx[a];
    for (; y >= ly; y -= ly, x -= wrap_offset, vx[a] -= vb) {
    }
    for (; y < 0.0; y += ly, x += wrap_offset, vx[a] += vb) {
    }
    const double diameter = 2.0 * p.radius[a];
    std::fprintf(f, "%lld %d %.17g %.17g %.17g %.17g 0 0 0 0\n", static_cast<long long>(p.id[a]),
                 p.type[a], diameter, sphere_density_for_mass(p.mass[a], diameter), x, y);
  }
  std::fprintf(f, "\nVelocities\n\n");
  for (std::size_t a = 0; a < p.size(); ++a)
    std::fprintf(f, "%lld %.17g %.17g 0 0 0 %.17g\n", static_cast<long long>(p.id[a]), vx[a],
                 p.vy[a], p.omega[a]);
  commit_data_file(f, target, overwrite);
}

}  // namespace dstmd
