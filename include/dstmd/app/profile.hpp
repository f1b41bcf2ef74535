// Run profiles: TOML files describing scene, protocol and outputs (profiles/*.toml).
//
// Every key is checked: unknown keys, wrong types and out-of-range values raise InputError
// naming the file, the line and the dotted key. Relative paths are resolved against the
// directory of the profile file. `--set section.key=value` overrides are applied to the
// TOML document before validation (value parsed as a TOML value; bare words as strings).
// Numbers accept integers (kn = 1); integer keys accept floats only when exactly integral
// (steps = 1e6 is 1000000, steps = 1.5 is an error). Numbers beyond their type as written
// (1e400, 99999999999999999999) are errors, not saturated. run.steps and shear.rate have no
// default: a profile must write them.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <dstmd/app/packing.hpp>
#include <dstmd/app/strain_spacing.hpp>
#include <dstmd/app/sweep_spec.hpp>
#include <dstmd/core/kernel_isa.hpp>
#include <dstmd/core/contact_law.hpp>
#include <dstmd/core/input_error.hpp>
#include <dstmd/core/particles.hpp>

namespace dstmd {

// Every periodic output takes `every` (steps) or a StrainSpacing (every_strain,
// every_gamma), resolved to `every` by resolve_spacing() once the box is known. In a sweep
// profile `file` is a bare name inside each stage's directory (a default when not given).
struct OutputDump {
  std::string file;               ///< absolute path after resolution
  std::int64_t every = 0;         ///< > 0 (0 until a strain spacing is resolved)
  std::vector<std::string> columns;
  StrainSpacing spacing;
};
struct OutputSeries {
  std::string file;               ///< CSV time series of global observables
  std::int64_t every = 0;         ///< > 0
  StrainSpacing spacing;
};
/// [output.strips]: strip profiles (SPEC.md section 5).
struct OutputStrips {
  std::string file;
  std::int64_t every = 0;  ///< > 0
  /// Target strip width: `width` itself, or with width_in_radii `width` times the largest
  /// radius R of the system (the paper's 2R = 1.4; "4R"). The run uses n = round(Ly / w)
  /// strips of width Ly / n and reports it in the file's header.
  double width = 2.0;
  bool width_in_radii = true;
  double target_width(double largest_radius) const {
    return width_in_radii ? width * largest_radius : width;
  }
  StrainSpacing spacing;
};
/// [output.particles]: per-particle snapshots (SPEC.md section 6).
struct OutputParticles {
  std::string file;
  std::int64_t every = 0;  ///< > 0
  StrainSpacing spacing;
};
struct OutputCheckpoint {
  std::string file;
  std::int64_t every = 0;         ///< > 0; also written at the end of the run
  StrainSpacing spacing;
};

/// Where a key of the final document was given: the profile file and line, or the --set
/// argument (line 0).
struct KeyOrigin {
  std::string file;
  int line = 0;
};

struct RunProfile {
  std::string source;             ///< path of the profile file ("<embedded>" for the default)
  /// The final document (overrides applied) as canonical TOML: sections and keys in schema
  /// order, comments dropped, floats in shortest round-trip form, paths as written (relative
  /// ones stay relative to base_dir). Stored in checkpoints; parse_profile(text, ...,
  /// base_dir) re-creates this profile.
  std::string text;
  std::string base_dir;           ///< absolute directory relative paths were resolved against
  /// Origin of every key and section given in the document, by dotted name ("contact.kn",
  /// "output.dump"), for messages about values that are checked later (files, data).
  std::map<std::string, KeyOrigin> origins;

  // [system]: exactly one of lammps_data / packing.
  std::optional<std::string> lammps_data;  ///< absolute path
  std::optional<PackingSpec> packing;

  // [contact]
  ContactLaw law;                 ///< kt / gamma_t "lammps-default" already resolved
  // [integrate]
  double dt = 0.05;               ///< > 0
  InertiaShape inertia = InertiaShape::disc;
  KernelIsa kernel = KernelIsa::automatic;  ///< [integrate] kernel
  // [shear]
  double rate = 0.0;              ///< true strain rate, any real (0 allowed); required
                                  ///< except in a sweep (there the stage's rate)
  // [neighbour]
  double skin = 0.2;              ///< > 0
  double near_skin = 0.05;        ///< >= 0 and < skin; 0: no near list (near_list.hpp)
  int sort_every = 20;            ///< >= 0, rebuilds between particle re-sorts
  // [run]
  std::int64_t steps = 0;         ///< >= 0; required except in a sweep
  int threads = 0;                ///< 0: OpenMP default
  // [output.*] (each optional)
  std::optional<OutputDump> dump;
  std::optional<OutputSeries> observables;
  std::optional<OutputStrips> strips;
  std::optional<OutputParticles> particles;
  std::optional<OutputCheckpoint> checkpoint;
  std::optional<std::string> final_data;  ///< [output.data] file: LAMMPS data at the end
  // [sweep] (sweep_spec.hpp): a rate sweep (`dstmd sweep`); then [shear] rate and [run]
  // steps are not written, outputs are per stage and [output.checkpoint] is not allowed.
  std::optional<SweepSpec> sweep;
  // [ensemble] (sweep_spec.hpp): members of a sweep; ensemble_members() makes them.
  std::optional<EnsembleSpec> ensemble;
  /// For a member of an ensemble: its index and its settings ("system.seed = 2, ...").
  std::optional<std::size_t> member_index;
  std::string member_label;
};

/// Parse a profile file; `overrides` are "section.key=value" strings from --set.
RunProfile load_profile(const std::string& path, const std::vector<std::string>& overrides = {});
/// Parse profile text (name is used in messages; relative paths resolve against base_dir).
RunProfile parse_profile(const std::string& text, const std::string& name,
                         const std::string& base_dir,
                         const std::vector<std::string>& overrides = {});
/// The embedded default profile (the README's main command): a generated packing, small
/// enough to finish in a few minutes on 2 cores. profiles/default.toml is the same text.
const std::string& embedded_default_profile();
/// Name used as RunProfile::source for the embedded default.
inline constexpr const char* kEmbeddedProfileName = "<embedded>";

/// An InputError about `dotted_key` of `profile`, located where the key was given (or at
/// its section, or the profile file itself when neither was given).
InputError profile_error(const RunProfile& profile, const std::string& dotted_key,
                         const std::string& what);

/// The profile with every default filled in and "lammps-default" resolved, paths absolute:
/// itself a valid profile that runs the same simulation (`dstmd profile show`).
std::string resolved_profile_toml(const RunProfile& profile);

/// The profile's document with the dotted keys or sections in `removed` taken out and
/// `overrides` ("section.key=<TOML value>", as --set) applied, validated again: a sweep's
/// stage profiles and an ensemble's members. Paths as written stay relative to base_dir.
RunProfile derive_profile(const RunProfile& profile, const std::vector<std::string>& removed,
                          const std::vector<std::string>& overrides);

/// The members of a profile with [ensemble]: each the profile without [ensemble], with the
/// member's settings, its sweep directory `<directory>/member-NNNN`. Throws InputError
/// naming the [ensemble] key when a member's value is not valid.
std::vector<RunProfile> ensemble_members(const RunProfile& profile);

/// `s` as a TOML basic string literal (for the values of derive_profile's overrides).
std::string toml_string(const std::string& s);

/// Every output's `every` from its strain spacing, for the shear rate `rate`, time step dt,
/// box height ly and small diameter d_small (strain_spacing.hpp); InputError naming the key
/// when the rate is 0. Outputs given in steps are left as they are.
void resolve_spacing(RunProfile& profile, double rate, double ly, double small_diameter);

/// Dotted keys whose values differ between two profile texts (as RunProfile::text), keys in
/// `ignored` excepted; integers and floats compare by value. Throws InputError naming the
/// text's name if a text is not valid TOML.
std::vector<std::string> profile_differences(const std::string& text_a, const std::string& name_a,
                                             const std::string& text_b, const std::string& name_b,
                                             const std::vector<std::string>& ignored);

}  // namespace dstmd
