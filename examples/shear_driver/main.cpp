// A small outside driver of the dstmd library (public headers only): generate a dense
// bidisperse packing, shear it, and print the global observables every few hundred steps.
//
//   shear_driver [n = 256] [steps = 4000] [every = 500]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <utility>

#include <dstmd/analysis/observables.hpp>
#include <dstmd/app/packing.hpp>
#include <dstmd/engine/simulation.hpp>

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::atol(argv[1]) : 256;
  const long steps = argc > 2 ? std::atol(argv[2]) : 4000;
  const long every = argc > 3 ? std::atol(argv[3]) : 500;
  if (n < 2 || steps < 1 || every < 1) {
    std::fprintf(stderr, "usage: %s [n >= 2] [steps >= 1] [every >= 1]\n", argv[0]);
    return 2;
  }
  const double dt = 0.05, rate = 1e-3;
  try {
    // The paper's contact law (ContactLaw defaults: kn 1, kt 0.5, gamma 1, mu 1); dt is
    // the box's (below).
    dstmd::EngineSettings settings;

    // A dense packing, phi = 0.84, with a shortened preparation protocol.
    dstmd::PackingSpec spec;
    spec.n = n;
    spec.phi = 0.84;
    spec.seed = 7;
    dstmd::PackingProtocol protocol;
    protocol.compression_steps = 3000;
    protocol.relax_damped_steps = 1000;
    dstmd::Packing packing =
        dstmd::prepare_packing(spec, settings.law, dt, settings.inertia, protocol);

    // Start from the affine shear profile vx = rate * y.
    for (std::size_t i = 0; i < packing.particles.size(); ++i)
      packing.particles.vx[i] += rate * packing.particles.y[i];
    const dstmd::LeesEdwardsBox box(packing.lx, packing.ly, rate, dt);
    dstmd::Simulation sim(std::move(packing.particles), box, settings);

    dstmd::GlobalObservablesHook hook(sim.particles().size());
    std::printf("%8s %10s %14s %14s %8s\n", "step", "strain", "sigma_xy", "pressure",
                "coord");
    for (long done = 0; done < steps; done += every) {
      const long k = done + every <= steps ? every : steps - done;
      sim.run(k, hook);  // k steps, the last one observed
      const dstmd::GlobalObservables g = hook.finish(sim);
      hook.reset();
      const double sigma_xy = g.stress_normal.xy + g.stress_tangential.xy + g.stress_kinetic.xy;
      std::printf("%8lld %10.5f %14.6e %14.6e %8.4f\n", static_cast<long long>(g.step),
                  g.strain, sigma_xy, g.pressure, g.coordination);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "shear_driver: %s\n", e.what());
    return 1;
  }
  return 0;
}
