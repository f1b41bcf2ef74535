// Contact kernels for avx512: contact_kernel_simd.hpp compiled with this file's flags
// (CMakeLists.txt sets them per file).
#include <dstmd/kernels/dispatch.hpp>
#include <dstmd/kernels/contact/contact_kernel_instances.hpp>
#include <dstmd/kernels/contact/contact_kernel_simd.hpp>

namespace dstmd {
DSTMD_DEFINE_CONTACT_KERNELS(avx512, xsimd::avx512f)
}  // namespace dstmd
