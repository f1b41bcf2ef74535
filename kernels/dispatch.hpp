// Run-time choice of the kernels: the instruction set a run asks for becomes every function
// pointer a Simulation calls (contact kernels per history update and recording, the
// per-particle pass), in exactly one place (select_kernels), once per Simulation.
#pragma once

#include <cstddef>
#include <string>

#include <dstmd/core/kernel_isa.hpp>
#include <dstmd/kernels/contact/contact_kernel_scalar.hpp>
#include <dstmd/kernels/particle/particle_pass.hpp>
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

/// The kernels of one instruction set, resolved once.
struct KernelSet {
  KernelIsa isa = KernelIsa::reference;  ///< resolved (never automatic)
  /// Contact kernels: with the history update (steps) or without (setup), recording nothing,
  /// a sample per contact, or observations.
  ContactKernelFn update = nullptr, setup = nullptr;
  ContactKernelFn update_record = nullptr, setup_record = nullptr;
  ContactKernelFn update_observe = nullptr, setup_observe = nullptr;
  /// The per-particle pass (reference and SSE2: the baseline build).
  ParticlePassFn particle_pass = nullptr;
  /// The contact kernel of this set for (history update, recording).
  ContactKernelFn contact(bool update_history, Recording recording) const {
    switch (recording) {
      case Recording::samples: return update_history ? update_record : setup_record;
      case Recording::observations: return update_history ? update_observe : setup_observe;
      default: return update_history ? update : setup;
    }
  }
};

/// Every kernel for `isa` (automatic: the best this CPU runs). Throws std::invalid_argument
/// if the CPU cannot run `isa`.
KernelSet select_kernels(KernelIsa isa);

/// select_kernels(isa).contact(update_history, recording).
ContactKernelFn select_contact_kernel(KernelIsa isa, bool update_history, Recording recording);
/// select_kernels(isa).particle_pass.
ParticlePassFn select_particle_pass(KernelIsa isa);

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
