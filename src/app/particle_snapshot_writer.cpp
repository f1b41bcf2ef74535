#include <dstmd/app/particle_snapshot_writer.hpp>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <stdexcept>

#include <dstmd/core/write_check.hpp>

namespace dstmd {

const std::vector<std::string>& ParticleSnapshotWriter::columns() {
  static const std::vector<std::string> cols = {
      "id", "type", "radius", "x", "y", "vx", "vy", "omega", "torque", "shear_stress", "contacts"};
  return cols;
}

std::string ParticleSnapshotWriter::header(std::size_t n) {
  std::string cols;
  for (const auto& c : columns()) cols += " " + c;
  return "# dstmd per-particle snapshots (SPEC.md section 6), " + std::to_string(n) +
         " particles per frame. A frame: the line '" + kFramePrefix +
         "<step> time <t> strain <true strain> boundary_displacement <true strain x Ly> box "
         "<Lx> <Ly> offset <Lees-Edwards offset>', then one row per particle in id order.\n"
         "# shear_stress s_i = -(1/(2 a_i)) sum_{c on i} r^c_x f^c_y with a_i = pi R_i^2, the "
         "disk's own area (not a Voronoi cell): sum_i a_i s_i = A (sigma_xy,n + sigma_xy,t), "
         "the global contact stress. torque: sum of the contact torques on i (the dump's "
         "tqz); contacts: touching contacts of i at this step; x, y in the primary cell up to "
         "the skin (wrapped at list builds, as the dump).\n"
         "# units: those of the input (the paper's: length = small diameter, mass = area with "
         "density 1, time from kn and dt); velocity length/time, omega 1/time, torque "
         "force*length, shear_stress force/length (a 2D stress).\n"
         "# numpy: np.loadtxt(path).reshape(-1, " +
         std::to_string(n) + ", " + std::to_string(columns().size()) +
         ") (comment lines are skipped)\n"
         "# columns:" +
         cols + "\n";
}

ParticleSnapshotWriter::ParticleSnapshotWriter(const std::string& path, std::size_t n,
                                               bool overwrite, bool append) {
  const RecordFile r = open_record_file(path, "particle snapshot file", overwrite, append);
  f_ = r.file;
  path_ = path;
  if (r.needs_header) std::fputs(header(n).c_str(), f_);
}

ParticleSnapshotWriter::~ParticleSnapshotWriter() {
  if (f_) std::fclose(f_);
}

void ParticleSnapshotWriter::write(const Particles& p, const LeesEdwardsBox& box,
                                   const ParticleStress& s) {
  const std::size_t n = p.size();
  if (s.id.size() != n || !std::equal(s.id.begin(), s.id.end(), p.id.begin()))
    throw std::logic_error("ParticleSnapshotWriter: the sample is not of these particles");
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), std::size_t{0});
  std::sort(order_.begin(), order_.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  const auto z = [](double x) { return x + 0.0; };  // no "-0" in the file
  std::fprintf(f_,
               "%s%lld time %.17g strain %.17g boundary_displacement %.17g box %.17g %.17g "
               "offset %.17g\n",
               kFramePrefix, static_cast<long long>(s.step), z(s.time), z(s.strain),
               z(s.boundary_displacement), box.lx(), box.ly(), z(box.offset(s.step)));
  for (const std::size_t a : order_)
    std::fprintf(f_, "%lld %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d\n",
                 static_cast<long long>(p.id[a]), static_cast<int>(p.type[a]), p.radius[a],
                 z(p.x[a]), z(p.y[a]), z(p.vx[a]), z(p.vy[a]), z(p.omega[a]), z(p.torque[a]),
                 z(s.shear_stress[a]),
                 static_cast<int>(s.contacts[a]));
  require_written(f_, "particle snapshot file", path_);
}

void ParticleSnapshotWriter::flush() { flush_written(f_, "particle snapshot file", path_); }

}  // namespace dstmd
