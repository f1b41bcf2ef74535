// Entry points of the scalar reference kernel (LAMMPS operation order).
#include <dstmd/kernels/dispatch.hpp>

namespace dstmd {

namespace {

/// Recording::observations for the scalar kernel: each contact's contribution in pair
/// order (contact_observables.hpp).
struct ObservationRecorder {
  static constexpr bool enabled = true;
  const ShiftTable* shifts;
  ObservationTarget target;
  void contact(const ContactSample& s) {
    observe_contact(s, shifts->vx[s.shift], *target.sums, *target.records);
  }
  void separation(const SeparationSample& s) { observe_separation(s, *target.sums); }
};

template <bool Update, Recording R>
void reference(const ParticleView& p, const PairView& q, std::size_t b, std::size_t e,
               const ShiftTable& s, const ContactLaw& l, double dt, KernelRecording* out) {
  if constexpr (R == Recording::samples) {
    SampleRecorder rec{out->samples};
    contact_forces_scalar<Update>(p, q, b, e, s, l, dt, rec);
  } else if constexpr (R == Recording::observations) {
    ObservationRecorder rec{&s, out->observations};
    contact_forces_scalar<Update>(p, q, b, e, s, l, dt, rec);
  } else {
    NoHook none;
    contact_forces_scalar<Update>(p, q, b, e, s, l, dt, none);
  }
}

}  // namespace

#define DSTMD_REFERENCE_KERNEL(suffix, update, recording)                                  \
  void contact_kernel_reference_##suffix(const ParticleView& p, const PairView& q,         \
                                         std::size_t b, std::size_t e, const ShiftTable& s, \
                                         const ContactLaw& l, double dt,                  \
                                         KernelRecording* out) {                          \
    reference<update, recording>(p, q, b, e, s, l, dt, out);                               \
  }
DSTMD_REFERENCE_KERNEL(update, true, Recording::none)
DSTMD_REFERENCE_KERNEL(setup, false, Recording::none)
DSTMD_REFERENCE_KERNEL(update_record, true, Recording::samples)
DSTMD_REFERENCE_KERNEL(setup_record, false, Recording::samples)
DSTMD_REFERENCE_KERNEL(update_observe, true, Recording::observations)
DSTMD_REFERENCE_KERNEL(setup_observe, false, Recording::observations)
#undef DSTMD_REFERENCE_KERNEL

}  // namespace dstmd
