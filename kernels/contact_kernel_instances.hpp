// Defines the four entry points of one architecture (included once per kernels/*.cpp).
#pragma once

#define DSTMD_DEFINE_CONTACT_KERNELS(isa, Arch)                                                \
  void contact_kernel_##isa##_update(const ParticleView& p, const PairView& q, std::size_t b, \
                                     std::size_t e, const ShiftTable& s, const ContactLaw& l, \
                                     double dt, ContactSampleBuffer* out) {                   \
    contact_forces_simd<Arch, true, false>(p, q, b, e, s, l, dt, out);                        \
  }                                                                                           \
  void contact_kernel_##isa##_setup(const ParticleView& p, const PairView& q, std::size_t b,  \
                                    std::size_t e, const ShiftTable& s, const ContactLaw& l,  \
                                    double dt, ContactSampleBuffer* out) {                    \
    contact_forces_simd<Arch, false, false>(p, q, b, e, s, l, dt, out);                       \
  }                                                                                           \
  void contact_kernel_##isa##_update_record(                                                  \
      const ParticleView& p, const PairView& q, std::size_t b, std::size_t e,                 \
      const ShiftTable& s, const ContactLaw& l, double dt, ContactSampleBuffer* out) {        \
    contact_forces_simd<Arch, true, true>(p, q, b, e, s, l, dt, out);                         \
  }                                                                                           \
  void contact_kernel_##isa##_setup_record(                                                   \
      const ParticleView& p, const PairView& q, std::size_t b, std::size_t e,                 \
      const ShiftTable& s, const ContactLaw& l, double dt, ContactSampleBuffer* out) {        \
    contact_forces_simd<Arch, false, true>(p, q, b, e, s, l, dt, out);                        \
  }
