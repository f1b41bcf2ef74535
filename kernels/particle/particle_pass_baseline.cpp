// particle_pass.hpp compiled with this file's flags (CMakeLists.txt sets them per file).
#include <dstmd/kernels/particle/particle_pass.hpp>

namespace dstmd {
// flatten: every helper is inlined here, so this file emits no out-of-line copy of an
// inline function compiled with its flags (which the linker could pick for other files).
__attribute__((flatten)) void particle_pass_baseline(const ParticlePassArgs& a, std::size_t begin, std::size_t end,
                      SkinMaxima& maxima) {
  particle_pass(a, begin, end, maxima);
}
}  // namespace dstmd

namespace dstmd {
ParticlePassFn select_particle_pass(KernelIsa isa) {
  switch (resolve_isa(isa)) {
    case KernelIsa::avx512: return particle_pass_avx512;
    case KernelIsa::avx2: return particle_pass_avx2;
    default: return particle_pass_baseline;
  }
}
}  // namespace dstmd
