// Per-particle snapshots as text (SPEC.md section 6): LAMMPS-dump-like frames that numpy
// reads directly. A file header (comment lines: definitions, units, columns), then per
// frame a comment line
//   # ITEM: TIMESTEP <step> time <t> strain <true strain> boundary_displacement <gamma>
//     box <Lx> <Ly> offset <s>                                        (one line)
// and one row per particle in id order:
//   id type radius x y vx vy omega torque shear_stress contacts
// so np.loadtxt(path).reshape(frames, N, 11) gives the frames as one array.
#pragma once

#include <cstdint>
#include <cstdio>
#include <dstmd/analysis/particle_stress.hpp>
#include <dstmd/core/lees_edwards_box.hpp>
#include <dstmd/core/particles.hpp>
#include <string>
#include <vector>

namespace dstmd {

class ParticleSnapshotWriter {
 public:
  /// Refuses (InputError) to replace an existing file unless overwrite; append continues
  /// an existing file (the header only if it is new). n: particles per frame.
  ParticleSnapshotWriter(const std::string& path, std::size_t n, bool overwrite,
                         bool append = false);
  ~ParticleSnapshotWriter();
  ParticleSnapshotWriter(const ParticleSnapshotWriter&) = delete;
  ParticleSnapshotWriter& operator=(const ParticleSnapshotWriter&) = delete;

  /// One frame: `stress` measured at the step of `p` (same particle order). The torque
  /// column is p.torque (the dump's tqz), shear_stress and contacts come from `stress`.
  void write(const Particles& p, const LeesEdwardsBox& box, const ParticleStress& stress);
  void flush();

  /// The file header for n particles (comment lines, ending with the column line).
  static std::string header(std::size_t n);
  static const std::vector<std::string>& columns();
  /// The prefix of a frame line.
  static constexpr const char* kFramePrefix = "# ITEM: TIMESTEP ";

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
  std::vector<std::size_t> order_;  ///< particle indices in id order (kept between frames)
};

}  // namespace dstmd
