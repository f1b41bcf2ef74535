// Entry points of the scalar reference kernel (LAMMPS operation order).
#include "contact_kernel_dispatch.hpp"

namespace dstmd {

namespace {
template <bool Update, bool Record>
void reference(const ParticleView& p, const PairView& q, std::size_t b, std::size_t e,
               const ShiftTable& s, const ContactLaw& l, double dt, ContactSampleBuffer* out) {
  if constexpr (Record) {
    SampleRecorder rec{out};
    contact_forces_scalar<Update>(p, q, b, e, s, l, dt, rec);
  } else {
    NoHook none;
    contact_forces_scalar<Update>(p, q, b, e, s, l, dt, none);
  }
}
}  // namespace

void contact_kernel_reference_update(const ParticleView& p, const PairView& q, std::size_t b,
                                     std::size_t e, const ShiftTable& s, const ContactLaw& l,
                                     double dt, ContactSampleBuffer* out) {
  reference<true, false>(p, q, b, e, s, l, dt, out);
}
void contact_kernel_reference_setup(const ParticleView& p, const PairView& q, std::size_t b,
                                    std::size_t e, const ShiftTable& s, const ContactLaw& l,
                                    double dt, ContactSampleBuffer* out) {
  reference<false, false>(p, q, b, e, s, l, dt, out);
}
void contact_kernel_reference_update_record(const ParticleView& p, const PairView& q,
                                            std::size_t b, std::size_t e, const ShiftTable& s,
                                            const ContactLaw& l, double dt,
                                            ContactSampleBuffer* out) {
  reference<true, true>(p, q, b, e, s, l, dt, out);
}
void contact_kernel_reference_setup_record(const ParticleView& p, const PairView& q,
                                           std::size_t b, std::size_t e, const ShiftTable& s,
                                           const ContactLaw& l, double dt,
                                           ContactSampleBuffer* out) {
  reference<false, true>(p, q, b, e, s, l, dt, out);
}

}  // namespace dstmd
