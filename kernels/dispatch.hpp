// Run-time choice of the contact kernel: one function pointer per (instruction set,
// history update, recording), chosen in exactly one place (select_contact_kernel).
#pragma once

#include <cstddef>
#include <string>

#include <dstmd/core/kernel_isa.hpp>
#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>
#include <dstmd/kernels/recording/kernel_recording.hpp>

namespace dstmd {

using ContactKernelFn = void (*)(const ParticleView&, const PairView&, std::size_t begin,
                                 std::size_t end, const ShiftTable&, const ContactLaw&,
                                 double dt, KernelRecording* recording);

/// Best instruction set this CPU runs (AVX-512F+DQ, else AVX2+FMA, else SSE2).
KernelIsa best_available_isa();
/// True if this CPU can run kernels of `isa`.
bool isa_available(KernelIsa isa);
/// automatic -> best_available_isa(). Throws std::invalid_argument if unavailable.
KernelIsa resolve_isa(KernelIsa isa);
/// Pairs per vector (1 for the reference): chunk boundaries must be multiples of it.
std::size_t isa_width(KernelIsa isa);
const char* isa_name(KernelIsa isa);
/// Parse "auto", "reference", "sse2", "avx2", "avx512"; throws std::invalid_argument.
KernelIsa parse_isa(const std::string& name);

ContactKernelFn select_contact_kernel(KernelIsa isa, bool update_history, Recording recording);

// Per-architecture entry points (defined in kernels/contact_kernel_<isa>.cpp).
#define DSTMD_DECLARE_CONTACT_KERNEL(isa, suffix)                                        \
  void contact_kernel_##isa##_##suffix(const ParticleView&, const PairView&, std::size_t, \
                                       std::size_t, const ShiftTable&, const ContactLaw&, \
                                       double, KernelRecording*);
#define DSTMD_DECLARE_CONTACT_KERNELS(isa)          \
  DSTMD_DECLARE_CONTACT_KERNEL(isa, update)         \
  DSTMD_DECLARE_CONTACT_KERNEL(isa, setup)          \
  DSTMD_DECLARE_CONTACT_KERNEL(isa, update_record)  \
  DSTMD_DECLARE_CONTACT_KERNEL(isa, setup_record)   \
  DSTMD_DECLARE_CONTACT_KERNEL(isa, update_observe) \
  DSTMD_DECLARE_CONTACT_KERNEL(isa, setup_observe)
DSTMD_DECLARE_CONTACT_KERNELS(reference)
DSTMD_DECLARE_CONTACT_KERNELS(sse2)
DSTMD_DECLARE_CONTACT_KERNELS(avx2)
DSTMD_DECLARE_CONTACT_KERNELS(avx512)
#undef DSTMD_DECLARE_CONTACT_KERNEL
#undef DSTMD_DECLARE_CONTACT_KERNELS

}  // namespace dstmd
