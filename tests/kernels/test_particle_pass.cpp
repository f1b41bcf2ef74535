// The per-particle pass (kernels/particle/particle_pass.hpp) compiled for each instruction set
// computes bitwise what the baseline build computes: every operation is the same IEEE
// operation (no contraction), only the vector width differs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <vector>

#include <dstmd/kernels/particle/particle_pass.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/stream_schedule.hpp>
#include "support/test_support.hpp"

namespace dstmd {
namespace {

struct PassOutput {
  Particles particles;
  std::vector<double> rows;
  SkinMaxima maxima;
  std::vector<double> x0, y0, xn, yn, weight;  // the two references
};

/// One fused pass (reduce + closing kick + opening kick + drift + rows) over a sheared
/// dense scene, with non-trivial forces, records, build positions and viscous drag.
template <class Pass>
PassOutput run_pass(Pass pass, bool near = true) {
  static const test::Scene scene = test::relaxed_scene(24, 20, 1.15, 1e-3, 1e-3, 11);
  EngineSettings settings;
  settings.viscous_damping = 0.01;
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05), settings);
  sim.run(30);
  PassOutput out{sim.particles(), {}, {}, {}, {}, {}, {}, {}};
  Particles& p = out.particles;
  const VerletList& list = sim.verlet_list();
  std::vector<double>&x0 = out.x0, &y0 = out.y0, &xn = out.xn, &yn = out.yn;
  x0.assign(p.x.begin(), p.x.end());
  y0.assign(p.y.begin(), p.y.end());
  xn = x0;
  yn = y0;
  out.weight.assign(p.size(), 1.0);
  for (std::size_t a = 0; a < p.size(); ++a) {  // reference states slightly off
    x0[a] -= 1e-3 * static_cast<double>(a % 7);
    y0[a] += 1e-3 * static_cast<double>(a % 5);
    xn[a] += 1e-3 * static_cast<double>(a % 3);
    yn[a] -= 1e-3 * static_cast<double>(a % 11);
    if (a % 5 == 2) out.weight[a] = 0.0;  // exempt from the near list's check
  }
  out.rows.assign(kKinematicRow * padded_size(p.size()), 0.0);
  ParticlePassArgs a = particle_pass_args(p, list.record_view(), out.rows.data(), sim.box().dt(),
                                          settings.viscous_damping);
  a.reduce = true;
  a.kick_after_reduce = true;
  a.open = true;
  a.list_reference = DisplacementReference{x0.data(), y0.data(), 3e-4};
  if (near)
    a.near_reference = DisplacementReference{xn.data(), yn.data(), -1e-4, out.weight.data()};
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
  ASSERT_GT(base.maxima.list.first, 0.0);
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
    EXPECT_EQ(v.maxima.list.first, base.maxima.list.first) << isa_name(isa);
    EXPECT_EQ(v.maxima.list.second, base.maxima.list.second) << isa_name(isa);
    EXPECT_EQ(v.maxima.near.first, base.maxima.near.first) << isa_name(isa);
    EXPECT_EQ(v.maxima.near.second, base.maxima.near.second) << isa_name(isa);
  }
}

/// The two largest squared displacements against a reference, the slow way.
DisplacementMaxima top_two(const PassOutput& out, const std::vector<double>& x0,
                           const std::vector<double>& y0, double gamma,
                           const std::vector<double>* weight = nullptr) {
  std::vector<double> u2;
  const Particles& p = out.particles;
  for (std::size_t a = 0; a < p.size(); ++a) {
    const double ux = p.x[a] - x0[a] - gamma * y0[a], uy = p.y[a] - y0[a];
    if (!weight || (*weight)[a] != 0.0) u2.push_back(ux * ux + uy * uy);
  }
  std::sort(u2.begin(), u2.end());
  DisplacementMaxima m;
  m.first = u2.back();
  m.second = u2[u2.size() - 2];
  return m;
}

TEST(ParticlePass, MeasuresTheDisplacementsAgainstBothReferences) {
  const PassOutput out = run_pass(particle_pass_baseline);
  const DisplacementMaxima list = top_two(out, out.x0, out.y0, 3e-4);
  const DisplacementMaxima near = top_two(out, out.xn, out.yn, -1e-4, &out.weight);
  EXPECT_EQ(out.maxima.list.first, list.first);
  EXPECT_EQ(out.maxima.list.second, list.second);
  EXPECT_EQ(out.maxima.near.first, near.first);
  EXPECT_EQ(out.maxima.near.second, near.second);
  EXPECT_NE(list.first, near.first);  // the references really differ
  // The weights matter: without them the near maxima would be others.
  const DisplacementMaxima unweighted = top_two(out, out.xn, out.yn, -1e-4);
  EXPECT_TRUE(unweighted.first != near.first || unweighted.second != near.second);
}

TEST(ParticlePass, TheFusedLoopOfAStreamedStepComputesTheSeparatePassesBitwise) {
  // A streamed step's pass runs the closing kick, the opening kick, the drift, the skin
  // measurements and the rows in one loop; it must leave exactly what the separate
  // functions leave, for ranges with and without a remainder, with and without the near
  // list's reference.
  auto separate = [](const ParticlePassArgs& a, std::size_t begin, std::size_t end,
                     SkinMaxima& maxima) {
    reduce_pair_forces(a.records, a.radius, a.fx, a.fy, a.torque, begin, end);
    for (std::size_t k = begin; k < end; ++k) {
      a.fx[k] -= a.drag * a.vx[k];
      a.fy[k] -= a.drag * a.vy[k];
    }
    half_kick(begin, end, a.half_dt_over_mass, a.half_dt_over_inertia, a.fx, a.fy, a.torque,
              a.vx, a.vy, a.omega);
    kick_drift(begin, end, a.dt, a.half_dt_over_mass, a.half_dt_over_inertia, a.fx, a.fy,
               a.torque, a.vx, a.vy, a.omega, a.x, a.y, a.list_reference, a.near_reference,
               maxima);
    pack_kinematic_rows(begin, end, a.x, a.y, a.vx, a.vy, a.rows);
  };
  for (bool near : {true, false}) {
    for (KernelIsa isa : {KernelIsa::sse2, KernelIsa::avx2, KernelIsa::avx512}) {
      if (!isa_available(isa)) continue;
      const PassOutput fused = run_pass(select_particle_pass(isa), near);
      const PassOutput apart = run_pass(separate, near);
      const Particles &p = fused.particles, &q = apart.particles;
      for (const auto& [name, a, b] :
           {std::tuple{"fx", &p.fx, &q.fx}, {"torque", &p.torque, &q.torque}, {"vx", &p.vx, &q.vx},
            {"vy", &p.vy, &q.vy}, {"omega", &p.omega, &q.omega}, {"x", &p.x, &q.x},
            {"y", &p.y, &q.y}})
        EXPECT_TRUE(same_bits(*a, *b)) << isa_name(isa) << " " << name << " near " << near;
      EXPECT_EQ(fused.rows, apart.rows) << isa_name(isa);
      EXPECT_EQ(fused.maxima.list.first, apart.maxima.list.first) << isa_name(isa);
      EXPECT_EQ(fused.maxima.list.second, apart.maxima.list.second) << isa_name(isa);
      EXPECT_EQ(fused.maxima.near.first, apart.maxima.near.first) << isa_name(isa);
      EXPECT_EQ(fused.maxima.near.second, apart.maxima.near.second) << isa_name(isa);
      EXPECT_EQ(fused.maxima.near.first > 0.0, near);
    }
  }
}

// The reduction in the schedule's order (whole blocks by incident count) gives every
// particle bitwise the sums of index order, for ranges that start and end inside blocks,
// on block boundaries, and within one block.
TEST(ParticlePass, ReductionInIncidentCountOrderIsBitwiseTheIndexOrder) {
  static const test::Scene scene = test::relaxed_scene(24, 20, 1.15, 1e-3, 1e-3, 11);
  Simulation sim(scene.particles, LeesEdwardsBox(scene.lx, scene.ly, 1e-3, 0.05),
                 EngineSettings{});
  sim.run(30);
  const Particles& p = sim.particles();
  const VerletList& list = sim.verlet_list();
  const std::size_t n = p.size();
  const std::vector<std::uint32_t> order = reduction_order(list.incident_start.data(), n);
  ASSERT_GT(n, 4 * kReductionBlock);
  PairRecordView plain = list.record_view(), ordered = plain;
  ordered.order = order.data();
  struct Range {
    std::size_t begin, end;
  };
  for (const Range r : {Range{0, n}, Range{5, n - 3}, Range{kReductionBlock, 3 * kReductionBlock},
                        Range{kReductionBlock + 1, kReductionBlock + 9}, Range{0, 100}}) {
    std::vector<double> f1(3 * n, 7.0), f2(3 * n, 7.0);  // untouched outside the range
    reduce_pair_forces(plain, p.radius.data(), f1.data(), f1.data() + n, f1.data() + 2 * n,
                       r.begin, r.end);
    reduce_pair_forces(ordered, p.radius.data(), f2.data(), f2.data() + n, f2.data() + 2 * n,
                       r.begin, r.end);
    EXPECT_EQ(std::memcmp(f1.data(), f2.data(), f1.size() * sizeof(double)), 0)
        << "range " << r.begin << ".." << r.end;
    EXPECT_NE(f1[r.begin], 7.0);
  }
}

TEST(ParticlePass, ReferenceAndSse2UseTheBaseline) {
  EXPECT_EQ(select_particle_pass(KernelIsa::reference), particle_pass_baseline);
  EXPECT_EQ(select_particle_pass(KernelIsa::sse2), particle_pass_baseline);
}

}  // namespace
}  // namespace dstmd
