// Defines the six entry points of one architecture (included once per kernels/*.cpp):
// history update or setup evaluation, times the three Recording modes.
#pragma once

#define DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, suffix, update, recording)                     \
  void contact_kernel_##isa##_##suffix(const ParticleView& p, const PairView& q, std::size_t b, \
                                       std::size_t e, const ShiftTable& s, const ContactLaw& l, \
                                       double dt, KernelRecording* out) {                      \
    contact_forces_simd<Arch, update, recording>(p, q, b, e, s, l, dt, out);                    \
  }

#define DSTMD_DEFINE_CONTACT_KERNELS(isa, Arch)                                           \
  DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, update, true, Recording::none)                   \
  DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, setup, false, Recording::none)                   \
  DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, update_record, true, Recording::samples)         \
  DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, setup_record, false, Recording::samples)         \
  DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, update_observe, true, Recording::observations)   \
  DSTMD_DEFINE_CONTACT_KERNEL(isa, Arch, setup_observe, false, Recording::observations)
