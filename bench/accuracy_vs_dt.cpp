// What the time step costs in accuracy (the one setting that trades speed for accuracy
// directly: the cost of a strain is proportional to 1/dt). Not a timing benchmark: it
// prints two tables for bench/RESULTS.md.
//
// 1. Head-on collisions of the paper's three pair types (SPEC.md section 1) against the
//    analytic contact time and restitution of the linear spring-dashpot (both damping
//    conventions' analytic forms: t_c = pi / sqrt(w0^2 - g^2/4), e = exp(-g t_c / 2)).
// 2. A sheared packing (generated at dt = 0.05, then sheared from the same state at each
//    dt): mean shear stress, pressure and coordination over the second half of the strain,
//    with standard errors from 10 blocks, and the wall time per unit strain.
//
//   build/bench/accuracy_vs_dt [N=1024] [phi=0.80] [rate=1e-4] [strain=2] [threads=1]
//                              [seed=1] [shear-only]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <dstmd/analysis/observables.hpp>
#include <dstmd/app/packing.hpp>
#include <dstmd/engine/simulation.hpp>
#include <dstmd/engine/time_step_stability.hpp>

namespace {

using namespace dstmd;

const double kDts[] = {0.0125, 0.025, 0.05, 0.1, 0.2, 0.4};

struct Collision {
  double contact_time = 0, restitution = 0;
};

// Two disks on the x axis approaching head-on at relative speed v0, centre-of-mass frame,
// first touching at `phase` (in [0, 1)) of a step; crossings of zero overlap interpolated
// linearly between steps. The exit velocity depends on where the contact's end falls
// between two steps, so the table reports the mean and the largest deviation over phases.
Collision simulate_collision(double ri, double rj, double dt, double phase) {
  Particles p;
  p.resize(2);
  const double v0 = 0.01, gap = phase * v0 * dt;
  p.id[0] = 1, p.id[1] = 2;
  p.radius[0] = ri, p.radius[1] = rj;
  p.mass[0] = M_PI * ri * ri, p.mass[1] = M_PI * rj * rj;
  p.x[0] = 10.0, p.y[0] = 10.0;
  p.x[1] = 10.0 + ri + rj + gap, p.y[1] = 10.0;
  const double mt = p.mass[0] + p.mass[1];
  p.vx[0] = v0 * p.mass[1] / mt;
  p.vx[1] = -v0 * p.mass[0] / mt;
  EngineSettings s;  // the paper's law, mass-weighted damping, disc inertia
  Simulation sim(p, LeesEdwardsBox(20.0, 20.0, 0.0, dt), s);
  const auto overlap = [&] {
    const Particles& q = sim.particles();
    return ri + rj - std::fabs(q.x[1] - q.x[0]);
  };
  double t_start = -1, t_end = -1, prev = overlap();
  for (int k = 1; k < 100000 && t_end < 0; ++k) {
    sim.step();
    const double now = overlap(), t = k * dt;
    if (prev <= 0 && now > 0) t_start = t - dt * now / (now - prev);
    if (prev > 0 && now <= 0) t_end = t - dt * now / (now - prev);
    prev = now;
  }
  const Particles& q = sim.particles();
  return {t_end - t_start, (q.vx[1] - q.vx[0]) / v0};
}

Collision analytic_collision(double ri, double rj) {
  const double mi = M_PI * ri * ri, mj = M_PI * rj * rj;
  const OscillatorMode normal =
      contact_stability(ContactLaw{}, InertiaShape::disc, 0.0, mi, mj).normal;
  const double tc = normal.contact_time();
  return {tc, std::exp(-0.5 * normal.damping_rate * tc)};
}

void collisions() {
  constexpr int kPhases = 16;
  std::printf(
      "## Head-on collisions (paper parameters, mass-weighted damping), %d contact "
      "phases per row\n\n",
      kPhases);
  std::printf("| dt | dt / t_c | pair | t_c error, mean | e error, mean | e error, largest |\n");
  std::printf("|---|---|---|---|---|---|\n");
  const double pairs[3][2] = {{0.5, 0.5}, {0.5, 0.7}, {0.7, 0.7}};
  for (double dt : kDts) {
    for (const auto& r : pairs) {
      const Collision want = analytic_collision(r[0], r[1]);
      double tc_mean = 0, e_mean = 0, e_worst = 0;
      for (int k = 0; k < kPhases; ++k) {
        const Collision got = simulate_collision(r[0], r[1], dt, (k + 0.5) / kPhases);
        const double de = got.restitution / want.restitution - 1.0;
        tc_mean += (got.contact_time / want.contact_time - 1.0) / kPhases;
        e_mean += de / kPhases;
        if (std::fabs(de) > std::fabs(e_worst)) e_worst = de;
      }
      std::printf("| %g | 1/%.0f | %g-%g | %+.2e | %+.2e | %+.2e |\n", dt, want.contact_time / dt,
                  r[0], r[1], tc_mean, e_mean, e_worst);
    }
  }
  std::printf("\nanalytic: ");
  for (const auto& r : pairs) {
    const Collision a = analytic_collision(r[0], r[1]);
    std::printf("%g-%g t_c %.4f e %.4f;  ", r[0], r[1], a.contact_time, a.restitution);
  }
  std::printf("\n\n");
}

struct Estimate {
  double mean = 0, error = 0;  ///< mean and standard error from block means
};

Estimate block_estimate(const std::vector<double>& x, int blocks) {
  const std::size_t per = x.size() / static_cast<std::size_t>(blocks);
  std::vector<double> means;
  for (int b = 0; b < blocks; ++b) {
    double s = 0;
    for (std::size_t k = 0; k < per; ++k) s += x[static_cast<std::size_t>(b) * per + k];
    means.push_back(s / static_cast<double>(per));
  }
  Estimate e;
  for (double m : means) e.mean += m / blocks;
  double var = 0;
  for (double m : means) var += (m - e.mean) * (m - e.mean);
  e.error = std::sqrt(var / (blocks - 1) / blocks);
  return e;
}

void sheared_packing(std::size_t n, double phi, double rate, double strain, std::uint64_t seed) {
  PackingSpec spec;
  spec.n = static_cast<std::int64_t>(n);
  spec.phi = phi;
  spec.seed = seed;
  EngineSettings base;
  const Packing pk = prepare_packing(spec, base.law, 0.05, base.inertia);
  std::printf(
      "## Sheared packing: N = %zu, phi = %g, rate %g, strain %g (means over the "
      "second half, +- standard error of 10 blocks), %d thread(s)\n\n",
      n, phi, rate, strain, omp_get_max_threads());
  std::printf(
      "| dt | steps | sigma_xy (contact + kinetic) | pressure | z | list builds | wall s "
      "| ns/particle-step |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (double dt : kDts) {
    if (dt > 0.2) continue;  // t_c / 5: the packing boils (see the collisions)
    Particles p = pk.particles;
    for (std::size_t a = 0; a < p.size(); ++a) p.vx[a] = rate * p.y[a];
    EngineSettings s = base;
    const LeesEdwardsBox box(pk.lx, pk.ly, rate, dt, 0.0, 0);
    Simulation sim(p, box, s);
    const std::int64_t steps = std::llround(strain / (rate * dt));
    const std::int64_t samples = 400, every = std::max<std::int64_t>(1, steps / samples);
    GlobalObservablesHook hook(n);
    std::vector<double> sxy, pressure, z;
    const auto t0 = std::chrono::steady_clock::now();
    sim.setup();
    for (std::int64_t done = 0; done + every <= steps; done += every) {
      hook.reset();
      sim.run(every, hook);
      const GlobalObservables g = hook.finish(sim);
      if (done + every > steps / 2) {
        sxy.push_back(g.stress_normal.xy + g.stress_tangential.xy + g.stress_kinetic.xy);
        pressure.push_back(g.pressure);
        z.push_back(g.coordination);
      }
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Estimate a = block_estimate(sxy, 10), b = block_estimate(pressure, 10),
                   c = block_estimate(z, 10);
    std::printf("| %g | %lld | %.4e +- %.1e | %.4e +- %.1e | %.3f +- %.3f | %lld | %.1f | %.1f |\n",
                dt, static_cast<long long>(steps), a.mean, a.error, b.mean, b.error, c.mean,
                c.error, static_cast<long long>(sim.neighbour_search().builds()), wall,
                1e9 * wall / (static_cast<double>(steps) * static_cast<double>(n)));
    std::fflush(stdout);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 1024;
  const double phi = argc > 2 ? std::atof(argv[2]) : 0.80;
  const double rate = argc > 3 ? std::atof(argv[3]) : 1e-4;
  const double strain = argc > 4 ? std::atof(argv[4]) : 2.0;
  const int threads = argc > 5 ? std::atoi(argv[5]) : 1;
  const std::uint64_t seed = argc > 6 ? std::strtoull(argv[6], nullptr, 10) : 1;
  const bool only_shear = argc > 7 && std::string(argv[7]) == "shear-only";
  if (n < 16 || !(phi > 0 && phi < 0.95) || !(rate > 0) || !(strain > 0) || threads < 1) {
    std::fprintf(stderr,
                 "usage: accuracy_vs_dt [N>=16] [0<phi<0.95] [rate>0] [strain>0] [threads>=1] "
                 "[seed] [shear-only]\n");
    return 2;
  }
  omp_set_num_threads(threads);
  if (!only_shear) collisions();
  sheared_packing(n, phi, rate, strain, seed);
  return 0;
}
