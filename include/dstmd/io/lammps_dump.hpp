// LAMMPS custom dumps (text), as written by `dump custom` with `dump_modify format float
// %.17g sort id`: triclinic header "ITEM: BOX BOUNDS xy xz yz pp pp pp" whose xy tilt is
// the Lees–Edwards offset, so OVITO shows the sheared cell.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/particles.hpp>

namespace dstmd {

/// Columns a dump may carry: id type radius mass x y vx vy omegaz fx fy tqz
/// (also z vz fz tqx tqy omegax omegay written as 0 for OVITO/LAMMPS tools).
bool is_dump_column(const std::string& name);

class DumpWriter {
 public:
  /// Opens `path` for writing. Throws if the file exists and !overwrite, or if a column is
  /// unknown (checked before anything is created). append: continue an existing dump.
  DumpWriter(const std::string& path, std::vector<std::string> columns, bool overwrite,
             bool append = false);
  ~DumpWriter();
  DumpWriter(const DumpWriter&) = delete;
  DumpWriter& operator=(const DumpWriter&) = delete;

  /// One frame, atoms sorted by id, floats with 17 significant digits, tilt = offset.
  void write_frame(std::int64_t timestep, const Particles& p, const LeesEdwardsBox& box,
                   double offset);
  void flush();

 private:
  std::FILE* f_ = nullptr;
  std::vector<std::string> columns_;
  std::string path_;
};

/// One frame of a LAMMPS text dump, for tests and tools: columns by name, rows sorted by id.
struct DumpFrame {
  std::int64_t timestep = 0;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, xy = 0;
  std::vector<std::string> columns;
  std::map<std::string, std::vector<double>> values;  ///< column -> per-atom values
};
/// Reads every frame of a LAMMPS custom dump (orthogonal or triclinic header).
std::vector<DumpFrame> read_lammps_dump(const std::string& path);

/// How far a particle state is from a LAMMPS dump frame (validation against LAMMPS).
/// Particles are matched by id. Both programs wrap only at their own neighbour-list
/// builds, so a particle may sit in another Lees–Edwards image: with k = round((y - y_ref)
/// / Ly), y is compared as y - k Ly, x as x - k unfold_offset modulo Lx and vx as
/// vx - k rate Ly. The deviation of column c is |a - b| / max(|b|, scale_c) with scale_c
/// the root mean square of the reference column (so values near zero, e.g. the forces on
/// rattlers, are judged on the column's magnitude).
struct FrameDeviation {
  std::map<std::string, double> max_relative;    ///< per column
  std::map<std::string, std::int64_t> worst_id;  ///< particle with the largest deviation
  std::size_t unfolded = 0;                      ///< particles found in another image (k != 0)
  int max_abs_image = 0;                         ///< max |k|
};
/// columns: any of x y vx vy omegaz fx fy tqz (all must be in the frame). Throws
/// std::invalid_argument if the ids of `p` and the frame differ.
FrameDeviation compare_with_dump_frame(const DumpFrame& reference, const Particles& p, double lx,
                                       double ly, double unfold_offset, double boundary_velocity,
                                       const std::vector<std::string>& columns);

}  // namespace dstmd
