// The per-particle pass (kernels/particle_pass.hpp) compiled for each instruction set
// computes bitwise what the baseline build computes: every operation is the same IEEE
// operation (no contraction), only the vector width differs.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "particle_pass.hpp"
#include "simulation.hpp"
#include "test_support.hpp"

namespace dstmd {
namespace {

struct PassOutput {
  Particles particles;
  std::vector<double> rows;
  DisplacementMaxima maxima;
};

/// One fused pass (reduce + closing kick + opening kick + drift + rows) over a sheared
/// dense scene, with non-trivial forces, records, build positions and viscous drag.
PassOutput run_pass(ParticlePassFn pass) {
  static const test::Scene scene = test::relaxed_scene(24, 20, 1.15, 1e-3, 1e-3, 11);
  EngineSettings settings;
  settings.viscous_damping = 0.01;
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05), settings);
  sim.run(30);
  PassOutput out{sim.particles(), {}, {}};
  Particles& p = out.particles;
  const VerletList& list = sim.verlet_list();
  std::vector<double> x0(p.x.begin(), p.x.end()), y0(p.y.begin(), p.y.end());
  for (std::size_t a = 0; a < p.size(); ++a) {  // a reference state slightly off
    x0[a] -= 1e-3 * static_cast<double>(a % 7);
    y0[a] += 1e-3 * static_cast<double>(a % 5);
  }
  out.rows.assign(kKinematicRow * padded_size(p.size()), 0.0);
  ParticlePassArgs a = particle_pass_args(p, list, out.rows.data(), settings);
  a.reduce = true;
  a.kick_after_reduce = true;
  a.open = true;
  a.x0 = x0.data();
  a.y0 = y0.data();
  a.gamma = 3e-4;
  // Two uneven ranges: the remainder loops run too.
  const std::size_t cut = p.size() / 3 + 1;
  pass(a, 0, cut, out.maxima);
  pass(a, cut, p.size(), out.maxima);
  return out;
}

bool same_bits(const aligned_vector<double>& a, const aligned_vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(ParticlePass, EveryInstructionSetComputesTheBaselineBitwise) {
  const PassOutput base = run_pass(particle_pass_baseline);
  ASSERT_GT(base.maxima.first, 0.0);
  for (KernelIsa isa : {KernelIsa::avx2, KernelIsa::avx512}) {
    if (!isa_available(isa)) continue;
    const PassOutput v = run_pass(select_particle_pass(isa));
    const Particles &p = v.particles, &q = base.particles;
    for (const auto& [name, a, b] :
         {std::tuple{"fx", &p.fx, &q.fx}, {"fy", &p.fy, &q.fy}, {"torque", &p.torque, &q.torque},
          {"vx", &p.vx, &q.vx}, {"vy", &p.vy, &q.vy}, {"omega", &p.omega, &q.omega},
          {"x", &p.x, &q.x}, {"y", &p.y, &q.y}})
      EXPECT_TRUE(same_bits(*a, *b)) << isa_name(isa) << " " << name;
    EXPECT_EQ(std::memcmp(v.rows.data(), base.rows.data(), v.rows.size() * sizeof(double)), 0)
        << isa_name(isa) << " rows";
    EXPECT_EQ(v.maxima.first, base.maxima.first) << isa_name(isa);
    EXPECT_EQ(v.maxima.second, base.maxima.second) << isa_name(isa);
  }
}

TEST(ParticlePass, ReferenceAndSse2UseTheBaseline) {
  EXPECT_EQ(select_particle_pass(KernelIsa::reference), particle_pass_baseline);
  EXPECT_EQ(select_particle_pass(KernelIsa::sse2), particle_pass_baseline);
}

}  // namespace
}  // namespace dstmd
