// LAMMPS data files, atom_style sphere (read and write), in 2D.
//
// Atoms line: id type diameter density x y z [ix iy iz]. LAMMPS stores density =
// mass / (4/3 pi r^3) even in 2D and computes rmass = density * (4 pi / 3 * r * r * r) in
// that operation order; we do the same so masses agree bit for bit. Velocities line:
// id vx vy vz wx wy wz. A triclinic box has an "xy xz yz" line; its xy is the
// Lees–Edwards offset. Image flags, if present, are applied (x += ix Lx + iy xy,
// y += iy Ly) before wrapping into the primary cell with the Lees–Edwards rule.
#pragma once

#include <cstdint>
#include <string>

#include "lees_edwards_box.hpp"
#include "particles.hpp"

namespace dstmd {

struct LammpsData {
  Particles particles;      ///< positions shifted so that the box starts at (0, 0)
  double lx = 0, ly = 0;    ///< xhi - xlo, yhi - ylo
  double xlo = 0, ylo = 0;  ///< origin of the file's box (added back when writing)
  double tilt = 0;          ///< xy tilt (0 for an orthogonal box)
  bool has_velocities = false;
  std::int64_t timestep = 0;  ///< from the header comment "timestep = N" if present, else 0
};

/// Throws InputError(file, line, "", message) on any malformed content: missing header
/// counts, wrong number of columns, non-numeric fields, atoms outside the box in y by more
/// than one box length, duplicate or missing ids, non-positive diameter or density,
/// z-extent given, atom styles other than sphere.
LammpsData read_lammps_data(const std::string& path);

/// Writes a data file that LAMMPS (read_data, atom_style sphere) and read_lammps_data read
/// back: triclinic header with xy = offset, Atoms # sphere, Velocities, 17 significant
/// digits. Never overwrites an existing file unless overwrite is true.
void write_lammps_data(const std::string& path, const Particles& p, const LeesEdwardsBox& box,
                       double offset, std::int64_t timestep, bool overwrite);

}  // namespace dstmd
