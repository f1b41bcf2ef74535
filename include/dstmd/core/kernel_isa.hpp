// The instruction sets the kernels are built for: a run-time setting, named here so that settings
// and profiles need not see the kernels.
#pragma once

namespace dstmd {

/// Instruction sets with a contact kernel. `reference` is the scalar kernel that follows
/// LAMMPS operation by operation; the others are contact_kernel_simd.hpp instantiated in
/// kernels/contact_kernel_<isa>.cpp with that file's compiler flags.
enum class KernelIsa { automatic, reference, sse2, avx2, avx512 };

}  // namespace dstmd
