#include <dstmd/engine/state_guard.hpp>

#include <fmt/format.h>

#include <cmath>

namespace dstmd {

std::optional<std::string> state_out_of_bounds(const Simulation& sim, const StateBounds& b) {
  const Particles& p = sim.particles();
  const LeesEdwardsBox& box = sim.box();
  // Velocities first: they blow up before the overlaps do.
  const double limit = b.step_over_skin * sim.settings().neighbours.skin / box.dt();
  for (std::size_t a = 0; a < p.size(); ++a) {
    const double ux = p.vx[a] - box.shear_rate() * p.y[a];
    const double speed = std::hypot(ux, p.vy[a]);
    if (speed > limit)
      return fmt::format("particle id {} moves at {:.3g} relative to the shear flow, {:.3g} of "
                         "the neighbour skin per step (bound {:g}): its kinetic energy is out "
                         "of bounds",
                         p.id[a], speed, speed * box.dt() / sim.settings().neighbours.skin,
                         b.step_over_skin);
  }
  // Overlaps of the listed pairs, by minimum image in the sheared box at the offset of the
  // state's geometry.
  const VerletList& list = sim.pair_lists().verlet_pairs();
  const double s = sim.geometry_offset(), lx = box.lx(), ly = box.ly();
  for (std::size_t c = 0; c < list.size(); ++c) {
    const auto i = static_cast<std::size_t>(list.i[c]), j = static_cast<std::size_t>(list.j[c]);
    double dy = p.y[j] - p.y[i];
    const double k = std::round(dy / ly);
    dy -= k * ly;
    double dx = p.x[j] - p.x[i] - k * s;
    dx -= std::round(dx / lx) * lx;
    const double r = std::hypot(dx, dy);
    const double small = std::fmin(p.radius[i], p.radius[j]);
    const double overlap = p.radius[i] + p.radius[j] - r;
    if (overlap > b.overlap_over_radius * small)
      return fmt::format("particles id {} and {} overlap by {:.3g} of the smaller radius "
                         "(bound {:g}): one disk was driven into the other",
                         p.id[i], p.id[j], overlap / small, b.overlap_over_radius);
  }
  return std::nullopt;
}

}  // namespace dstmd
