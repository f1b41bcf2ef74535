// Run profiles: parsing, validation, overrides and canonical text (see profile.hpp).
//
// Decisions:
// - The document is read with toml11 into ordered maps; every section and key is checked
//   against one schema table below, so unknown keys can never slip through.
// - Integer keys (steps, every, n, seed, ...) accept a float only if it is finite and exactly
//   integral (steps = 2e5 is convenient for long runs); 1.5 is a type error. Number keys
//   accept integers (kn = 1).
// - `--set a.b=v`: v is parsed as a TOML value; if that fails it is taken as a bare string
//   (system.lammps_data=x.data). The value is then validated like one from the file and
//   its messages name "--set a.b=v" instead of file:line.
// - RunProfile::text is the final document emitted in schema order (not the input text):
//   comments and formatting do not matter when a resume compares profiles.
#include <dstmd/app/profile.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <sstream>
#include <toml.hpp>

#include <dstmd/kernels/dispatch.hpp>
#include <dstmd/io/lammps_dump.hpp>

namespace dstmd {
namespace {

namespace fs = std::filesystem;
using Value = toml::basic_value<toml::discard_comments, std::map, std::vector>;
using Table = Value::table_type;

const std::string kSetPrefix = "--set ";

// ---------------------------------------------------------------------------------------
// Schema

struct SectionSchema {
  std::string name;               ///< dotted: "contact", "output.dump"
  std::vector<std::string> keys;  ///< in emission order
};

const std::vector<SectionSchema>& schema() {
  static const std::vector<SectionSchema> s = {
      {"system",
       {"lammps_data", "n", "phi", "size_ratio", "small_fraction", "small_radius", "seed",
        "aspect"}},
      {"contact", {"kn", "kt", "gamma_n", "gamma_t", "mu", "dampflag", "damping"}},
      {"integrate", {"dt", "inertia", "kernel"}},
      {"shear", {"rate"}},
      {"neighbour", {"skin", "near_skin", "sort_every"}},
      {"run", {"steps", "threads"}},
      {"output.dump", {"file", "every", "every_strain", "every_gamma", "columns"}},
      {"output.observables", {"file", "every", "every_strain", "every_gamma"}},
      {"output.strips", {"file", "every", "every_strain", "every_gamma", "width"}},
      {"output.particles", {"file", "every", "every_strain", "every_gamma"}},
      {"output.checkpoint", {"file", "every", "every_strain", "every_gamma"}},
      {"output.data", {"file"}},
      {"sweep", {"rates", "from", "to", "per_decade", "strain", "directory",
                 "checkpoint_minutes"}},
      // Its keys are the dotted profile keys it varies (read_ensemble), besides "combine".
      {"ensemble", {"combine"}},
  };
  return s;
}

/// The file name each output of a sweep stage has when its table gives none.
const std::map<std::string, std::string> kStageFileDefaults = {
    {"output.dump", "traj.dump"},          {"output.observables", "observables.csv"},
    {"output.strips", "strips.csv"},       {"output.particles", "particles.csv"},
    {"output.data", "final.data"}};

const std::vector<std::string> kPackingKeys = {
    "n", "phi", "size_ratio", "small_fraction", "small_radius", "seed", "aspect"};

/// The LAMMPS reference dump columns (../shared/reference/lammps-paper-params/run.in).
const std::vector<std::string> kDefaultDumpColumns = {"id", "type", "radius", "mass", "x",  "y",
                                                      "vx", "vy",   "omegaz", "fx",   "fy", "tqz"};

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? sep : "") + v[k];
  return s;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = s.find(sep, start);
    out.push_back(s.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) return out;
    start = pos + 1;
  }
}

std::string trim(const std::string& s) {
  const char* ws = " \t\r\n";
  const std::size_t a = s.find_first_not_of(ws);
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(ws) - a + 1);
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// " (did you mean 'x'?)" for the closest known name within two edits, else "".
std::string suggestion(const std::string& name, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = 3;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(name, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

// ---------------------------------------------------------------------------------------
// Formatting values for messages and for the canonical text

/// Shortest decimal that reads back to the same double, always recognisable as a TOML float.
std::string format_double(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  std::string s = buf;
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

/// The same for messages, without the ".0" that marks a TOML float.
std::string format_number(double x) {
  std::string s = format_double(x);
  if (s.size() > 2 && s.compare(s.size() - 2, 2, ".0") == 0) s.erase(s.size() - 2);
  return s;
}

std::string quote(const std::string& s) {
  std::string q = "\"";
  for (const unsigned char c : s) {
    switch (c) {
      case '"':
        q += "\\\"";
        break;
      case '\\':
        q += "\\\\";
        break;
      case '\n':
        q += "\\n";
        break;
      case '\t':
        q += "\\t";
        break;
      case '\r':
        q += "\\r";
        break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          q += buf;
        } else {
          q += static_cast<char>(c);
        }
    }
  }
  return q + "\"";
}

/// A leaf value as TOML text (tables do not occur as leaves after validation).
std::string emit_value(const Value& v) {
  switch (v.type()) {
    case toml::value_t::string:
      return quote(v.as_string().str);
    case toml::value_t::integer:
      return std::to_string(v.as_integer());
    case toml::value_t::floating:
      return format_double(v.as_floating());
    case toml::value_t::boolean:
      return v.as_boolean() ? "true" : "false";
    case toml::value_t::array: {
      std::vector<std::string> parts;
      for (const auto& e : v.as_array()) parts.push_back(emit_value(e));
      return "[" + join(parts, ", ") + "]";
    }
    default: {
      std::ostringstream os;
      os << toml::format(v);
      return trim(os.str());
    }
  }
}

/// What a value is, for "expected X, got Y" messages.
std::string describe(const Value& v) {
  switch (v.type()) {
    case toml::value_t::string:
      return "string " + quote(v.as_string().str);
    case toml::value_t::integer:
      return "integer " + std::to_string(v.as_integer());
    case toml::value_t::floating:
      return "float " + format_double(v.as_floating());
    case toml::value_t::boolean:
      return std::string("boolean ") + (v.as_boolean() ? "true" : "false");
    case toml::value_t::array:
      return "an array";
    case toml::value_t::table:
      return "a table";
    default:
      return "a date/time";
  }
}

// ---------------------------------------------------------------------------------------
// Parsing TOML text

/// Byte offset of the first ill-formed UTF-8 sequence in `text` (RFC 3629: no overlong
/// forms, no surrogates, nothing above U+10FFFF), or npos if it is all well-formed.
std::size_t first_invalid_utf8(const std::string& text) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  for (std::size_t k = 0; k < text.size();) {
    const unsigned char b = byte(k);
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // allowed range of the second byte
    if (b < 0x80) {
      len = 1;
    } else if (b >= 0xC2 && b <= 0xDF) {
      len = 2;
    } else if (b >= 0xE0 && b <= 0xEF) {
      len = 3;
      if (b == 0xE0) lo = 0xA0;  // overlong
      if (b == 0xED) hi = 0x9F;  // surrogates
    } else if (b >= 0xF0 && b <= 0xF4) {
      len = 4;
      if (b == 0xF0) lo = 0x90;  // overlong
      if (b == 0xF4) hi = 0x8F;  // above U+10FFFF
    } else {
      return k;
    }
    if (k + len > text.size()) return k;
    for (std::size_t c = 1; c < len; ++c) {
      const unsigned char cb = byte(k + c);
      if (cb < (c == 1 ? lo : 0x80) || cb > (c == 1 ? hi : 0xBF)) return k;
    }
    k += len;
  }
  return std::string::npos;
}

/// What toml11 3.7 cannot be given safely, found by tests/fuzz/fuzz_profile: arrays and
/// inline tables nested deeper than `max_nesting` (it recurses once per '[' and overflows
/// the stack at some thousands) and binary integers of 64 or more digits (it doubles a
/// signed place value per digit: overflow, undefined). Scans outside strings and comments;
/// returns the line and what is wrong, or line 0.
struct TomlHazard {
  int line = 0;
  std::string what;
};
TomlHazard toml_hazard(const std::string& text, int max_nesting) {
  const auto key_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  };
  int depth = 0, line = 1;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (c == '\n') {
      ++line;
    } else if (c == '#') {
      while (k + 1 < text.size() && text[k + 1] != '\n') ++k;
    } else if (c == '"' || c == '\'') {
      // A string: one-line or multi-line (three quotes), basic strings with escapes.
      const bool multi = text.compare(k, 3, std::string(3, c)) == 0;
      k += multi ? 3 : 1;
      for (; k < text.size(); ++k) {
        if (c == '"' && text[k] == '\\') {
          ++k;
          if (k < text.size() && text[k] == '\n') ++line;
          continue;
        }
        if (text[k] == '\n') {
          ++line;
          if (!multi) break;  // unterminated: toml11 reports it
        }
        if (text[k] == c && (!multi || text.compare(k, 3, std::string(3, c)) == 0)) {
          if (multi) k += 2;
          break;
        }
      }
    } else if (c == '[' || c == '{') {
      if (++depth > max_nesting)
        return {line, "arrays or inline tables nested deeper than " +
                          std::to_string(max_nesting) + " levels"};
    } else if (c == ']' || c == '}') {
      if (depth > 0) --depth;
    } else if (c == '0' && k + 1 < text.size() && text[k + 1] == 'b' &&
               (k == 0 || !key_char(text[k - 1]))) {
      std::size_t digits = 0, q = k + 2;
      for (; q < text.size() && (text[q] == '0' || text[q] == '1' || text[q] == '_'); ++q)
        digits += text[q] != '_';
      if (digits > 62)
        return {line, "binary integer with " + std::to_string(digits) +
                          " digits; at most 62 are accepted"};
      k = q - 1;
    }
  }
  return {};
}

Value parse_toml(const std::string& text, const std::string& name) {
  // TOML is UTF-8. Checked here because toml11 3.7 reads past its buffer on some
  // ill-formed sequences inside multi-line strings (found by tests/fuzz/fuzz_profile).
  const std::size_t bad = first_invalid_utf8(text);
  if (bad != std::string::npos) {
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + bad, '\n'));
    throw InputError(name, line, "",
                     "not valid UTF-8 (byte " + std::to_string(bad + 1) +
                         " of the file); TOML text must be UTF-8");
  }
  // No profile key nests deeper than 2.
  const TomlHazard hazard = toml_hazard(text, 32);
  if (hazard.line > 0) throw InputError(name, hazard.line, "", hazard.what);
  std::istringstream is(text);
  try {
    return toml::parse<toml::discard_comments, std::map, std::vector>(is, name);
  } catch (const toml::exception& e) {
    // toml11: "[error] what\n --> file\n | excerpt": keep the excerpt, drop the tag.
    std::string msg = e.what();
    if (msg.rfind("[error] ", 0) == 0) msg.erase(0, 8);
    throw InputError(name, static_cast<int>(e.location().line()), "", "TOML syntax error: " + msg);
  }
}

const Value* child(const Value& table, const std::string& key) {
  if (!table.is_table()) return nullptr;
  const auto& t = table.as_table();
  const auto it = t.find(key);
  return it == t.end() ? nullptr : &it->second;
}

/// The value at a dotted path, or nullptr.
const Value* lookup(const Value& root, const std::string& dotted) {
  const Value* v = &root;
  for (const auto& seg : split(dotted, '.')) {
    v = child(*v, seg);
    if (!v) return nullptr;
  }
  return v;
}

// ---------------------------------------------------------------------------------------
// Overrides

/// The value of a --set argument: TOML if it parses as one value, else a bare string. Its
/// source location is named after the argument so later messages point at the --set.
Value parse_override_value(const std::string& text, const std::string& arg,
                           const std::string& key) {
  if (text.find_first_of("\r\n") != std::string::npos)
    throw InputError("--set", 0, key, "the value must be a single line");
  const std::string name = kSetPrefix + arg;
  try {
    Value doc = parse_toml("v = " + text + "\n", name);
    const auto& t = doc.as_table();
    if (t.size() == 1 && t.count("v")) return t.at("v");
  } catch (const InputError&) {
    // not a TOML value: a bare word
  }
  Value doc = parse_toml("v = " + quote(text) + "\n", name);
  return doc.as_table().at("v");
}

bool is_bare_key(const std::string& s) {
  if (s.empty()) return false;
  for (const char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

void apply_override(Value& doc, const std::string& arg) {
  const std::size_t eq = arg.find('=');
  const std::string key_text = trim(arg.substr(0, eq));
  if (eq == std::string::npos)
    throw InputError(
        "--set", 0, key_text,
        "expected section.key=value (e.g. shear.rate=1e-5), got '" + arg + "' without '='");
  std::vector<std::string> segments = split(key_text, '.');
  for (auto& s : segments) s = trim(s);
  const std::string key = join(segments, ".");
  for (const auto& s : segments)
    if (!is_bare_key(s))
      throw InputError("--set", 0, key_text,
                       "malformed key in '" + arg +
                           "': expected section.key=value with keys of letters, digits, '_' "
                           "or '-' (e.g. output.dump.every=100)");
  if (segments.size() < 2)
    throw InputError("--set", 0, key,
                     "expected section.key=value: name a key inside a section (e.g. "
                     "shear.rate=1e-5), got '" +
                         arg + "'");
  const std::string text = trim(arg.substr(eq + 1));
  if (text.empty()) throw InputError("--set", 0, key, "empty value in '" + arg + "'");
  Value value = parse_override_value(text, arg, key);

  Value* table = &doc;
  std::string prefix;
  for (std::size_t k = 0; k + 1 < segments.size(); ++k) {
    prefix += (k ? "." : "") + segments[k];
    auto& t = table->as_table();
    auto it = t.find(segments[k]);
    if (it == t.end()) it = t.emplace(segments[k], Value(Table{})).first;
    if (!it->second.is_table())
      throw InputError(
          "--set", 0, key,
          "'" + prefix + "' is " + describe(it->second) + " in the profile, not a section");
    table = &it->second;
  }
  table->as_table()[segments.back()] = std::move(value);
}

// ---------------------------------------------------------------------------------------
// Validation

/// An interval of accepted real values, with its wording for messages.
struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = true, hi_open = true;

  bool contains(double x) const {
    return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  }
  std::string wording() const {
    const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
    if (!has_lo && !has_hi) return "a finite number";
    if (has_lo && !has_hi)
      return std::string("a number ") + (lo_open ? "> " : ">= ") + format_number(lo);
    if (!has_lo) return std::string("a number ") + (hi_open ? "< " : "<= ") + format_number(hi);
    return std::string("a number in ") + (lo_open ? "(" : "[") + format_number(lo) + ", " +
           format_number(hi) + (hi_open ? ")" : "]");
  }
};
const Interval kAnyFinite{};
const Interval kPositive{0.0, std::numeric_limits<double>::infinity(), true, true};
const Interval kNonNegative{0.0, std::numeric_limits<double>::infinity(), false, true};

/// The varied keys of an [ensemble] table by dotted name, "combine" excepted: keys may be
/// written quoted ("system.seed" = [...]) or dotted (system.seed = [...]).
std::map<std::string, const Value*> ensemble_axes(const Value& table) {
  std::map<std::string, const Value*> axes;
  std::function<void(const Value&, const std::string&)> walk = [&](const Value& v,
                                                                   const std::string& key) {
    if (v.is_table()) {
      for (const auto& [k, c] : v.as_table()) walk(c, key.empty() ? k : key + "." + k);
    } else if (key != "combine") {
      axes[key] = &v;
    }
  };
  walk(table, "");
  return axes;
}

class Validator {
 public:
  Validator(std::string profile_name, std::string base_dir, RunProfile& out)
      : name_(std::move(profile_name)), base_dir_(std::move(base_dir)), out_(out) {}

  void run(const Value& doc);

 private:
  /// Where a value was written: profile file and line, or the --set argument.
  KeyOrigin origin(const Value& v) const {
    const toml::source_location loc = v.location();
    const std::string& f = loc.file_name();
    if (f.rfind(kSetPrefix, 0) == 0) return {f, 0};
    if (f == name_) return {f, static_cast<int>(loc.line())};
    return {name_, 0};  // a section created by an override
  }
  [[noreturn]] void fail(const Value& at, const std::string& key, const std::string& what) const {
    const KeyOrigin o = origin(at);
    throw InputError(o.file, o.line, key, what);
  }

  void check_structure(const Value& doc);
  void check_numbers(const Value& v, const std::string& dotted) const;
  void record_origins(const Value& v, const std::string& dotted);

  // Typed readers: `table` may be null (section absent); `fallback` is used when absent.
  const Value* get(const Value* table, const std::string& section, const std::string& key) const;
  double number(const Value* table, const std::string& section, const std::string& key,
                double fallback, const Interval& range) const;
  double number_or_default(const Value* table, const std::string& section, const std::string& key,
                           double fallback, double lammps_default, const Interval& range) const;
  std::int64_t integer(const Value* table, const std::string& section, const std::string& key,
                       std::int64_t fallback, std::int64_t lo, std::int64_t hi) const;
  /// Fails unless [section] key is written (in the file or by --set).
  void require_key(const Value* table, const std::string& section, const std::string& key,
                   const std::string& expected) const;
  std::string choice(const Value* table, const std::string& section, const std::string& key,
                     const std::string& fallback, const std::vector<std::string>& options) const;
  std::string required_file(const Value* table, const std::string& section,
                            const std::string& key) const;
  std::int64_t as_integer(const Value& v, const std::string& key, std::int64_t lo,
                          std::int64_t hi) const;

  void read_system(const Value& doc);
  void read_contact(const Value& doc);
  void read_sweep(const Value& doc);
  void read_ensemble(const Value& doc);
  void read_outputs(const Value& doc);
  /// `every` (steps) or one of every_strain / every_gamma, exactly one of them.
  void read_spacing(const Value* t, const std::string& section, std::int64_t& every,
                    StrainSpacing& spacing) const;
  /// An output's file: resolved against base_dir; in a sweep a bare name inside the stage
  /// directory, by default kStageFileDefaults.
  std::string output_file(const Value* t, const std::string& section) const;
  /// In a sweep profile `section.key` must not be written (the sweep sets it).
  void refuse_in_sweep(const Value& doc, const std::string& dotted, const std::string& why) const;
  void check_distinct_files();
  void read_strip_width(const Value& v, OutputStrips& s) const;

  std::string resolve(const std::string& file) const {
    fs::path p(file);
    if (p.is_relative()) p = fs::path(base_dir_) / p;
    return p.lexically_normal().string();
  }

  std::string name_;
  std::string base_dir_;
  RunProfile& out_;
};

void Validator::check_structure(const Value& doc) {
  // Known top-level names: the first segment of every schema section.
  std::vector<std::string> top;
  std::vector<std::string> all_sections;
  for (const auto& s : schema()) {
    const std::string first = split(s.name, '.')[0];
    if (std::find(top.begin(), top.end(), first) == top.end()) top.push_back(first);
    all_sections.push_back(s.name);
  }
  // Collect every unknown name and report the first one in the file.
  struct Problem {
    const Value* at;
    std::string key, what;
  };
  std::vector<Problem> problems;
  for (const auto& [name, v] : doc.as_table()) {
    if (std::find(top.begin(), top.end(), name) == top.end()) {
      const bool is_section = v.is_table();
      problems.push_back({&v, name,
                          std::string(is_section ? "unknown section [" + name + "]"
                                                 : "unknown top-level key (keys belong in a "
                                                   "section)") +
                              suggestion(name, all_sections) +
                              "; known sections: " + join(all_sections, ", ")});
      continue;
    }
    if (!v.is_table()) {
      problems.push_back({&v, name, "expected a section [" + name + "], got " + describe(v)});
      continue;
    }
    if (name == "output") {
      std::vector<std::string> outputs;
      for (const auto& s : schema())
        if (s.name.rfind("output.", 0) == 0) outputs.push_back(s.name.substr(7));
      for (const auto& [sub, sv] : v.as_table()) {
        if (std::find(outputs.begin(), outputs.end(), sub) == outputs.end()) {
          problems.push_back({&sv, "output." + sub,
                              "unknown output" + suggestion(sub, outputs) + "; known: [output." +
                                  join(outputs, "], [output.") + "]"});
        } else if (!sv.is_table()) {
          problems.push_back({&sv, "output." + sub,
                              "expected a section [output." + sub + "], got " + describe(sv)});
        }
      }
    }
  }
  for (const auto& s : schema()) {
    const Value* t = lookup(doc, s.name);
    if (!t || !t->is_table()) continue;
    if (s.name == "ensemble") continue;  // free keys: read_ensemble checks them
    for (const auto& [key, v] : t->as_table()) {
      if (std::find(s.keys.begin(), s.keys.end(), key) == s.keys.end())
        problems.push_back({&v, s.name + "." + key,
                            "unknown key" + suggestion(key, s.keys) + "; keys of [" + s.name +
                                "]: " + join(s.keys, ", ")});
    }
  }
  if (problems.empty()) return;
  // Messages from the file come first, in line order; then those from --set arguments.
  const auto rank = [&](const Problem& p) {
    const KeyOrigin o = origin(*p.at);
    return std::make_pair(o.file == name_ ? 0 : 1, o.line);
  };
  const auto first =
      std::min_element(problems.begin(), problems.end(),
                       [&](const Problem& a, const Problem& b) { return rank(a) < rank(b); });
  fail(*first->at, first->key, first->what);
}

/// The text of a value as written (toml11 3.7 saturates out-of-range literals: 1e400 reads
/// as the largest double, 99999999999999999999 as INT64_MAX), or "" if unknown.
std::string literal_text(const Value& v) {
  const toml::source_location loc = v.location();
  const std::string& line = loc.line_str();
  if (loc.column() < 1 || loc.column() - 1 + loc.region() > line.size()) return "";
  std::string s = line.substr(loc.column() - 1, loc.region());
  s.erase(std::remove(s.begin(), s.end(), '_'), s.end());
  return s;
}

void Validator::check_numbers(const Value& v, const std::string& dotted) const {
  // Every number of the profile, in every key, within the range of its type as written
  // (no silent saturation to the largest double or int64).
  if (v.is_table()) {
    for (const auto& [k, c] : v.as_table()) check_numbers(c, dotted.empty() ? k : dotted + "." + k);
  } else if (v.is_array()) {
    for (const auto& e : v.as_array()) check_numbers(e, dotted);
  } else if (v.is_floating()) {
    const std::string text = literal_text(v);
    errno = 0;
    const double parsed = text.empty() ? v.as_floating() : std::strtod(text.c_str(), nullptr);
    const bool overflow = errno == ERANGE && std::fabs(parsed) > 1.0;
    // (inf and nan as written are refused by each key's reader, with its range.)
    if (overflow)
      fail(v, dotted,
           "expected a finite number, got '" + text +
               "', beyond the range of a double (about 1.8e308)");
  } else if (v.is_integer()) {
    const std::string text = literal_text(v);
    const bool decimal = !text.empty() && text.find_first_of("xob") == std::string::npos;
    errno = 0;
    if (decimal) std::strtoll(text.c_str(), nullptr, 10);
    if (decimal && errno == ERANGE)
      fail(v, dotted,
           "integer '" + text + "' is beyond the range of a 64-bit integer (|n| <= " +
               std::to_string(std::numeric_limits<std::int64_t>::max()) + ")");
  }
}

void Validator::record_origins(const Value& v, const std::string& dotted) {
  if (!dotted.empty()) out_.origins[dotted] = origin(v);
  if (v.is_table())
    for (const auto& [k, c] : v.as_table())
      record_origins(c, dotted.empty() ? k : dotted + "." + k);
}

const Value* Validator::get(const Value* table, const std::string&, const std::string& key) const {
  return table ? child(*table, key) : nullptr;
}

double Validator::number(const Value* table, const std::string& section, const std::string& key,
                         double fallback, const Interval& range) const {
  const Value* v = get(table, section, key);
  if (!v) return fallback;
  const std::string dotted = section + "." + key;
  double x = 0;
  if (v->is_integer()) {
    x = static_cast<double>(v->as_integer());
  } else if (v->is_floating()) {
    x = v->as_floating();
  } else {
    fail(*v, dotted, "expected " + range.wording() + ", got " + describe(*v));
  }
  if (!std::isfinite(x) || !range.contains(x))
    fail(*v, dotted, "expected " + range.wording() + ", got " + describe(*v));
  return x;
}

double Validator::number_or_default(const Value* table, const std::string& section,
                                    const std::string& key, double fallback, double lammps_default,
                                    const Interval& range) const {
  const Value* v = get(table, section, key);
  if (!v) return fallback;
  if (v->is_string() && v->as_string().str == "lammps-default") return lammps_default;
  const bool numeric = v->is_integer() || v->is_floating();
  const double x = v->is_integer() ? static_cast<double>(v->as_integer())
                                   : (v->is_floating() ? v->as_floating() : 0.0);
  if (!numeric || !std::isfinite(x) || !range.contains(x))
    fail(*v, section + "." + key,
         "expected " + range.wording() + " or the string \"lammps-default\", got " + describe(*v));
  return x;
}

std::int64_t Validator::as_integer(const Value& v, const std::string& key, std::int64_t lo,
                                   std::int64_t hi) const {
  std::string wording;
  if (lo == 0 && hi == 1) {
    wording = "0 or 1";
  } else {
    wording = "an integer >= " + std::to_string(lo);
    if (hi != std::numeric_limits<std::int64_t>::max()) wording += " and <= " + std::to_string(hi);
  }
  std::int64_t x = 0;
  if (v.is_integer()) {
    x = v.as_integer();
  } else if (v.is_floating()) {
    // Exactly integral floats are accepted (steps = 1e6); 2^53 bounds the exact range.
    const double d = v.as_floating();
    if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > 9007199254740992.0)
      fail(v, key, "expected " + wording + ", got " + describe(v));
    x = static_cast<std::int64_t>(d);
  } else {
    fail(v, key, "expected " + wording + ", got " + describe(v));
  }
  if (x < lo || x > hi) fail(v, key, "expected " + wording + ", got " + describe(v));
  return x;
}

std::int64_t Validator::integer(const Value* table, const std::string& section,
                                const std::string& key, std::int64_t fallback, std::int64_t lo,
                                std::int64_t hi) const {
  const Value* v = get(table, section, key);
  return v ? as_integer(*v, section + "." + key, lo, hi) : fallback;
}

void Validator::require_key(const Value* table, const std::string& section,
                            const std::string& key, const std::string& expected) const {
  if (get(table, section, key)) return;
  const std::string what = "missing key '" + key + "' in [" + section + "] (" + expected +
                           "); it has no default, write it explicitly";
  if (table) fail(*table, section + "." + key, what);
  throw InputError(name_, 0, section + "." + key, what);
}

std::string Validator::choice(const Value* table, const std::string& section,
                              const std::string& key, const std::string& fallback,
                              const std::vector<std::string>& options) const {
  const Value* v = get(table, section, key);
  if (!v) return fallback;
  const std::string wording = "one of \"" + join(options, "\", \"") + "\"";
  if (!v->is_string())
    fail(*v, section + "." + key, "expected " + wording + ", got " + describe(*v));
  const std::string& s = v->as_string().str;
  if (std::find(options.begin(), options.end(), s) == options.end())
    fail(*v, section + "." + key,
         "expected " + wording + ", got " + describe(*v) + suggestion(s, options));
  return s;
}

std::string Validator::required_file(const Value* table, const std::string& section,
                                     const std::string& key) const {
  const Value* v = get(table, section, key);
  if (!v)
    fail(*table, section + "." + key,
         "missing key '" + key + "' in [" + section + "] (a file name)");
  if (!v->is_string() || v->as_string().str.empty())
    fail(*v, section + "." + key, "expected a non-empty string (a file name), got " + describe(*v));
  return resolve(v->as_string().str);
}

void Validator::read_system(const Value& doc) {
  const Value* sys = lookup(doc, "system");
  if (!sys)
    throw InputError(name_, 0, "system",
                     "missing section [system]: give lammps_data = \"file.data\" or a generated "
                     "packing (n = ..., phi = ...)");
  const Value* data = child(*sys, "lammps_data");
  const Value* packing_key = nullptr;
  std::string packing_name;
  for (const auto& k : kPackingKeys) {
    if (const Value* v = child(*sys, k)) {
      // Report the first packing key in the file.
      if (!packing_key || origin(*v).line < origin(*packing_key).line) {
        packing_key = v;
        packing_name = k;
      }
    }
  }
  if (data && packing_key)
    fail(*data, "system.lammps_data",
         "give either lammps_data or a generated packing, not both (system." + packing_name +
             " is also set)");
  if (!data && !packing_key)
    fail(*sys, "system",
         "[system] needs either lammps_data = \"file.data\" or a generated packing (n = ..., "
         "phi = ...)");
  if (data) {
    out_.lammps_data = required_file(sys, "system", "lammps_data");
    return;
  }
  PackingSpec p;
  p.n = integer(sys, "system", "n", p.n, 2, std::numeric_limits<std::int32_t>::max());
  p.phi = number(sys, "system", "phi", p.phi, Interval{0.0, 0.9, true, true});
  p.size_ratio = number(sys, "system", "size_ratio", p.size_ratio,
                        Interval{1.0, std::numeric_limits<double>::infinity(), false, true});
  p.small_fraction =
      number(sys, "system", "small_fraction", p.small_fraction, Interval{0.0, 1.0, false, false});
  p.small_radius = number(sys, "system", "small_radius", p.small_radius, kPositive);
  p.seed =
      static_cast<std::uint64_t>(integer(sys, "system", "seed", static_cast<std::int64_t>(p.seed),
                                         0, std::numeric_limits<std::int64_t>::max()));
  p.aspect = number(sys, "system", "aspect", p.aspect, kPositive);
  out_.packing = p;
}

void Validator::read_contact(const Value& doc) {
  const Value* c = lookup(doc, "contact");
  ContactLaw law;
  law.kn = number(c, "contact", "kn", law.kn, kPositive);
  law.kt = number_or_default(c, "contact", "kt", law.kt, ContactLaw::lammps_default_kt(law.kn),
                             kPositive);
  law.gamma_n = number(c, "contact", "gamma_n", law.gamma_n, kNonNegative);
  law.gamma_t = number_or_default(c, "contact", "gamma_t", law.gamma_t,
                                  ContactLaw::lammps_default_gamma_t(law.gamma_n), kNonNegative);
  law.mu = number(c, "contact", "mu", law.mu, kNonNegative);
  law.tangential_damping = integer(c, "contact", "dampflag", 1, 0, 1) == 1;
  law.mass_weighted_damping =
      choice(c, "contact", "damping", "mass-weighted", {"mass-weighted", "raw"}) == "mass-weighted";
  out_.law = law;
}

void Validator::read_outputs(const Value& doc) {
  if (const Value* t = lookup(doc, "output.dump")) {
    OutputDump d;
    d.file = output_file(t, "output.dump");
    read_spacing(t, "output.dump", d.every, d.spacing);
    if (const Value* cols = child(*t, "columns")) {
      if (!cols->is_array() || cols->as_array().empty())
        fail(*cols, "output.dump.columns",
             "expected a non-empty array of column names, got " + describe(*cols));
      std::vector<std::string> known;
      const std::vector<std::string> candidates = {
          "id", "type", "radius", "mass", "x",  "y",   "vx",  "vy",     "omegaz", "fx",
          "fy", "tqz",  "z",      "vz",   "fz", "tqx", "tqy", "omegax", "omegay"};
      for (const auto& k : candidates)
        if (is_dump_column(k)) known.push_back(k);
      for (const auto& e : cols->as_array()) {
        if (!e.is_string())
          fail(e, "output.dump.columns", "expected column names (strings), got " + describe(e));
        const std::string& name = e.as_string().str;
        if (!is_dump_column(name))
          fail(e, "output.dump.columns",
               "unknown dump column \"" + name + "\"" + suggestion(name, known) +
                   "; known columns: " + join(known, " "));
        if (std::find(d.columns.begin(), d.columns.end(), name) != d.columns.end())
          fail(e, "output.dump.columns", "column \"" + name + "\" is listed twice");
        d.columns.push_back(name);
      }
    } else {
      d.columns = kDefaultDumpColumns;
    }
    out_.dump = d;
  }
  if (const Value* t = lookup(doc, "output.observables")) {
    OutputSeries s;
    s.file = output_file(t, "output.observables");
    read_spacing(t, "output.observables", s.every, s.spacing);
    out_.observables = s;
  }
  if (const Value* t = lookup(doc, "output.strips")) {
    OutputStrips s;
    s.file = output_file(t, "output.strips");
    read_spacing(t, "output.strips", s.every, s.spacing);
    if (const Value* w = child(*t, "width")) read_strip_width(*w, s);
    out_.strips = s;
  }
  if (const Value* t = lookup(doc, "output.particles")) {
    OutputParticles s;
    s.file = output_file(t, "output.particles");
    read_spacing(t, "output.particles", s.every, s.spacing);
    out_.particles = s;
  }
  if (const Value* t = lookup(doc, "output.checkpoint")) {
    OutputCheckpoint c;
    c.file = output_file(t, "output.checkpoint");
    read_spacing(t, "output.checkpoint", c.every, c.spacing);
    out_.checkpoint = c;
  }
  if (const Value* t = lookup(doc, "output.data")) {
    out_.final_data = output_file(t, "output.data");
  }
}

void Validator::read_spacing(const Value* t, const std::string& section, std::int64_t& every,
                             StrainSpacing& spacing) const {
  const std::vector<std::string> keys = {"every", "every_strain", "every_gamma"};
  const Value* given = nullptr;
  std::string given_key;
  for (const auto& k : keys) {
    const Value* v = get(t, section, k);
    if (!v) continue;
    if (given)
      fail(*v, section + "." + k,
           "give one of every (steps), every_strain (true strain) or every_gamma (boundary "
           "displacement in small diameters), not both " + given_key + " and " + k);
    given = v;
    given_key = k;
  }
  if (!given)
    fail(*t, section + ".every",
         "missing key 'every' in [" + section + "] (an integer >= 1: steps between records; "
         "or every_strain / every_gamma: the spacing in strain)");
  if (given_key == "every") {
    every = as_integer(*given, section + ".every", 1, std::numeric_limits<std::int64_t>::max());
    return;
  }
  const double x = number(t, section, given_key, 0.0, kPositive);
  (given_key == "every_strain" ? spacing.strain : spacing.gamma) = x;
}

std::string Validator::output_file(const Value* t, const std::string& section) const {
  if (!out_.sweep) return required_file(t, section, "file");
  const Value* v = get(t, section, "file");
  if (!v) return kStageFileDefaults.at(section);
  if (!v->is_string() || v->as_string().str.empty())
    fail(*v, section + ".file", "expected a non-empty string (a file name), got " + describe(*v));
  const std::string& name = v->as_string().str;
  if (name.find('/') != std::string::npos || name == "." || name == "..")
    fail(*v, section + ".file",
         "in a sweep every output is a file in each stage's directory: give a bare file name "
         "(\"" + kStageFileDefaults.at(section) + "\"), got " + describe(*v));
  return name;
}

void Validator::refuse_in_sweep(const Value& doc, const std::string& dotted,
                                const std::string& why) const {
  if (const Value* v = lookup(doc, dotted)) fail(*v, dotted, why);
}

void Validator::read_sweep(const Value& doc) {
  const Value* t = lookup(doc, "sweep");
  if (!t) return;
  SweepSpec spec;
  const Value* rates = child(*t, "rates");
  const Value* from = child(*t, "from");
  const Value* to = child(*t, "to");
  const Value* per = child(*t, "per_decade");
  const char* either =
      "give either rates = [r1, r2, ...] or from, to and per_decade (log-spaced rates)";
  if (rates && (from || to || per))
    fail(*(from ? from : to ? to : per), "sweep." + std::string(from ? "from" : to ? "to" : "per_decade"),
         either);
  if (rates) {
    if (!rates->is_array() || rates->as_array().empty())
      fail(*rates, "sweep.rates", "expected a non-empty array of rates > 0, got " + describe(*rates));
    for (const auto& r : rates->as_array()) {
      const bool numeric = r.is_integer() || r.is_floating();
      const double x = r.is_integer() ? static_cast<double>(r.as_integer())
                                      : (r.is_floating() ? r.as_floating() : 0.0);
      if (!numeric || !std::isfinite(x) || !(x > 0))
        fail(r, "sweep.rates", "expected rates > 0, got " + describe(r));
      spec.rates.push_back(x);
    }
  } else {
    if (!from || !to || !per)
      fail(*t, "sweep." + std::string(!from ? "from" : !to ? "to" : "per_decade"),
           std::string("missing key: ") + either);
    const double f = number(t, "sweep", "from", 0.0, kPositive);
    const double e = number(t, "sweep", "to", 0.0, kPositive);
    const double k = number(t, "sweep", "per_decade", 0.0, kPositive);
    try {
      spec.rates = log_spaced_rates(f, e, k);
    } catch (const std::invalid_argument& ex) {
      fail(*to, "sweep.to", ex.what());
    }
  }
  constexpr std::size_t kMaxStages = 1000;
  if (spec.rates.size() > kMaxStages)
    fail(rates ? *rates : *per, rates ? "sweep.rates" : "sweep.per_decade",
         "a sweep has at most " + std::to_string(kMaxStages) + " stages, got " +
             std::to_string(spec.rates.size()));
  spec.strain = number(t, "sweep", "strain", spec.strain, kPositive);
  spec.checkpoint_minutes =
      number(t, "sweep", "checkpoint_minutes", spec.checkpoint_minutes, kPositive);
  if (const Value* d = child(*t, "directory")) {
    if (!d->is_string() || d->as_string().str.empty())
      fail(*d, "sweep.directory", "expected a non-empty string (a directory), got " + describe(*d));
    spec.directory = resolve(d->as_string().str);
  } else {
    // The profile's file name without .toml, beside it; "sweep" for the embedded profile.
    const fs::path profile(name_);
    const bool file = name_ != kEmbeddedProfileName && profile.has_filename();
    spec.directory = resolve(file ? profile.stem().string() : std::string("sweep"));
  }
  out_.sweep = spec;
  const std::string why = " is set by [sweep] for each stage; remove it from the profile";
  refuse_in_sweep(doc, "shear.rate", "in a sweep the shear rate" + why + " (sweep.rates)");
  refuse_in_sweep(doc, "run.steps",
                  "in a sweep the number of steps" + why + " (sweep.strain: true strain per stage)");
  refuse_in_sweep(doc, "output.checkpoint",
                  "a sweep writes its own checkpoints (every sweep.checkpoint_minutes of wall "
                  "time, at each stage's end and on SIGINT/SIGTERM): remove [output.checkpoint]");
}

void Validator::read_ensemble(const Value& doc) {
  const Value* t = lookup(doc, "ensemble");
  if (!t) return;
  if (!out_.sweep)
    fail(*t, "ensemble", "an [ensemble] varies the members of a sweep: add a [sweep] table");
  EnsembleSpec spec;
  spec.product = choice(t, "ensemble", "combine", "product", {"product", "list"}) == "product";
  const std::map<std::string, const Value*> axes = ensemble_axes(*t);
  if (axes.empty())
    fail(*t, "ensemble",
         "an [ensemble] needs at least one varied key, e.g. \"system.seed\" = [1, 2, 3]");
  for (const auto& [key, v] : axes) {
    const std::string dotted = "ensemble." + key;
    const std::size_t dot = key.rfind('.');
    const std::string section = dot == std::string::npos ? "" : key.substr(0, dot);
    const std::string name = dot == std::string::npos ? key : key.substr(dot + 1);
    const auto sec = std::find_if(schema().begin(), schema().end(),
                                  [&](const SectionSchema& s) { return s.name == section; });
    if (sec == schema().end() || section == "ensemble" ||
        std::find(sec->keys.begin(), sec->keys.end(), name) == sec->keys.end())
      fail(*v, dotted,
           "an ensemble varies profile keys written as \"section.key\" (\"system.seed\", "
           "\"system.phi\", \"contact.mu\"); '" + key + "' is not one");
    if (key == "sweep.directory")
      fail(*v, dotted, "every member has its own directory inside sweep.directory");
    if (!v->is_array() || v->as_array().empty())
      fail(*v, dotted, "expected a non-empty array of the member values, got " + describe(*v));
    EnsembleAxis axis;
    axis.key = key;
    for (const auto& e : v->as_array()) axis.values.push_back(emit_value(e));
    if (!spec.product && !spec.axes.empty() &&
        axis.values.size() != spec.axes.front().values.size())
      fail(*v, dotted,
           "with combine = \"list\" every array has one value per member: " +
               std::to_string(axis.values.size()) + " values here, " +
               std::to_string(spec.axes.front().values.size()) + " for " + spec.axes.front().key);
    spec.axes.push_back(std::move(axis));
  }
  constexpr std::size_t kMaxMembers = 100000;
  double count = 1;
  for (const auto& a : spec.axes) count *= spec.product ? static_cast<double>(a.values.size()) : 1;
  if (!spec.product) count = static_cast<double>(spec.axes.front().values.size());
  if (count > static_cast<double>(kMaxMembers))
    fail(*t, "ensemble", "an ensemble has at most " + std::to_string(kMaxMembers) + " members");
  out_.ensemble = spec;
}

void Validator::read_strip_width(const Value& v, OutputStrips& s) const {
  // A length (1.4), or a multiple of the largest radius R as a string ("2R", "4R").
  const std::string expected =
      "expected a width > 0: a number (1.4) or a multiple of the largest radius R as a string "
      "(\"2R\", \"4R\"), got " +
      describe(v);
  if (v.is_integer() || v.is_floating()) {
    s.width = v.is_integer() ? static_cast<double>(v.as_integer()) : v.as_floating();
    s.width_in_radii = false;
  } else if (v.is_string()) {
    const std::string& text = v.as_string().str;
    if (text.size() < 2 || text.back() != 'R') fail(v, "output.strips.width", expected);
    const std::string factor = text.substr(0, text.size() - 1);
    char* end = nullptr;
    s.width = std::strtod(factor.c_str(), &end);
    if (end != factor.c_str() + factor.size() ||
        std::isspace(static_cast<unsigned char>(factor[0])))
      fail(v, "output.strips.width", expected);
    s.width_in_radii = true;
  } else {
    fail(v, "output.strips.width", expected);
  }
  if (!std::isfinite(s.width) || !(s.width > 0.0)) fail(v, "output.strips.width", expected);
}

void Validator::check_distinct_files() {
  // Two outputs in one file, or an output over the input, would destroy data.
  std::vector<std::pair<std::string, std::string>> files;  // (dotted key, path)
  if (out_.lammps_data) files.push_back({"system.lammps_data", *out_.lammps_data});
  if (out_.dump) files.push_back({"output.dump.file", out_.dump->file});
  if (out_.observables) files.push_back({"output.observables.file", out_.observables->file});
  if (out_.strips) files.push_back({"output.strips.file", out_.strips->file});
  if (out_.particles) files.push_back({"output.particles.file", out_.particles->file});
  if (out_.checkpoint) files.push_back({"output.checkpoint.file", out_.checkpoint->file});
  if (out_.final_data) files.push_back({"output.data.file", *out_.final_data});
  // The same file under two names (a link, "a/../b") is the same file too: compared by
  // std::filesystem::equivalent where both exist.
  const auto same_file = [](const std::string& a, const std::string& b) {
    if (a == b) return true;
    std::error_code ec;
    const bool same = fs::equivalent(a, b, ec);
    return !ec && same;
  };
  const auto where = [&](const std::string& key) {
    return out_.origins.count(key) ? out_.origins.at(key) : KeyOrigin{name_, 0};
  };
  for (std::size_t a = 0; a < files.size(); ++a)
    for (std::size_t b = a + 1; b < files.size(); ++b)
      if (same_file(files[a].second, files[b].second)) {
        const KeyOrigin o = where(files[b].first);
        throw InputError(o.file, o.line, files[b].first,
                         "'" + files[b].second + "' is also " + files[a].first +
                             "; every file must be different");
      }
  // An output over the profile itself would destroy it (with --overwrite).
  std::error_code ec;
  if (fs::is_regular_file(name_, ec))
    for (const auto& [key, path] : files)
      if (key != "system.lammps_data" && same_file(name_, path)) {
        const KeyOrigin o = where(key);
        throw InputError(o.file, o.line, key,
                         "'" + path + "' is the profile itself; every output must be a "
                                      "different file");
      }
}

void Validator::run(const Value& doc) {
  check_structure(doc);
  check_numbers(doc, "");
  record_origins(doc, "");
  read_system(doc);
  read_contact(doc);
  read_sweep(doc);
  read_ensemble(doc);
  const Value* integ = lookup(doc, "integrate");
  out_.dt = number(integ, "integrate", "dt", out_.dt, kPositive);
  out_.inertia = choice(integ, "integrate", "inertia", "disc", {"disc", "sphere"}) == "disc"
                     ? InertiaShape::disc
                     : InertiaShape::sphere;
  // Contact kernel (kernels/dispatch.hpp): "auto" = widest vector kernel
  // this CPU runs; "reference" = the scalar kernel in LAMMPS's operation order.
  out_.kernel = parse_isa(choice(integ, "integrate", "kernel", "auto",
                                 {"auto", "reference", "sse2", "avx2", "avx512"}));
  if (!isa_available(out_.kernel))
    fail(*get(integ, "integrate", "kernel"), "integrate.kernel",
         std::string("this CPU cannot run the ") + isa_name(out_.kernel) +
             " kernel (use \"auto\")");
  out_.rate = number(lookup(doc, "shear"), "shear", "rate", out_.rate, kAnyFinite);
  const Value* nb = lookup(doc, "neighbour");
  out_.skin = number(nb, "neighbour", "skin", out_.skin, kPositive);
  out_.near_skin = number(nb, "neighbour", "near_skin", out_.near_skin, kNonNegative);
  if (out_.near_skin >= out_.skin) {
    const Value* at = get(nb, "neighbour", "near_skin");
    if (!at) at = get(nb, "neighbour", "skin");
    fail(*at, at == get(nb, "neighbour", "skin") ? "neighbour.skin" : "neighbour.near_skin",
         "neighbour.near_skin (" + format_double(out_.near_skin) +
             ") must be below neighbour.skin (" + format_double(out_.skin) +
             "): the near list is pruned from the Verlet list; 0 turns pruning off");
  }
  out_.sort_every = static_cast<int>(
      integer(nb, "neighbour", "sort_every", out_.sort_every, 0, std::numeric_limits<int>::max()));
  const Value* run = lookup(doc, "run");
  out_.steps =
      integer(run, "run", "steps", out_.steps, 0, std::numeric_limits<std::int64_t>::max());
  out_.threads = static_cast<int>(
      integer(run, "run", "threads", out_.threads, 0, std::numeric_limits<int>::max()));
  read_outputs(doc);
  check_distinct_files();
  // Written explicitly (checked last, so that a wrong value elsewhere is named first): a
  // forgotten rate must not run an unsheared box, a forgotten steps must not run 0 steps.
  if (out_.sweep) return;  // a sweep sets both for each stage
  require_key(lookup(doc, "shear"), "shear", "rate", "a finite number, 0 for no shear");
  require_key(run, "run", "steps", "an integer >= 0");
}

/// The validated document as canonical TOML (schema order).
std::string emit_document(const Value& doc) {
  std::string s;
  for (const auto& sec : schema()) {
    const Value* t = lookup(doc, sec.name);
    if (!t) continue;
    if (!s.empty()) s += "\n";
    s += "[" + sec.name + "]\n";
    for (const auto& k : sec.keys)
      if (const Value* v = child(*t, k)) s += k + " = " + emit_value(*v) + "\n";
    if (sec.name == "ensemble") {
      // The varied keys, quoted, in key order.
      for (const auto& [k, v] : ensemble_axes(*t)) s += quote(k) + " = " + emit_value(*v) + "\n";
    }
  }
  return s;
}

/// Remove the dotted key or section `dotted` from doc (nothing if absent).
void remove_dotted(Value& doc, const std::string& dotted) {
  const std::vector<std::string> seg = split(dotted, '.');
  Value* t = &doc;
  for (std::size_t k = 0; k + 1 < seg.size(); ++k) {
    if (!t->is_table()) return;
    auto& tab = t->as_table();
    const auto it = tab.find(seg[k]);
    if (it == tab.end()) return;
    t = &it->second;
  }
  if (t->is_table()) t->as_table().erase(seg.back());
}

void flatten(const Value& v, const std::string& dotted, std::map<std::string, const Value*>& out) {
  if (v.is_table()) {
    for (const auto& [k, c] : v.as_table()) flatten(c, dotted.empty() ? k : dotted + "." + k, out);
  } else {
    out[dotted] = &v;
  }
}

bool same_value(const Value& a, const Value& b) {
  const bool na = a.is_integer() || a.is_floating(), nb = b.is_integer() || b.is_floating();
  if (na && nb) {
    const double x = a.is_integer() ? static_cast<double>(a.as_integer()) : a.as_floating();
    const double y = b.is_integer() ? static_cast<double>(b.as_integer()) : b.as_floating();
    return x == y;
  }
  if (a.type() != b.type()) return false;
  if (a.is_string()) return a.as_string().str == b.as_string().str;
  if (a.is_array()) {
    const auto &x = a.as_array(), &y = b.as_array();
    if (x.size() != y.size()) return false;
    for (std::size_t k = 0; k < x.size(); ++k)
      if (!same_value(x[k], y[k])) return false;
    return true;
  }
  return a == b;
}

}  // namespace

// ---------------------------------------------------------------------------------------

RunProfile parse_profile(const std::string& text, const std::string& name,
                         const std::string& base_dir, const std::vector<std::string>& overrides) {
  Value doc = parse_toml(text, name);
  for (const auto& o : overrides) apply_override(doc, o);
  RunProfile p;
  p.source = name;
  p.base_dir = fs::absolute(base_dir.empty() ? fs::path(".") : fs::path(base_dir))
                   .lexically_normal()
                   .string();
  Validator(name, p.base_dir, p).run(doc);
  p.text = emit_document(doc);
  if (p.ensemble) ensemble_members(p);  // every member's values checked now
  return p;
}

RunProfile derive_profile(const RunProfile& profile, const std::vector<std::string>& removed,
                          const std::vector<std::string>& overrides) {
  Value doc = parse_toml(profile.text, profile.source);
  for (const auto& r : removed) remove_dotted(doc, r);
  for (const auto& o : overrides) apply_override(doc, o);
  RunProfile p;
  p.source = profile.source;
  p.base_dir = profile.base_dir;
  Validator(profile.source, p.base_dir, p).run(doc);
  p.text = emit_document(doc);
  return p;
}

std::vector<RunProfile> ensemble_members(const RunProfile& profile) {
  std::vector<RunProfile> members;
  if (!profile.ensemble || !profile.sweep) return members;
  const EnsembleSpec& e = *profile.ensemble;
  for (std::size_t i = 0; i < e.members(); ++i) {
    const auto settings = e.member(i);
    std::vector<std::string> overrides;
    std::string label;
    for (const auto& [key, value] : settings) {
      overrides.push_back(key + "=" + value);
      label += (label.empty() ? "" : ", ") + key + " = " + value;
    }
    char name[32];
    std::snprintf(name, sizeof name, "member-%04zu", i);
    // Relative to the profile's directory where it can be: a member's profile (stored in
    // its directory and checkpoints) does not depend on where the ensemble was run.
    const fs::path dir = fs::path(profile.sweep->directory) / name;
    const fs::path relative = dir.lexically_relative(profile.base_dir);
    overrides.push_back("sweep.directory=" +
                        toml_string(relative.empty() ? dir.string() : relative.string()));
    try {
      RunProfile m = derive_profile(profile, {"ensemble"}, overrides);
      m.member_index = i;
      m.member_label = label;
      members.push_back(std::move(m));
    } catch (const InputError& err) {
      throw profile_error(profile, "ensemble." + (settings.empty() ? std::string() : settings.front().first),
                          "ensemble member " + std::to_string(i) + " (" + label +
                              "): " + err.what());
    }
  }
  return members;
}

std::string toml_string(const std::string& s) { return quote(s); }

namespace {

/// One output's spacing resolved (nothing for one given in steps).
void resolve_one(const RunProfile& p, const std::string& section, std::int64_t& every,
                 const StrainSpacing& spacing, double rate, double ly, double d_small) {
  if (!spacing.given()) return;
  every = spacing.steps(rate, p.dt, ly, d_small);
  if (every == 0)
    throw profile_error(p, section + (spacing.strain > 0 ? ".every_strain" : ".every_gamma"),
                        "a spacing in strain needs a shear rate other than 0; give every (steps)");
}

}  // namespace

void resolve_spacing(RunProfile& p, double rate, double ly, double d_small) {
  if (p.dump) resolve_one(p, "output.dump", p.dump->every, p.dump->spacing, rate, ly, d_small);
  if (p.observables)
    resolve_one(p, "output.observables", p.observables->every, p.observables->spacing, rate, ly,
                d_small);
  if (p.strips)
    resolve_one(p, "output.strips", p.strips->every, p.strips->spacing, rate, ly, d_small);
  if (p.particles)
    resolve_one(p, "output.particles", p.particles->every, p.particles->spacing, rate, ly,
                d_small);
  if (p.checkpoint)
    resolve_one(p, "output.checkpoint", p.checkpoint->every, p.checkpoint->spacing, rate, ly,
                d_small);
}

RunProfile load_profile(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw InputError(path, 0, "", "is a directory, not a profile file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open profile file");
  std::ostringstream text;
  text << in.rdbuf();
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  return parse_profile(text.str(), path, dir.string(), overrides);
}

InputError profile_error(const RunProfile& profile, const std::string& dotted_key,
                         const std::string& what) {
  // The key itself, else its closest enclosing section, else the profile.
  std::string k = dotted_key;
  for (;;) {
    const auto it = profile.origins.find(k);
    if (it != profile.origins.end())
      return InputError(it->second.file, it->second.line, dotted_key, what);
    const std::size_t dot = k.rfind('.');
    if (dot == std::string::npos) break;
    k.erase(dot);
  }
  return InputError(profile.source, 0, dotted_key, what);
}

std::string resolved_profile_toml(const RunProfile& p) {
  std::ostringstream s;
  s << "# resolved from " << p.source << " (defaults filled in, paths absolute)\n";
  s << "[system]\n";
  if (p.lammps_data) {
    s << "lammps_data = " << quote(*p.lammps_data) << "\n";
  } else if (p.packing) {
    const PackingSpec& k = *p.packing;
    s << "n = " << k.n << "\nphi = " << format_double(k.phi)
      << "\nsize_ratio = " << format_double(k.size_ratio)
      << "\nsmall_fraction = " << format_double(k.small_fraction)
      << "\nsmall_radius = " << format_double(k.small_radius) << "\nseed = " << k.seed
      << "\naspect = " << format_double(k.aspect) << "\n";
  }
  const ContactLaw& c = p.law;
  s << "\n[contact]\nkn = " << format_double(c.kn) << "\nkt = " << format_double(c.kt)
    << "\ngamma_n = " << format_double(c.gamma_n) << "\ngamma_t = " << format_double(c.gamma_t)
    << "\nmu = " << format_double(c.mu) << "\ndampflag = " << (c.tangential_damping ? 1 : 0)
    << "\ndamping = " << (c.mass_weighted_damping ? "\"mass-weighted\"" : "\"raw\"") << "\n";
  s << "\n[integrate]\ndt = " << format_double(p.dt)
    << "\ninertia = " << (p.inertia == InertiaShape::disc ? "\"disc\"" : "\"sphere\"") << "\n";
  if (!p.sweep) s << "\n[shear]\nrate = " << format_double(p.rate) << "\n";
  s << "\n[neighbour]\nskin = " << format_double(p.skin)
    << "\nnear_skin = " << format_double(p.near_skin) << "\nsort_every = " << p.sort_every
    << "\n";
  s << "\n[run]\n";
  if (!p.sweep) s << "steps = " << p.steps << "\n";
  s << "threads = " << p.threads << "\n";
  // A periodic output's spacing as given: steps, or a strain.
  const auto spacing = [](std::int64_t every, const StrainSpacing& sp) {
    if (sp.strain > 0) return "every_strain = " + format_double(sp.strain) + "\n";
    if (sp.gamma > 0) return "every_gamma = " + format_double(sp.gamma) + "\n";
    return "every = " + std::to_string(every) + "\n";
  };
  if (p.dump) {
    std::vector<std::string> cols;
    for (const auto& col : p.dump->columns) cols.push_back(quote(col));
    s << "\n[output.dump]\nfile = " << quote(p.dump->file) << "\n"
      << spacing(p.dump->every, p.dump->spacing) << "columns = [" << join(cols, ", ") << "]\n";
  }
  if (p.observables)
    s << "\n[output.observables]\nfile = " << quote(p.observables->file) << "\n"
      << spacing(p.observables->every, p.observables->spacing);
  if (p.strips)
    s << "\n[output.strips]\nfile = " << quote(p.strips->file) << "\n"
      << spacing(p.strips->every, p.strips->spacing) << "width = "
      << (p.strips->width_in_radii ? quote(format_number(p.strips->width) + "R")
                                   : format_double(p.strips->width))
      << "\n";
  if (p.particles)
    s << "\n[output.particles]\nfile = " << quote(p.particles->file) << "\n"
      << spacing(p.particles->every, p.particles->spacing);
  if (p.checkpoint)
    s << "\n[output.checkpoint]\nfile = " << quote(p.checkpoint->file) << "\n"
      << spacing(p.checkpoint->every, p.checkpoint->spacing);
  if (p.final_data) s << "\n[output.data]\nfile = " << quote(*p.final_data) << "\n";
  if (p.sweep) {
    std::vector<std::string> rates;
    for (const double r : p.sweep->rates) rates.push_back(format_double(r));
    s << "\n[sweep]\nrates = [" << join(rates, ", ") << "]\nstrain = "
      << format_double(p.sweep->strain) << "\ndirectory = " << quote(p.sweep->directory)
      << "\ncheckpoint_minutes = " << format_double(p.sweep->checkpoint_minutes) << "\n";
  }
  if (p.ensemble) {
    s << "\n[ensemble]\ncombine = " << (p.ensemble->product ? "\"product\"" : "\"list\"") << "\n";
    for (const auto& a : p.ensemble->axes)
      s << quote(a.key) << " = [" << join(a.values, ", ") << "]\n";
  }
  return s.str();
}

std::vector<std::string> profile_differences(const std::string& text_a, const std::string& name_a,
                                             const std::string& text_b, const std::string& name_b,
                                             const std::vector<std::string>& ignored) {
  const Value a = parse_toml(text_a, name_a);
  const Value b = parse_toml(text_b, name_b);
  std::map<std::string, const Value*> fa, fb;
  flatten(a, "", fa);
  flatten(b, "", fb);
  std::set<std::string> keys;
  for (const auto& [k, v] : fa) keys.insert(k);
  for (const auto& [k, v] : fb) keys.insert(k);
  std::vector<std::string> diff;
  for (const auto& k : keys) {
    if (std::find(ignored.begin(), ignored.end(), k) != ignored.end()) continue;
    const auto ia = fa.find(k), ib = fb.find(k);
    if (ia == fa.end() || ib == fb.end() || !same_value(*ia->second, *ib->second))
      diff.push_back(k);
  }
  return diff;
}

// ---------------------------------------------------------------------------------------
// The embedded default profile. profiles/default.toml must hold the same text
// (tests/app/test_profile.cpp checks it).

const std::string& embedded_default_profile() {
  static const std::string text =
      R"toml(# dstmd default run: `dstmd run` without a profile uses this text (profiles/default.toml
# is the same). A small sheared packing with the paper's contact parameters: about a minute
# on 2 cores at 100 ns per particle-step. Relative paths are relative to the profile file;
# for the embedded copy, to the current directory.

[system]
# generated packing (SPEC.md section 7): 50:50 bidisperse disks, radii 0.5 and 0.7; phi
# 0.80 is near the edge of the N = 1024 thickening window (SPEC.md section 7)
n = 1024
phi = 0.80
size_ratio = 1.4
small_fraction = 0.5
small_radius = 0.5
seed = 1
aspect = 1.0

[contact]
# LAMMPS pair_style gran/hooke/history 1.0 0.5 1.0 1.0 1.0 1 (the paper's parameters)
kn = 1.0
kt = 0.5
gamma_n = 1.0
gamma_t = 1.0
mu = 1.0
dampflag = 1
damping = "mass-weighted"

[integrate]
dt = 0.05
inertia = "disc"

[shear]
rate = 1e-4

[neighbour]
skin = 0.2
sort_every = 20

[run]
# true strain = rate * dt * steps = 2.5
steps = 500000
threads = 0

[output.observables]
file = "observables.csv"
every = 200

[output.dump]
# 101 frames of about 0.24 MB
file = "traj.dump"
every = 5000
columns = ["id", "type", "radius", "mass", "x", "y", "vx", "vy", "omegaz", "fx", "fy", "tqz"]

[output.checkpoint]
file = "checkpoint.bin"
every = 100000

[output.data]
file = "final.data"
)toml";
  return text;
}

}  // namespace dstmd
