// LAMMPS data files, atom_style sphere (read and write), in 2D.
//
// Atoms line: id type diameter density x y z [ix iy iz]. LAMMPS stores density =
// mass / (4/3 pi r^3) even in 2D and computes rmass = density * (4 pi / 3 * r * r * r) in
// that operation order; we do the same so masses agree bit for bit. Velocities line:
// id vx vy vz wx wy wz. A triclinic box has an "xy xz yz" line; its xy is the
// Lees–Edwards offset.
//
// Image flags, if present, are read and kept in LammpsData::image_x/image_y but NOT applied
// to the positions. LAMMPS integrates the in-box coordinates; its image flags only count
// past crossings for unwrapping. Under `fix deform remap v` each y crossing also shifted
// vx by -/+ rate Ly, so the unwrapped position x + ix Lx + iy xy, y + iy Ly paired with the
// stored vx is not an equivalent state: the engine's Lees–Edwards wrap would shift vx a
// second time (start.data has 23 atoms with iy != 0, and applying them breaks the match
// with traj.dump by exactly rate Ly in their vx). An atom with y outside [ylo, yhi) (by at
// most one box length) is mapped into the box as LAMMPS's read_data does (y -/+ Ly,
// x -/+ xy, velocity unchanged), so both programs start from the same state. x is not
// wrapped here (the engine wraps it at the first list build). Atoms farther than one box
// length outside (in x or y) are refused: not an image but a broken file (LAMMPS itself
// refuses atoms it cannot assign to the box).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/particles.hpp>

namespace dstmd {

struct LammpsData {
  Particles particles;      ///< positions shifted so that the box starts at (0, 0)
  double lx = 0, ly = 0;    ///< xhi - xlo, yhi - ylo
  double xlo = 0, ylo = 0;  ///< origin of the file's box (added back when writing)
  double tilt = 0;          ///< xy tilt (0 for an orthogonal box)
  bool has_velocities = false;
  std::int64_t timestep = 0;  ///< from the header comment "timestep = N" if present, else 0
  /// Image flags ix, iy of each particle (same order as `particles`), 0 if absent.
  /// Bookkeeping only; see the file comment for why they are not applied.
  std::vector<std::int32_t> image_x, image_y;
  /// The line of the file each particle was read from (same order), for messages.
  std::vector<int> atom_line;
};

/// LAMMPS's sphere mass: r = 0.5 diameter, density * (4.0*M_PI/3.0 * r*r*r) in that order.
double sphere_mass_from_density(double density, double diameter);
/// The density to write for a sphere of this mass: mass / volume, or a neighbouring double
/// if that gives sphere_mass_from_density(d, diameter) == mass. Masses made as density *
/// volume (all LAMMPS masses) and pi r^2 for r = 0.5, 0.7 survive a write/read bit for bit;
/// about one arbitrary double in ten cannot be hit by any density and comes back 1 ulp off.
double sphere_density_for_mass(double mass, double diameter);

/// Throws InputError(file, line, "", message) on any malformed content: missing header
/// counts, wrong number of columns, non-numeric fields, atoms outside the box in x or y by
/// more than one box length, duplicate or missing ids, non-positive diameter or density,
/// z-extent given, atom styles other than sphere.
LammpsData read_lammps_data(const std::string& path);

/// Refuses (InputError naming both atoms and the line of the second) a pair whose centres
/// are closer than half their radii sum, nearest Lees–Edwards image: coincident or nearly
/// coincident disks, which no compressed or sheared packing has (its deepest overlaps are
/// about 0.09 small diameters at phi 0.81) and where the contact law has no meaning
/// (coincident centres have no contact normal). O(N), a spatial hash. A run checks every
/// data file it starts from; read_lammps_data itself accepts any positions.
void refuse_deep_overlaps(const LammpsData& d, const std::string& path);

/// Writes a data file that LAMMPS (read_data, atom_style sphere) and read_lammps_data read
/// back: triclinic header with xy = offset (folded into [-Lx/2, Lx/2], which LAMMPS
/// requires; the same geometry), Atoms # sphere, Velocities, 17 significant digits, image
/// flags 0. Particles with y outside [0, Ly) are written as their Lees–Edwards image in the
/// cell taken with the previous step's offset (offset - rate Ly dt), the geometry in which
/// LAMMPS and the engine would wrap them at their next list build (SPEC.md section 2).
/// Never overwrites an existing file unless overwrite is true (checked atomically before
/// anything is created; throws InputError).
void write_lammps_data(const std::string& path, const Particles& p, const LeesEdwardsBox& box,
                       double offset, std::int64_t timestep, bool overwrite);

}  // namespace dstmd
