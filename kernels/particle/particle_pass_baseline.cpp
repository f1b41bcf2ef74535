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
